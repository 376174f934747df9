// Model files a person loads: three.js JSON, glTF/GLB (Draco too), OBJ, STL and PLY,
// parsed by three's own loaders and made into the one geometry the grid shows:
// every mesh in world space (a skinned one in its rest pose), only positions, merged,
// normalised (models.ts), welded so a displacement does not tear seams open, with
// fresh normals.
//
//   const model = await loadModelFile(file, (progress) => show(progress));
//   grid.setGeometry(model.geometry);
import { Box3, BufferAttribute, BufferGeometry, BufferGeometryLoader, ObjectLoader, Vector3 } from 'three';
import type { Mesh, Object3D } from 'three';
import type { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { mergeGeometries, mergeVertices } from 'three/addons/utils/BufferGeometryUtils.js';
import { normaliseGeometry } from './models';

/** The file types the file dialog offers. */
export const MODEL_ACCEPT = '.glb,.gltf,.obj,.stl,.ply,.json';
const FORMATS = ['glb', 'gltf', 'obj', 'stl', 'ply', 'json'] as const;
export type ModelFormat = (typeof FORMATS)[number];

/** Read no file larger than this (the browser holds it, then its geometry, in memory). */
export const MAX_FILE_BYTES = 512 * 1024 * 1024;
/** Show no model with more vertices than this after welding: nine copies would crawl. */
export const MAX_VERTICES = 2_000_000;
/**
 * Vertices closer than this (in normalised units, extent 10) become one: welds the
 * seams of UV and normal splits without merging real detail.
 */
export const WELD_TOLERANCE = 1e-4;
// The server's limits (shapebreeder/meshes.py): float32 loses a model's detail past
// this ratio of its distance from the origin to its size, and products overflow past this.
const MAX_OFFSET_TO_EXTENT = 1e4;
const MAX_COORDINATE = 1e18;
/** A glTF that takes longer than this to decode is given up on (a Draco worker can hang). */
const PARSE_TIMEOUT_MS = 120_000;

/** A model file that cannot be shown; the message says why, for a person. */
export class ModelFileError extends Error {
  override name = 'ModelFileError';
}

export interface LoadedModel {
  name: string;
  format: ModelFormat;
  geometry: BufferGeometry;
  vertices: number;
  triangles: number;
}

/** Where reading a file has got to: a fraction of the bytes, or null when unknown. */
export interface LoadProgress {
  phase: 'reading' | 'parsing';
  fraction: number | null;
}

/** The format of a file by its name, or null when this page does not read it. */
export function formatOf(fileName: string): ModelFormat | null {
  const extension = /\.([A-Za-z0-9]+)$/.exec(fileName)?.[1]?.toLowerCase() ?? '';
  return (FORMATS as readonly string[]).includes(extension) ? (extension as ModelFormat) : null;
}

/** Read, parse and prepare `file`; throws ModelFileError with a readable message. */
export async function loadModelFile(
  file: File,
  onProgress: (progress: LoadProgress) => void = () => undefined,
): Promise<LoadedModel> {
  const format = formatOf(file.name);
  if (format === null) {
    throw new ModelFileError(`“${file.name}” is not a model this page reads: use .glb, .gltf, .obj, .stl, .ply or three.js .json.`);
  }
  if (file.size === 0) throw new ModelFileError(`“${file.name}” is empty.`);
  if (file.size > MAX_FILE_BYTES) {
    // In bytes where megabytes round alike (found from outside: "is 512 MB; … up to 512 MB").
    const [size, most] = megabytes(file.size) === megabytes(MAX_FILE_BYTES)
      ? [`${file.size.toLocaleString('en')} bytes`, `${MAX_FILE_BYTES.toLocaleString('en')} bytes (${megabytes(MAX_FILE_BYTES)})`]
      : [megabytes(file.size), megabytes(MAX_FILE_BYTES)];
    throw new ModelFileError(`“${file.name}” is ${size}; this page reads models up to ${most}.`);
  }
  const data = await readFile(file, format === 'obj' || format === 'json' ? 'text' : 'arraybuffer', (fraction) =>
    onProgress({ phase: 'reading', fraction }),
  );
  onProgress({ phase: 'parsing', fraction: null });
  try {
    const geometry = preparedGeometry(await parseModel(data, format));
    return { name: file.name, format, geometry, ...countsOf(geometry) };
  } catch (error) {
    if (error instanceof ModelFileError) throw new ModelFileError(`“${file.name}”: ${error.message}`);
    throw new ModelFileError(`“${file.name}” is not a readable ${format.toUpperCase()} file: ${messageOf(error)}`);
  }
}

/** The file's bytes (or text), reporting progress as it is read. */
export function readFile(
  file: Blob,
  as: 'text' | 'arraybuffer',
  onProgress: (fraction: number | null) => void = () => undefined,
): Promise<string | ArrayBuffer> {
  return new Promise((resolve, reject) => {
    const reader = new FileReader();
    reader.onprogress = (event) => onProgress(event.lengthComputable ? event.loaded / event.total : null);
    reader.onerror = () => reject(new ModelFileError(`The file could not be read: ${reader.error?.message ?? 'unknown error'}`));
    reader.onload = () => resolve(reader.result as string | ArrayBuffer);
    if (as === 'text') reader.readAsText(file);
    else reader.readAsArrayBuffer(file);
  });
}

/** Parse a model's data with three's loader for `format`: an object tree or a bare geometry. */
export async function parseModel(data: string | ArrayBuffer, format: ModelFormat): Promise<Object3D | BufferGeometry> {
  switch (format) {
    case 'json':
      return parseThreeJson(typeof data === 'string' ? data : new TextDecoder().decode(data));
    case 'obj': {
      const { OBJLoader } = await import('three/addons/loaders/OBJLoader.js');
      if (typeof data !== 'string') requireText(data, 'OBJ');
      // Read as text, a binary file (a GLB renamed .obj) holds NULs where OBJ never does.
      else if (data.slice(0, 4096).includes('\u0000')) throw new ModelFileError('this is not a text file, so not an OBJ file.');
      const text = objText(typeof data === 'string' ? data : new TextDecoder().decode(data));
      return new OBJLoader().parse(text);
    }
    case 'stl': {
      const { STLLoader } = await import('three/addons/loaders/STLLoader.js');
      if (typeof data !== 'string') requireWholeBinaryStl(data);
      // STL is Z up (printers, slicers, CAD, and our own STL export); the grid is Y up.
      return new STLLoader().parse(data).rotateX(-Math.PI / 2);
    }
    case 'ply': {
      const { PLYLoader } = await import('three/addons/loaders/PLYLoader.js');
      const geometry = new PLYLoader().parse(data);
      // PLYLoader indexes the faces it reads; without any, the file is points (a scan's
      // cloud), which had been read as made-up triangles of consecutive points.
      if (geometry.getIndex() === null) throw new ModelFileError('it has no faces, only points (a point cloud?): a model needs triangles.');
      return geometry;
    }
    case 'glb':
      if (typeof data !== 'string') requireGlb(data);
      return parseGltf(data);
    case 'gltf':
      return parseGltf(data);
  }
}

/** three.js JSON: Object format 4 (ObjectLoader) or one BufferGeometry (BufferGeometryLoader). */
function parseThreeJson(text: string): Promise<Object3D | BufferGeometry> | BufferGeometry {
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (error) {
    throw new ModelFileError(`this is not JSON (${messageOf(error)}).`);
  }
  if (!isObject(json)) throw new ModelFileError('this JSON is not a three.js model.');
  const metadata = isObject(json['metadata']) ? json['metadata'] : {};
  if (isObject(json['asset']) && 'version' in json['asset']) return parseGltf(text);
  if (isObject(json['data']) && !('object' in json)) return new BufferGeometryLoader().parse(json);
  // One geometry by its parameters (e.g. BoxGeometry.toJSON()), which ObjectLoader builds.
  if (metadata['type'] === 'BufferGeometry' && typeof json['type'] === 'string') {
    const uuid = typeof json['uuid'] === 'string' ? json['uuid'] : 'geometry';
    let built: BufferGeometry | undefined;
    try {
      built = new ObjectLoader().parseGeometries([{ ...json, uuid }])[uuid];
    } catch {
      built = undefined;
    }
    if (built !== undefined) return built;
  }
  if (isObject(json['object'])) return new ObjectLoader().parseAsync(json);
  throw new ModelFileError(
    'this JSON is not a three.js model: expected Object format 4 (with “object”, e.g. from Mesh.toJSON()) or a BufferGeometry (with “data”).',
  );
}

let draco: DRACOLoader | null = null;

async function parseGltf(data: string | ArrayBuffer): Promise<Object3D> {
  const [{ GLTFLoader }, dracoModule] = await Promise.all([
    import('three/addons/loaders/GLTFLoader.js'),
    import('three/addons/loaders/DRACOLoader.js'),
  ]);
  // One Draco decoder for the page. Its files are built into our assets (DRACOLoader
  // names them with `new URL(..., import.meta.url)`, which Vite copies), so they
  // come from this origin under the page's CSP.
  if (draco === null) {
    draco = new dracoModule.DRACOLoader();
    // Under a CSP without 'wasm-unsafe-eval' the WebAssembly decoder cannot start (and
    // its worker never answers): use the decoder compiled to plain JavaScript instead.
    if (!webAssemblyAllowed()) (draco as unknown as { decoderConfig: { type?: string } }).decoderConfig.type = 'js';
  }
  requireEmbedded(data);
  const loader = new GLTFLoader();
  loader.setDRACOLoader(draco);
  let gltf;
  try {
    gltf = await withTimeout(loader.parseAsync(data, ''), PARSE_TIMEOUT_MS);
  } catch (error) {
    const message = messageOf(error);
    if (/fetch for|responded with|Failed to fetch|Failed to load (buffer|texture)/i.test(message)) {
      throw new ModelFileError(`it refers to other files (${message}); load a .glb, or a .gltf with its buffers embedded.`);
    }
    throw error;
  }
  const scene = gltf.scene ?? gltf.scenes[0];
  if (scene === undefined) throw new ModelFileError('the glTF file has no scene.');
  return scene;
}

/**
 * A .gltf whose buffers or images are other files cannot be read from one file: said
 * before GLTFLoader asks this server for them by name (found from outside: a 404 and
 * the loader's own words, "Failed to load buffer").
 */
function requireEmbedded(data: string | ArrayBuffer): void {
  const bytes = typeof data === 'string' ? null : new Uint8Array(data, 0, Math.min(4, data.byteLength));
  if (bytes !== null && bytes.length === 4 && String.fromCharCode(...bytes) === 'glTF') return; // binary: .glb
  let json: unknown;
  try {
    json = JSON.parse(typeof data === 'string' ? data : new TextDecoder().decode(data));
  } catch {
    return; // GLTFLoader says what is wrong with it
  }
  if (!isObject(json)) return;
  const uris: string[] = [];
  for (const list of [json['buffers'], json['images']]) {
    if (!Array.isArray(list)) continue;
    for (const item of list) {
      const uri = isObject(item) ? item['uri'] : undefined;
      if (typeof uri === 'string' && !uri.startsWith('data:')) uris.push(uri);
    }
  }
  if (uris.length > 0) {
    const named = uris.slice(0, 3).map((uri) => `“${uri.slice(0, 60)}”`).join(', ');
    throw new ModelFileError(`it refers to other files (${named}); load a .glb, or a .gltf with its buffers embedded.`);
  }
}

/**
 * A .glb begins with the bytes "glTF"; one that does not and is not glTF JSON either
 * (an STL renamed .glb) is said so, not with JSON.parse's words (found from outside).
 */
function requireGlb(data: ArrayBuffer): void {
  const head = new Uint8Array(data, 0, Math.min(data.byteLength, 4));
  if (String.fromCharCode(...head) === 'glTF') return;
  const start = new TextDecoder().decode(new Uint8Array(data, 0, Math.min(data.byteLength, 64))).trimStart();
  if (start.startsWith('{')) return; // glTF JSON named .glb: GLTFLoader reads both
  throw new ModelFileError('this is not a GLB file (a GLB begins with the bytes “glTF”).');
}

/** Whether this page may compile WebAssembly (its CSP may forbid it). */
export function webAssemblyAllowed(): boolean {
  try {
    // The smallest module: the magic number and version 1.
    new WebAssembly.Module(new Uint8Array([0, 97, 115, 109, 1, 0, 0, 0]));
    return true;
  } catch {
    return false;
  }
}

function withTimeout<T>(promise: Promise<T>, ms: number): Promise<T> {
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new ModelFileError(`reading it took more than ${ms / 1000} s; is it damaged?`)), ms);
    promise.then(
      (value) => {
        clearTimeout(timer);
        resolve(value);
      },
      (error: unknown) => {
        clearTimeout(timer);
        reject(error instanceof Error ? error : new Error(String(error)));
      },
    );
  });
}

