// One shape drawn alone through the grid's renderer into an offscreen render target,
// then copied into a 2D canvas: the thumbnail of a saved perturbation, and the large
// live preview of a gallery item. Lit and shaded as a cell is (grid.ts), on the same
// uniforms, so it looks like the cell it came from.
//
//   const view = new OffscreenView(grid.renderer, grid.uniforms, grid.quality.shading);
//   const png = view.snapshot(geometry, individual.glsl, grid.rig.master, 256);
import { Color, Mesh, PerspectiveCamera, SRGBColorSpace, Scene, WebGLRenderTarget } from 'three';
import type { BufferGeometry, DirectionalLight, Material, Object3D, WebGLRenderer } from 'three';
import { FIELD_OF_VIEW, fitVerticalFov } from './cameras';
import { BACKGROUND, addCellLights, placeKeyLight } from './grid';
import { createDisplacementMaterial } from './shaders';
import type { DisplacementUniforms } from './shaders';
import type { Shading } from './renderQuality';

export class OffscreenView {
  private readonly scene = new Scene();
  private readonly keyLight: DirectionalLight;
  private readonly mesh = new Mesh();
  private readonly camera = new PerspectiveCamera(FIELD_OF_VIEW, 1, 0.1, 1000);
  private target: WebGLRenderTarget | null = null;
  private pixels = new Uint8Array(0);
  private glsl: string | null = null;

  constructor(
    private readonly renderer: WebGLRenderer,
    private readonly uniforms: DisplacementUniforms,
    /** The grid's (renderQuality.ts), so a picture looks like its cell. */
    private readonly shading: Shading,
  ) {
    this.keyLight = addCellLights(this.scene);
    // The displacement moves vertices past the bounding sphere; never cull.
    this.mesh.frustumCulled = false;
    this.scene.add(this.mesh);
  }

  /**
   * Draw `glsl`'s deformation of `geometry`, seen from `pose` (a camera's position
   * and orientation), into `canvas` at its size. The uniforms' time and amplitude
   * are whatever they hold now.
   */
  draw(canvas: HTMLCanvasElement, geometry: BufferGeometry, glsl: string, pose: Object3D): void {
    const { width, height } = canvas;
    const context = canvas.getContext('2d');
    if (context === null || width === 0 || height === 0) return;
    const image = context.createImageData(width, height);
    this.render(geometry, glsl, pose, width, height, image.data);
    context.putImageData(image, 0, 0);
  }

  /** A `size` × `size` PNG (data: URL) of the shape, as draw() makes it. */
  snapshot(geometry: BufferGeometry, glsl: string, pose: Object3D, size = 256): string {
    const canvas = document.createElement('canvas');
    canvas.width = size;
    canvas.height = size;
    this.draw(canvas, geometry, glsl, pose);
    return canvas.toDataURL('image/png');
  }

  /** Free the render target and the material (the geometry belongs to the caller). */
  dispose(): void {
    this.target?.dispose();
    this.target = null;
    (this.mesh.material as Material).dispose();
    this.glsl = null;
  }

  /** Render into the target and read it back top row first, as sRGB bytes, into `out`. */
  private render(geometry: BufferGeometry, glsl: string, pose: Object3D, width: number, height: number, out: Uint8ClampedArray): void {
    const renderer = this.renderer;
    if (this.glsl !== glsl) {
      (this.mesh.material as Material).dispose();
      this.mesh.material = createDisplacementMaterial(glsl, this.uniforms, this.shading);
      this.glsl = glsl;
    }
    this.mesh.geometry = geometry;
    const target = this.targetOf(width, height);
    pose.updateMatrixWorld();
    pose.getWorldPosition(this.camera.position);
    pose.getWorldQuaternion(this.camera.quaternion);
    this.camera.aspect = width / height;
    this.camera.fov = fitVerticalFov(FIELD_OF_VIEW, this.camera.aspect);
    this.camera.updateProjectionMatrix();
    this.camera.updateMatrixWorld();
    placeKeyLight(this.keyLight, this.camera);

    const previousTarget = renderer.getRenderTarget();
    const previousClear = renderer.getClearColor(new Color());
    const previousAlpha = renderer.getClearAlpha();
    renderer.setRenderTarget(target);
    renderer.setClearColor(BACKGROUND, 1);
    renderer.clear();
    renderer.render(this.scene, this.camera);
    if (this.pixels.length !== width * height * 4) this.pixels = new Uint8Array(width * height * 4);
    renderer.readRenderTargetPixels(target, 0, 0, width, height, this.pixels);
    renderer.setRenderTarget(previousTarget);
    renderer.setClearColor(previousClear, previousAlpha);

    // GL rows start at the bottom.
    const row = width * 4;
    for (let y = 0; y < height; y++) {
      out.set(this.pixels.subarray((height - 1 - y) * row, (height - y) * row), y * row);
    }
  }

  private targetOf(width: number, height: number): WebGLRenderTarget {
    if (this.target === null || this.target.width !== width || this.target.height !== height) {
      this.target?.dispose();
      // An sRGB target stores what the screen would show; 4× MSAA like the canvas.
      this.target = new WebGLRenderTarget(width, height, { samples: 4, colorSpace: SRGBColorSpace });
    }
    return this.target;
  }
}
