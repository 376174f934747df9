// How much a frame may cost: multisampling, a high-density canvas and the standard
// (physically based) material where a GPU draws; none of them where the browser
// draws WebGL on the CPU (SwiftShader, llvmpipe, Windows' basic driver). There 4x
// multisampling costs about 3.6 of every 4.6 units of a frame (bench/render.py,
// docs/design-notes.md), so a person without a GPU sees about a quarter of the
// frames; a pixel ratio of 2 would cost 4x more; and every covered pixel pays for
// the standard material's specular term, so a bred shape that streaks across its
// cell costs a fifth more per frame than with diffuse (Lambert) shading.

/** Renderer names of WebGL drawn in software, as browsers report them. */
const SOFTWARE = /swiftshader|llvmpipe|softpipe|software|basic render driver/i;

/** The cells' material: 'standard' (diffuse and specular) or 'lambert' (diffuse only). */
export type Shading = 'standard' | 'lambert';

export interface RenderQuality {
  antialias: boolean;
  maxPixelRatio: number;
  shading: Shading;
  /** The renderer's name as the browser reports it ('' when it reports none). */
  renderer: string;
}

/** Whether `renderer` (UNMASKED_RENDERER_WEBGL or RENDERER) names a software rasteriser. */
export function isSoftwareRenderer(renderer: string): boolean {
  return SOFTWARE.test(renderer);
}

/** The quality for a browser whose WebGL renderer is called `renderer`. */
export function qualityFor(renderer: string): RenderQuality {
  const software = isSoftwareRenderer(renderer);
  return { antialias: !software, maxPixelRatio: software ? 1 : 2, shading: software ? 'lambert' : 'standard', renderer };
}

/**
 * Ask the browser which renderer draws WebGL, on a throwaway context (the
 * antialias choice is fixed when the real context is made), then free it.
 */
export function probeRenderer(): string {
  const canvas = document.createElement('canvas');
  const gl = canvas.getContext('webgl2') ?? canvas.getContext('webgl');
  if (gl === null) return '';
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const name = String(gl.getParameter(info !== null ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER) ?? '');
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return name;
}