/**
 * One indexed geometry of every mesh under `root` (or `root` itself): positions only,
 * in world space, merged, normalised, welded, with vertex normals. Throws
 * ModelFileError when there is nothing to show.
 */
export function preparedGeometry(root: Object3D | BufferGeometry): BufferGeometry {
  const parts = (root as BufferGeometry).isBufferGeometry ? [positionsOnly(root as BufferGeometry)] : meshParts(root as Object3D);
  if (parts.length === 0) throw new ModelFileError('it has no mesh with triangles (only points or lines?).');
  const merged = parts.length === 1 ? (parts[0] as BufferGeometry) : mergeGeometries(parts, false);
  if (merged === null) throw new ModelFileError('its meshes could not be merged.');
  if (parts.length > 1) for (const part of parts) part.dispose();
  const used = usedOnly(merged);
  if (used !== merged) merged.dispose();
  const position = used.getAttribute('position');
  for (let i = 0; i < position.array.length; i++) {
    if (!Number.isFinite(position.array[i])) throw new ModelFileError('it has a vertex that is not a finite number.');
  }
  requireDrawable(used);
  used.computeBoundingBox();
  const box = used.boundingBox?.clone() ?? null; // normaliseGeometry recomputes it in place
  try {
    normaliseGeometry(used);
  } catch (error) {
    throw new ModelFileError(`${messageOf(error).replace(/^The model/, 'it')}.`);
  }
  const welded = mergeVertices(used, WELD_TOLERANCE);
  used.dispose();
  if (!hasArea(welded)) throw new ModelFileError('its triangles have no area (every one is a line or a point).');
  if (welded.getAttribute('position').count > MAX_VERTICES) {
    throw new ModelFileError(`it has ${welded.getAttribute('position').count.toLocaleString('en')} vertices; this page shows at most ${MAX_VERTICES.toLocaleString('en')}.`);
  }
  welded.computeVertexNormals();
  welded.computeBoundingBox();
  welded.computeBoundingSphere();
  // Where the file's own units were, so a shader exported for the shared copy can say
  // how to use it on the original (found from outside: Unity's file read centre 0,
  // scale 1 for a model 3 units across at x = 1000). Kept by toJSON as userData.
  if (box !== null) welded.userData = { source: sourceUnits(box) };
  return welded;
}

