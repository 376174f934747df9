// Models: three.js JSON (Object format 4) -> one indexed BufferGeometry in
// shapebreeder units (bounding box centred at the origin, largest extent 10), so the
// shader's x, y, z mean the same on every model as in the server's sample domain.
import { BufferAttribute, BufferGeometry, Mesh, ObjectLoader, Vector3 } from 'three';
import type { Object3D } from 'three';
import { mergeGeometries } from 'three/addons/utils/BufferGeometryUtils.js';

/** The largest bounding-box extent of a normalised model. */
export const MODEL_EXTENT = 10;

/** Parse three.js JSON and return its meshes as one normalised indexed geometry. */
export function geometryFromJson(json: unknown): BufferGeometry {
  let root: Object3D;
  try {
    // ObjectLoader's types take an object literal; anything else fails inside parse.
    root = new ObjectLoader().parse(json as Parameters<ObjectLoader['parse']>[0]);
  } catch (error) {
    throw new Error(`The model is not valid three.js JSON: ${messageOf(error)}`);
  }
  return normaliseGeometry(mergeMeshes(root));
}

/**
 * All meshes under `root`, in world space, merged into one indexed geometry with
 * only position and normal (the attributes the shader uses).
 */
export function mergeMeshes(root: Object3D): BufferGeometry {
  root.updateMatrixWorld(true);
  const parts: BufferGeometry[] = [];
  root.traverse((object) => {
    if (!(object as Mesh).isMesh) return;
    const mesh = object as Mesh;
    const position = mesh.geometry.getAttribute('position');
    if (position === undefined || position.count === 0) return;
    const part = new BufferGeometry();
    part.setAttribute('position', position.clone());
    const normal = mesh.geometry.getAttribute('normal');
    if (normal !== undefined) part.setAttribute('normal', normal.clone());
    else part.computeVertexNormals();
    const index = mesh.geometry.getIndex();
    part.setIndex(index !== null ? index.clone() : sequentialIndex(position.count));
    part.applyMatrix4(mesh.matrixWorld);
    parts.push(part);
  });
  if (parts.length === 0) throw new Error('The model has no mesh with vertices');
  if (parts.length === 1) return parts[0] as BufferGeometry;
  const merged = mergeGeometries(parts, false);
  for (const part of parts) part.dispose();
  if (merged === null) throw new Error('The model’s meshes could not be merged');
  return merged;
}

/**
 * Centre `geometry`'s bounding box at the origin and scale it uniformly so the
 * largest extent is MODEL_EXTENT, in place (baked into positions); returns it.
 */
export function normaliseGeometry(geometry: BufferGeometry): BufferGeometry {
  geometry.computeBoundingBox();
  const box = geometry.boundingBox;
  if (box === null || box.isEmpty()) throw new Error('The model has no extent');
  const size = box.getSize(new Vector3());
  const largest = Math.max(size.x, size.y, size.z);
  if (!(largest > 0) || !Number.isFinite(largest)) throw new Error('The model has no extent');
  const centre = box.getCenter(new Vector3());
  geometry.translate(-centre.x, -centre.y, -centre.z);
  const scale = MODEL_EXTENT / largest;
  geometry.scale(scale, scale, scale);
  geometry.computeBoundingBox();
  geometry.computeBoundingSphere();
  return geometry;
}

function sequentialIndex(count: number): BufferAttribute {
  const indices = count > 65535 ? new Uint32Array(count) : new Uint16Array(count);
  for (let i = 0; i < count; i++) indices[i] = i;
  return new BufferAttribute(indices, 1);
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
