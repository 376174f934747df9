// A geometry as the server takes a shared model: three.js JSON Object format 4
// (Mesh.toJSON(), what shapebreeder/meshes.py parse_model reads and what
// models.ts geometryFromJson reads back), positions rounded to 5 decimals and
// normals to 4 (as the samples are), within the server's limits.
import { Mesh } from 'three';
import type { BufferGeometry } from 'three';

/** shapebreeder/meshes.py MAX_VERTICES. */
export const SERVER_MAX_VERTICES = 500_000;
/** A model's JSON at most (shapebreeder/api MAX_BODY_BYTES is this plus an envelope). */
export const SERVER_MAX_BYTES = 50 * 1024 * 1024;

export interface ModelJson {
  json: Record<string, unknown>;
  /** The size of the JSON text, in bytes (it is ASCII). */
  bytes: number;
}

/** Why `geometry` cannot be shared (over a server limit), or null. */
export function whyNotShareable(geometry: BufferGeometry): string | null {
  const vertices = geometry.getAttribute('position').count;
  if (vertices > SERVER_MAX_VERTICES) {
    return `This model has ${vertices.toLocaleString('en')} vertices; the server takes at most ${SERVER_MAX_VERTICES.toLocaleString('en')}.`;
  }
  return null;
}

/** `geometry` as Object format 4 JSON; throws with a readable message when over the limits. */
export function modelJson(geometry: BufferGeometry): ModelJson {
  const why = whyNotShareable(geometry);
  if (why !== null) throw new Error(why);
  const json = new Mesh(geometry).toJSON() as unknown as Record<string, unknown>;
  for (const data of geometriesOf(json)) {
    const attributes = data['attributes'] as Record<string, { array: number[] }> | undefined;
    if (attributes === undefined) continue;
    for (const [name, attribute] of Object.entries(attributes)) {
      if (name !== 'position' && name !== 'normal') {
        delete attributes[name];
        continue;
      }
      const scale = name === 'position' ? 1e5 : 1e4;
      attribute.array = attribute.array.map((v) => Math.round(v * scale) / scale || 0);
    }
  }
  const bytes = JSON.stringify(json).length;
  if (bytes > SERVER_MAX_BYTES) {
    throw new Error(`This model is ${(bytes / 1024 / 1024).toFixed(0)} MB as three.js JSON; the server takes at most ${SERVER_MAX_BYTES / 1024 / 1024} MB.`);
  }
  return { json, bytes };
}

function geometriesOf(json: Record<string, unknown>): Array<Record<string, unknown>> {
  const geometries = Array.isArray(json['geometries']) ? (json['geometries'] as Array<Record<string, unknown>>) : [];
  return geometries.map((g) => g['data'] as Record<string, unknown>).filter((d) => typeof d === 'object' && d !== null);
}