/**
 * `geometry` with only the vertices some triangle uses (itself if it has no other):
 * a stray vertex would stretch the box the model is centred and scaled by, and the
 * server refuses one (meshes.require_surface).
 */
function usedOnly(geometry: BufferGeometry): BufferGeometry {
  const index = geometry.getIndex();
  const position = geometry.getAttribute('position');
  if (index === null) return geometry;
  const renumbered = new Int32Array(position.count).fill(-1);
  for (let i = 0; i < index.count; i++) renumbered[index.getX(i)] = 0;
  let used = 0;
  for (let v = 0; v < position.count; v++) if (renumbered[v] === 0) renumbered[v] = used++;
  if (used === position.count) return geometry;
  const positions = new Float32Array(used * 3);
  for (let v = 0; v < position.count; v++) {
    const at = renumbered[v] as number;
    if (at < 0) continue;
    positions[3 * at] = position.getX(v);
    positions[3 * at + 1] = position.getY(v);
    positions[3 * at + 2] = position.getZ(v);
  }
  const indices = used > 65535 ? new Uint32Array(index.count) : new Uint16Array(index.count);
  for (let i = 0; i < index.count; i++) indices[i] = renumbered[index.getX(i)] as number;
  const out = new BufferGeometry();
  out.setAttribute('position', new BufferAttribute(positions, 3));
  out.setIndex(new BufferAttribute(indices, 1));
  return out;
}

