// One set of controls for all nine cells: OrbitControls move a master camera, and
// each cell's camera copies its pose before that cell is drawn.
import { MathUtils, PerspectiveCamera, Vector3 } from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { MODEL_EXTENT } from './models';

/** Vertical field of view, in degrees, of a cell at least as wide as it is tall. */
export const FIELD_OF_VIEW = 35;

/**
 * Radius of the sphere each cell frames: the model's half extent plus room for
 * the displacement, which the shader clamps.
 */
export const FRAMED_RADIUS = MODEL_EXTENT * 0.62;

/**
 * The vertical field of view that keeps `fov` degrees across the narrower side of
 * a cell of `aspect` (width / height), so a tall cell does not crop the model.
 */
export function fitVerticalFov(fov: number, aspect: number): number {
  if (aspect >= 1) return fov;
  const half = Math.tan(MathUtils.degToRad(fov) / 2) / aspect;
  return MathUtils.radToDeg(2 * Math.atan(half));
}

/** Distance at which a sphere of `radius` fills a view of `fov` degrees. */
export function framingDistance(radius: number, fov: number): number {
  return radius / Math.sin(MathUtils.degToRad(fov) / 2);
}

/** Room left around a framed box: its corners stay within 1 / FRAME_MARGIN of the view. */
const FRAME_MARGIN = 1.08;

/** How far one key press turns or zooms the view. */
export const KEY_ORBIT_RADIANS = MathUtils.degToRad(10);
export const KEY_ZOOM_FACTOR = 1.15;

export class CameraRig {
  readonly master = new PerspectiveCamera(FIELD_OF_VIEW, 1, 0.1, 1000);
  readonly cameras: PerspectiveCamera[];
  readonly controls: OrbitControls;
  /** True once the person turned, zoomed or panned since the view was last framed. */
  moved = false;

  constructor(element: HTMLElement, count: number) {
    this.cameras = Array.from({ length: count }, () => new PerspectiveCamera(FIELD_OF_VIEW, 1, 0.1, 1000));
    const distance = framingDistance(FRAMED_RADIUS, FIELD_OF_VIEW);
    // Slightly above and to the side, so the first view shows depth.
    this.master.position.copy(new Vector3(0.25, 0.2, 1).normalize().multiplyScalar(distance));
    this.controls = new OrbitControls(this.master, element);
    this.controls.target.set(0, 0, 0);
    this.controls.enableDamping = false;
    this.controls.minDistance = distance * 0.25;
    this.controls.maxDistance = distance * 4;
    // Keys come through the page's shortcut table (ui/shortcuts.ts), not OrbitControls'.
    this.controls.update();
    this.controls.saveState();
    // 'start' and 'end' bracket the person's pointer or wheel (never update()); a
    // press that changes nothing is a click, a pick, and leaves the view framed.
    let interacting = false;
    this.controls.addEventListener('start', () => (interacting = true));
    this.controls.addEventListener('end', () => (interacting = false));
    this.controls.addEventListener('change', () => {
      if (interacting) this.moved = true;
    });
  }

  /**
   * Look at the centre of the box `low`–`high` along the current direction, from
   * the nearest distance at which all its corners lie inside FIELD_OF_VIEW (the
   * narrower side of any cell); zoom limits follow. Counts as not moved since.
   */
  frame(low: [number, number, number], high: [number, number, number]): void {
    const centre = new Vector3(...low).add(new Vector3(...high)).multiplyScalar(0.5);
    const back = this.master.position.clone().sub(this.controls.target);
    if (back.lengthSq() === 0) back.set(0, 0, 1);
    back.normalize();
    // The camera's axes stay as they are: only its distance and target change.
    this.master.updateMatrixWorld();
    const right = new Vector3().setFromMatrixColumn(this.master.matrixWorld, 0).normalize();
    const up = new Vector3().crossVectors(back, right).normalize();
    const slope = Math.tan(MathUtils.degToRad(FIELD_OF_VIEW) / 2) / FRAME_MARGIN;
    let distance = this.master.near * 2;
    for (const x of [low[0], high[0]]) {
      for (const y of [low[1], high[1]]) {
        for (const z of [low[2], high[2]]) {
          const corner = new Vector3(x, y, z).sub(centre);
          const reach = Math.max(Math.abs(corner.dot(right)), Math.abs(corner.dot(up))) / slope;
          distance = Math.max(distance, corner.dot(back) + reach);
        }
      }
    }
    this.controls.target.copy(centre);
    this.master.position.copy(centre).addScaledVector(back, distance);
    this.controls.minDistance = distance * 0.25;
    this.controls.maxDistance = distance * 4;
    this.controls.update();
    this.moved = false;
  }

  /** Turn the view around the target: positive `left` turns the model to the right. */
  orbit(left: number, up: number): void {
    this.moved = true;
    if (left !== 0) this.controls.rotateLeft(left);
    if (up !== 0) this.controls.rotateUp(up);
  }

  /** Zoom in by `factor` (> 1), or out (< 1). */
  zoom(factor: number): void {
    this.moved = true;
    // OrbitControls' dollyIn(s) multiplies the distance by s (its wheel passes s < 1
    // to come closer): given the factor itself, + had moved the camera away.
    if (factor > 1) this.controls.dollyIn(1 / factor);
    else if (factor < 1) this.controls.dollyOut(factor);
    this.controls.update();
  }

  /** Back to the first view's direction (then frame it again). */
  reset(): void {
    this.controls.reset();
    this.moved = false;
  }

  /** The shared view, in plain numbers (for tests). */
  pose(): { target: number[]; position: number[]; zoom: number } {
    return { target: this.controls.target.toArray(), position: this.master.position.toArray(), zoom: this.master.zoom };
  }

  /**
   * OrbitControls pan by the canvas's height; a cell is `canvasHeight / cellHeight`
   * times smaller, so scale the pan to keep the model under the pointer.
   */
  fitPanToCell(canvasHeight: number, cellHeight: number): void {
    this.controls.panSpeed = cellHeight > 0 ? canvasHeight / cellHeight : 1;
  }

  /** Listen for any change of the shared view. */
  onChange(listener: () => void): void {
    this.controls.addEventListener('change', listener);
  }

  /** Copy the master pose to cell `index`'s camera, fitted to a cell of `aspect`. */
  cameraFor(index: number, aspect: number): PerspectiveCamera {
    const camera = this.cameras[index];
    if (camera === undefined) throw new RangeError(`No camera for cell ${index}`);
    camera.position.copy(this.master.position);
    camera.quaternion.copy(this.master.quaternion);
    camera.aspect = aspect;
    camera.fov = fitVerticalFov(FIELD_OF_VIEW, aspect);
    camera.updateProjectionMatrix();
    camera.updateMatrixWorld();
    return camera;
  }

  dispose(): void {
    this.controls.dispose();
  }
}
