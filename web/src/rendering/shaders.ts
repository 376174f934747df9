// Materials for individuals: three's MeshStandardMaterial with the server's GLSL
// spliced into its vertex shader (the contract is shapebreeder/expr/glsl.py).
import { MeshLambertMaterial, MeshStandardMaterial } from 'three';
import type { Shading } from './renderQuality';

/** The line that applies the displacement, after `#include <begin_vertex>`. */
export const DISPLACEMENT_LINE =
  'transformed += sb_displacement(transformed, objectNormal, sbTime, sbAmplitude, sbMaxDisplacement);';

const MAIN = 'void main() {';
const BEGIN_VERTEX = '#include <begin_vertex>';

export interface Uniform {
  value: number;
}

/** The three uniforms that the server's declarations name. */
export interface DisplacementUniforms {
  sbTime: Uniform;
  sbAmplitude: Uniform;
  sbMaxDisplacement: Uniform;
}

/** Uniforms with the server's defaults; share one set across the nine so they move in step. */
export function createDisplacementUniforms(): DisplacementUniforms {
  return { sbTime: { value: 0 }, sbAmplitude: { value: 1 }, sbMaxDisplacement: { value: 5 } };
}

/**
 * Put `declarations` before `void main() {` and the displacement line after
 * `#include <begin_vertex>`. Throws if three's shader lacks either marker, which
 * would mean three changed under us.
 */
export function spliceDisplacement(vertexShader: string, declarations: string): string {
  if (!vertexShader.includes(MAIN) || !vertexShader.includes(BEGIN_VERTEX)) {
    throw new Error('three.js vertex shader has no `void main() {` or `#include <begin_vertex>`');
  }
  return vertexShader
    // Replacer functions, so a `$` in the declarations is never read as a pattern.
    .replace(MAIN, () => `${declarations}\n${MAIN}`)
    .replace(BEGIN_VERTEX, () => `${BEGIN_VERTEX}\n${DISPLACEMENT_LINE}`);
}

/** A short stable hash of `text` (cyrb53), as hex: the program cache key of a genome. */
export function hashString(text: string): string {
  let h1 = 0xdeadbeef;
  let h2 = 0x41c6ce57;
  for (let i = 0; i < text.length; i++) {
    const c = text.charCodeAt(i);
    h1 = Math.imul(h1 ^ c, 2654435761);
    h2 = Math.imul(h2 ^ c, 1597334677);
  }
  h1 = Math.imul(h1 ^ (h1 >>> 16), 2246822507) ^ Math.imul(h2 ^ (h2 >>> 13), 3266489909);
  h2 = Math.imul(h2 ^ (h2 >>> 16), 2246822507) ^ Math.imul(h1 ^ (h1 >>> 13), 3266489909);
  return (4294967296 * (2097151 & h2) + (h1 >>> 0)).toString(16);
}

/** The program cache key for `glsl`; a prefix makes it findable in three's cache keys. */
export function programKey(glsl: string): string {
  return `shapebreeder-${hashString(glsl)}`;
}

/** The cells' colour, and the standard material's roughness. */
const SURFACE = { color: 0xd8d8d8, roughness: 0.6 };

/** A flat-shaded material of `shading`'s kind, undisplaced (renderQuality.ts chooses). */
export function createSurfaceMaterial(shading: Shading): MeshStandardMaterial | MeshLambertMaterial {
  return shading === 'lambert'
    ? new MeshLambertMaterial({ color: SURFACE.color, flatShading: true })
    : new MeshStandardMaterial({ ...SURFACE, flatShading: true });
}

/**
 * A flat-shaded material displaced by `glsl`: standard, or Lambert where a software
 * rasteriser draws (renderQuality.ts). Flat shading takes normals from screen-space
 * derivatives of the displaced position, so lighting follows the deformation
 * without recomputing normals.
 */
export function createDisplacementMaterial(
  glsl: string,
  uniforms: DisplacementUniforms,
  shading: Shading = 'standard',
): MeshStandardMaterial | MeshLambertMaterial {
  const material = createSurfaceMaterial(shading);
  const key = `${programKey(glsl)}-${shading}`;
  material.onBeforeCompile = (shader) => {
    Object.assign(shader.uniforms, uniforms);
    shader.vertexShader = spliceDisplacement(shader.vertexShader, glsl);
  };
  material.customProgramCacheKey = () => key;
  material.userData['programKey'] = key;
  return material;
}