/**
 * Refuse what float32, which WebGL and the file's own loader hold positions in,
 * cannot draw as the server measures it (the same limits as meshes.require_surface):
 * coordinates whose products overflow, or a model so far from the origin for its
 * size that rounding has already taken its detail.
 */
function requireDrawable(geometry: BufferGeometry): void {
  geometry.computeBoundingBox();
  const box = geometry.boundingBox;
  if (box === null || box.isEmpty()) return; // normaliseGeometry says why
  const far = Math.max(...box.min.toArray().map(Math.abs), ...box.max.toArray().map(Math.abs));
  const size = box.getSize(new Vector3());
  const extent = Math.max(size.x, size.y, size.z);
  if (far > MAX_COORDINATE) {
    throw new ModelFileError(`a coordinate is ${far.toPrecision(3)}, beyond ±1e18: arithmetic on it overflows; scale the model down first.`);
  }
  if (extent > 0 && far / extent > MAX_OFFSET_TO_EXTENT) {
    throw new ModelFileError(`it is ${far.toPrecision(3)} units from the origin but only ${extent.toPrecision(3)} across: in float32 its detail is lost; centre it at the origin first.`);
  }
}

/**
 * A text format's file that is not text (a picture renamed .obj): said so, not "no
 * mesh with triangles" (found from outside).  NUL bytes never occur in OBJ text.
 */
function requireText(data: ArrayBuffer, format: string): void {
  const head = new Uint8Array(data, 0, Math.min(data.byteLength, 4096));
  if (head.includes(0)) throw new ModelFileError(`this is not a text file, so not an ${format} file.`);
}

/**
 * A binary STL whose header counts more triangles than the file holds is cut short
 * (or not an STL): said so, before STLLoader sizes its arrays by that count (a
 * header saying a billion gave "Invalid typed array length"). ASCII STL passes.
 */
function requireWholeBinaryStl(data: ArrayBuffer): void {
  if (data.byteLength < 84) return; // STLLoader reads it as ASCII or finds nothing
  const start = new TextDecoder().decode(new Uint8Array(data, 0, Math.min(data.byteLength, 256)));
  if (/^\s*solid[\s\S]*facet/.test(start)) return; // ASCII (a binary header may also begin "solid")
  // Text that is not an ASCII STL (an OBJ renamed .stl) would be read as a binary header.
  if (/^[\x09\x0a\x0d\x20-\x7e]*$/.test(start) && !/^\s*solid/.test(start)) {
    throw new ModelFileError('this is text but not an ASCII STL (which begins “solid”), nor a binary STL.');
  }
  const triangles = new DataView(data).getUint32(80, true);
  const room = Math.floor((data.byteLength - 84) / 50);
  if (triangles > room) {
    throw new ModelFileError(`it says it has ${triangles.toLocaleString('en')} triangles but holds ${room.toLocaleString('en')}: the file is cut short, or not an STL.`);
  }
}

/**
 * OBJ text as three's OBJLoader reads it: comments after a statement removed (it
 * would read `f 1 2 3 # top` as a face with a vertex "#"), and a face that names a
 * vertex not defined before it refused with that said (OBJLoader would give NaN).
 */
export function objText(text: string): string {
  // Continued lines joined first, as OBJLoader joins them.
  const lines = text.replace(/\\\r?\n/g, '').replace(/#[^\n]*/g, '').split('\n');
  let vertices = 0;
  for (let n = 0; n < lines.length; n++) {
    const words = (lines[n] as string).trim().split(/\s+/);
    if (words[0] === 'v') vertices++;
    else if (words[0] === 'f') {
      for (const word of words.slice(1)) {
        const number = Number.parseInt(word.split('/')[0] as string, 10);
        const at = number < 0 ? vertices + number + 1 : number;
        if (!Number.isInteger(number) || number === 0 || at < 1 || at > vertices) {
          throw new ModelFileError(`line ${n + 1} names vertex ${word.split('/')[0]}, but ${vertices} vertices come before it.`);
        }
      }
    }
  }
  return lines.join('\n');
}

/** Each mesh's triangles under `root`, as positions-only indexed geometries in world space. */
function meshParts(root: Object3D): BufferGeometry[] {
  root.updateMatrixWorld(true);
  const parts: BufferGeometry[] = [];
  root.traverse((object) => {
    // Points and lines have no surface to displace; SkinnedMesh is a Mesh, and its
    // positions are the rest pose.
    if (!(object as Mesh).isMesh) return;
    const mesh = object as Mesh;
    const part = positionsOnly(mesh.geometry);
    if (part.getAttribute('position').count === 0 || (part.index?.count ?? 0) === 0) return;
    part.applyMatrix4(mesh.matrixWorld);
    // A mirroring transform (negative scale) turns the winding around: three draws such
    // a mesh with its faces flipped back, so the merged copy must flip them itself, or
    // the part is inside out (found from outside: shown, shared and printed so).
    if (mesh.matrixWorld.determinant() < 0) reverseWinding(part);
    parts.push(part);
  });
  return parts;
}

/**
 * A copy of `geometry` with only a Float32 position (from interleaved or quantised
 * data too) and an index of whole triangles.
 */
function positionsOnly(geometry: BufferGeometry): BufferGeometry {
  const source = geometry.getAttribute('position');
  const part = new BufferGeometry();
  if (source === undefined) {
    part.setAttribute('position', new BufferAttribute(new Float32Array(0), 3));
    part.setIndex([]);
    return part;
  }
  const count = source.count;
  const positions = new Float32Array(count * 3);
  for (let i = 0; i < count; i++) {
    positions[3 * i] = source.getX(i);
    positions[3 * i + 1] = source.getY(i);
    positions[3 * i + 2] = source.getZ(i);
  }
  part.setAttribute('position', new BufferAttribute(positions, 3));
  const index = geometry.getIndex();
  const total = index !== null ? index.count : count;
  const triangles = total - (total % 3);
  const indices = count > 65535 ? new Uint32Array(triangles) : new Uint16Array(triangles);
  for (let i = 0; i < triangles; i++) indices[i] = index !== null ? index.getX(i) : i;
  part.setIndex(new BufferAttribute(indices, 1));
  return part;
}

/** The box's centre and largest extent, the file's units before normalising. */
function sourceUnits(box: Box3): { centre: [number, number, number]; extent: number } {
  const size = box.getSize(new Vector3());
  const centre = box.getCenter(new Vector3());
  return { centre: [centre.x, centre.y, centre.z], extent: Math.max(size.x, size.y, size.z) };
}

function reverseWinding(geometry: BufferGeometry): void {
  const index = geometry.getIndex() as BufferAttribute;
  for (let i = 0; i + 2 < index.count; i += 3) {
    const b = index.getX(i + 1);
    index.setX(i + 1, index.getX(i + 2));
    index.setX(i + 2, b);
  }
}

/** Whether any triangle of an indexed geometry has an area. */
function hasArea(geometry: BufferGeometry): boolean {
  const position = geometry.getAttribute('position');
  const index = geometry.getIndex();
  if (index === null) return false;
  const a = new Vector3();
  const b = new Vector3();
  const c = new Vector3();
  for (let i = 0; i + 2 < index.count; i += 3) {
    a.fromBufferAttribute(position, index.getX(i));
    b.fromBufferAttribute(position, index.getX(i + 1)).sub(a);
    c.fromBufferAttribute(position, index.getX(i + 2)).sub(a);
    // Normalised units (extent 10): a triangle of 1e-12 square units is nothing.
    if (b.cross(c).lengthSq() > 1e-24) return true;
  }
  return false;
}

export function countsOf(geometry: BufferGeometry): { vertices: number; triangles: number } {
  const vertices = geometry.getAttribute('position').count;
  const index = geometry.getIndex();
  return { vertices, triangles: Math.floor((index !== null ? index.count : vertices) / 3) };
}

function megabytes(bytes: number): string {
  return `${(bytes / (1024 * 1024)).toFixed(bytes < 10 * 1024 * 1024 ? 1 : 0)} MB`;
}

function isObject(value: unknown): value is Record<string, unknown> {
  return typeof value === 'object' && value !== null && !Array.isArray(value);
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
