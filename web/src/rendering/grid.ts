// The grid: one WebGLRenderer on one canvas, nine scissored viewports (after three's
// webgl_multiple_elements example), nine meshes sharing one model's vertex buffers.
// A cell whose displacement has time-free parts reads them from its own attribute,
// computed once per nine (prepass.ts). One cell can fill the canvas alone ("solo");
// the others then are not drawn.
import {
  Color,
  DirectionalLight,
  HemisphereLight,
  Mesh,
  Scene,
  Vector3,
  WebGLRenderer,
} from 'three';
import type { BufferAttribute, BufferGeometry, Camera, Material, Object3D, WebGLProgram } from 'three';
import type { Individual } from '../data/api';
import { CameraRig } from './cameras';
import type { Box } from './framing';
import { CELL_COUNT, cellAt, layoutCells, soloCells, toGlRect } from './layout';
import type { Rect } from './layout';
import { createDisplacementMaterial, createDisplacementUniforms, programKey } from './shaders';
import { MODEL_EXTENT } from './models';
import { VisibilityCheck } from './visibility';
import { MAX_SPLIT_VERTICES, Prepass, STATIC_ATTRIBUTE, cellGeometry } from './prepass';
import { probeRenderer, qualityFor } from './renderQuality';
import type { RenderQuality } from './renderQuality';

export const BACKGROUND = new Color(0x3b3f45);
const GAP_COLOUR = new Color(0x1e2023);
const GAP = 2;
// The key light sits above and to the left of the viewer, in camera space.
const KEY_LIGHT_OFFSET = new Vector3(-0.9, 0.7, 0.35);

/** A cell's lights in `scene`: a sky/ground fill and the key light it returns (see placeKeyLight). */
export function addCellLights(scene: Scene): DirectionalLight {
  const key = new DirectionalLight(0xfff8ee, 2.0);
  scene.add(new HemisphereLight(0xdde4ee, 0x1c1a18, 0.9), key);
  return key;
}

/** Put the key light above and to the left of `camera` (whose world matrix is current). */
export function placeKeyLight(light: DirectionalLight, camera: Object3D): void {
  light.position.copy(camera.localToWorld(KEY_LIGHT_OFFSET.clone().multiplyScalar(20)));
}

/**
 * What the grid tells the page about each cell (ui/cellOverlays is the one in use):
 * an interface here, so rendering never imports from ui.
 */
export interface CellReport {
  place(rects: Rect[]): void;
  showCaption(index: number, text: string | null): void;
  showError(index: number, message: string | null): void;
  showNote(index: number, message: string | null): void;
}

export interface GridInfo {
  programs: number;
  /** three's geometries: the model's, and at most one per cell that reads time-free parts. */
  geometries: number;
  /** Distinct vertex buffers the nine draw: 1, however many geometries share them. */
  models: number;
  /** Cells drawn with their time-free parts computed once (prepass.ts), not every frame. */
  split: number;
  /** The cells' material types (renderQuality.ts chooses), each once. */
  materials: string[];
  /** What the context was made with (renderQuality.ts) and what it got. */
  quality: RenderQuality & { multisampled: boolean; pixelRatio: number };
}

export class Grid {
  readonly canvas: HTMLCanvasElement;
  readonly renderer: WebGLRenderer;
  readonly uniforms = createDisplacementUniforms();
  /** Multisampling and canvas density, chosen by who draws WebGL (renderQuality.ts). */
  readonly quality: RenderQuality;
  readonly rig: CameraRig;
  readonly overlays: CellReport;
  private readonly scene = new Scene();
  private readonly keyLight: DirectionalLight;
  private readonly meshes: Mesh[] = [];
  private readonly visibility: VisibilityCheck;
  private individuals: Individual[] = [];
  /** The model every cell shows, and per cell its copy with a time-free attribute (made when first needed). */
  private base: BufferGeometry | null = null;
  private cellGeometries: Array<{ geometry: BufferGeometry; values: BufferAttribute } | null> = [];
  /** The GLSL each cell is drawn with (the split form, or the whole one) and its program key, hashed once. */
  private cellForms: Array<{ glsl: string; key: string } | null> = [];
  private readonly prepass: Prepass;
  /** Compile outcome per program key: null when it compiled, else the message. */
  private readonly programErrors = new Map<string, string | null>();
  private compilingKey: string | null = null;
  private rects: Rect[] = [];
  private solo: number | null = null;
  private width = 0;
  private height = 0;
  private layoutChanged = true;
  private readonly geometryListeners: Array<() => void> = [];

  constructor(canvas: HTMLCanvasElement, overlays: CellReport) {
    this.canvas = canvas;
    this.quality = qualityFor(probeRenderer());
    this.renderer = new WebGLRenderer({ canvas, antialias: this.quality.antialias });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, this.quality.maxPixelRatio));
    this.renderer.debug.onShaderError = (gl, _program, vertexShader, fragmentShader) => {
      const log = [gl.getShaderInfoLog(vertexShader), gl.getShaderInfoLog(fragmentShader)].join('\n');
      if (this.compilingKey !== null) this.programErrors.set(this.compilingKey, shaderMessage(log));
      // Every program is compiled and checked in compileCells first; this is a bug.
      else console.error(`shapebreeder: a shader failed outside compileCells: ${log}`);
    };
    this.rig = new CameraRig(canvas, CELL_COUNT);
    this.overlays = overlays;
    this.visibility = new VisibilityCheck(this.renderer.getContext() as WebGL2RenderingContext, CELL_COUNT);
    this.keyLight = addCellLights(this.scene);
    this.prepass = new Prepass(this.renderer);
    this.resizeIfNeeded();
  }

  /** The box of the model on show, undisplaced (MODEL_EXTENT across when none yet). */
  modelBox(): Box {
    const box = this.base?.boundingBox;
    if (box === null || box === undefined || box.isEmpty()) {
      const half = MODEL_EXTENT / 2;
      return { low: [-half, -half, -half], high: [half, half, half] };
    }
    return { low: box.min.toArray(), high: box.max.toArray() };
  }

  /** Show `geometry` (normalised) in every cell; the nine meshes share it. */
  setGeometry(geometry: BufferGeometry): void {
    const previous = this.base;
    this.base = geometry;
    if (this.meshes.length === 0) {
      for (let i = 0; i < CELL_COUNT; i++) {
        const mesh = new Mesh(geometry);
        // The displacement moves vertices past the bounding sphere; never cull.
        mesh.frustumCulled = false;
        mesh.visible = false;
        this.meshes.push(mesh);
        this.scene.add(mesh);
      }
    } else {
      for (const mesh of this.meshes) mesh.geometry = geometry;
    }
    if (previous !== null && previous !== geometry) {
      // The copies share the old model's buffers, which go with it.
      for (const cell of this.cellGeometries) cell?.geometry.dispose();
      this.cellGeometries = [];
      previous.dispose();
    }
    // The time-free parts are values at this model's vertices.
    if (this.individuals.length > 0) this.showCells();
    for (const listener of this.geometryListeners) listener();
  }

  /** Call `listener` after each new model geometry. */
  onGeometry(listener: () => void): void {
    this.geometryListeners.push(listener);
  }

  /** Show these individuals, one per cell; disposes the materials they replace. */
  setIndividuals(individuals: Individual[]): void {
    if (this.meshes.length === 0) throw new Error('Grid.setGeometry must come before setIndividuals');
    this.individuals = individuals.slice(0, CELL_COUNT);
    this.showCells();
    this.forgetOldPrograms();
    this.visibility.reset();
    for (let i = 0; i < CELL_COUNT; i++) this.overlays.showNote(i, null);
  }

  /** Give each cell its individual's material (split where it can be) and compile it. */
  private showCells(): void {
    const old = this.meshes.map((mesh) => mesh.material as Material);
    this.meshes.forEach((mesh, i) => {
      const individual = this.individuals[i];
      this.overlays.showCaption(i, individual?.text ?? null);
      const glsl = individual === undefined ? null : this.splitCell(i, individual) ?? this.wholeCell(i, individual);
      this.cellForms[i] = glsl === null ? null : { glsl, key: programKey(glsl) };
      mesh.material = glsl === null ? [] : createDisplacementMaterial(glsl, this.uniforms, this.quality.shading);
    });
    this.compileCells();
    // Programs still used by a survivor stay; three releases the rest with their material.
    for (const material of old) if (!Array.isArray(material)) material.dispose();
  }

  /** Cell `index` on its copy of the model, its time-free parts computed: the split GLSL, or null if it has none or they fail. */
  private splitCell(index: number, individual: Individual): string | null {
    const split = individual.split;
    if (split === null || split === undefined || this.base === null) return null;
    if (this.base.getAttribute('position').count > MAX_SPLIT_VERTICES) return null;
    let cell = this.cellGeometries[index] ?? null;
    if (cell === null) {
      const values = this.prepass.staticAttribute(this.base, split.values);
      cell = { geometry: cellGeometry(this.base, values), values };
      this.cellGeometries[index] = cell;
    } else if (cell.values.itemSize !== split.values) {
      // A new attribute, so three binds it afresh (nothing keeps the old one's buffer: it is collected).
      cell.values = this.prepass.staticAttribute(this.base, split.values);
      cell.geometry.setAttribute(STATIC_ATTRIBUTE, cell.values);
    }
    const failure = this.prepass.run(split.prepass, this.base, cell.values);
    if (failure !== null) {
      console.warn(`shapebreeder: cell ${index + 1} computes every part each frame: ${shaderMessage(failure)}`);
      return null;
    }
    this.meshes[index]!.geometry = cell.geometry;
    return split.glsl;
  }

  private wholeCell(index: number, individual: Individual): string {
    if (this.base !== null) this.meshes[index]!.geometry = this.base;
    return individual.glsl;
  }

  /** Show cell `index` alone, filling the canvas; null shows all nine. */
  setSolo(index: number | null): void {
    if (index === this.solo) return;
    this.solo = index;
    this.layoutChanged = true;
    this.resizeIfNeeded();
  }

  get soloCell(): number | null {
    return this.solo;
  }

  /** The cell under a point in canvas CSS pixels, or null. */
  cellAt(x: number, y: number): number | null {
    return cellAt(this.rects, x, y);
  }

  /** Draw every visible cell now. */
  render(now = performance.now()): void {
    this.resizeIfNeeded();
    const renderer = this.renderer;
    renderer.setScissorTest(false);
    renderer.setClearColor(GAP_COLOUR);
    renderer.clear();
    renderer.setScissorTest(true);
    renderer.setClearColor(BACKGROUND);
    this.rig.master.updateMatrixWorld();
    placeKeyLight(this.keyLight, this.rig.master);
    const check = this.visibility.begin(now);
    this.rects.forEach((rect, i) => {
      if (rect.w === 0 || rect.h === 0) return;
      const gl = toGlRect(rect, this.height);
      renderer.setViewport(gl.x, gl.y, gl.w, gl.h);
      renderer.setScissor(gl.x, gl.y, gl.w, gl.h);
      const drawable = this.drawable(i);
      this.meshes.forEach((mesh, j) => (mesh.visible = j === i && drawable));
      if (check && drawable) this.visibility.beginCell(i);
      renderer.render(this.scene, this.rig.cameraFor(i, rect.w / Math.max(1, rect.h)));
      if (check && drawable) this.visibility.endCell();
    });
    this.visibility.end();
  }

  /**
   * Read the cells' visibility once the GPU has answered (never waiting for it) and
   * say in a cell when nothing of its shape was drawn. True when a frame is wanted
   * to check again (the view changed since the last check).
   */
  poll(now = performance.now()): boolean {
    const result = this.visibility.poll(now);
    if (result !== null) {
      const t = this.uniforms.sbTime.value.toFixed(1);
      result.forEach((visible, i) => {
        if (visible === null) return;
        this.overlays.showNote(i, visible ? null : `Nothing to see at t = ${t} s: this shape has collapsed or left the view.`);
      });
    }
    return this.visibility.wantsFrame(now);
  }

  /** Each cell's rectangle in CSS pixels from the canvas's top-left (0 × 0 when hidden). */
  cells(): Rect[] {
    return this.rects.map((rect) => ({ ...rect }));
  }

  /** The clear colour of a cell, as sRGB bytes. */
  background(): [number, number, number] {
    const hex = BACKGROUND.getHex();
    return [(hex >> 16) & 255, (hex >> 8) & 255, hex & 255];
  }

  info(): GridInfo {
    return {
      programs: this.renderer.info.programs?.length ?? 0,
      geometries: this.renderer.info.memory.geometries,
      models: new Set(this.meshes.map((mesh) => mesh.geometry.getAttribute('position'))).size,
      split: this.cellForms.filter((form, i) => form !== null && form.glsl !== this.individuals[i]?.glsl).length,
      materials: [...new Set(this.meshes.flatMap((mesh) => (Array.isArray(mesh.material) ? [] : [mesh.material.type])))],
      quality: {
        ...this.quality,
        multisampled: this.renderer.getContext().getContextAttributes()?.antialias === true,
        pixelRatio: this.renderer.getPixelRatio(),
      },
    };
  }

  /** Compile each cell's program before it is drawn, so a broken one never is. */
  private compileCells(): void {
    const camera = this.rig.cameraFor(0, 1);
    this.meshes.forEach((mesh, i) => {
      const individual = this.individuals[i];
      if (individual === undefined) return this.overlays.showError(i, null);
      let message = this.compileCell(mesh, this.cellForms[i]!.key, camera);
      if (message !== null && this.cellForms[i]!.glsl !== individual.glsl) {
        // The split form failed where the whole may not: draw the whole.
        (mesh.material as Material).dispose();
        const glsl = this.wholeCell(i, individual);
        this.cellForms[i] = { glsl, key: programKey(glsl) };
        mesh.material = createDisplacementMaterial(glsl, this.uniforms, this.quality.shading);
        message = this.compileCell(mesh, this.cellForms[i]!.key, camera);
      }
      this.overlays.showError(i, message === null ? null : `This shader did not compile: ${message}`);
    });
  }

  /** Compile `mesh`'s program (program key `key`) once; null when it compiled, else the message. */
  private compileCell(mesh: Mesh, key: string, camera: Camera): string | null {
    if (!this.programErrors.has(key)) {
      this.compilingKey = key;
      try {
        this.renderer.compile(mesh, camera, this.scene);
        if (!this.linked(mesh.material as Material) && !this.programErrors.has(key)) {
          this.programErrors.set(key, 'the program did not link');
        }
        if (!this.programErrors.has(key)) this.programErrors.set(key, null);
      } catch (error) {
        this.programErrors.set(key, error instanceof Error ? error.message : String(error));
      } finally {
        this.compilingKey = null;
      }
    }
    return this.programErrors.get(key) ?? null;
  }

  /** Keep compile outcomes only for the programs on show, so the map stays small. */
  private forgetOldPrograms(): void {
    const current = new Set(this.cellForms.flatMap((form) => (form === null ? [] : [form.key])));
    for (const key of this.programErrors.keys()) if (!current.has(key)) this.programErrors.delete(key);
  }

  /**
   * Whether `material`'s program linked. three checks (and calls onShaderError) on a
   * program's first use, which compile() does not reach; getUniforms() is that use.
   */
  private linked(material: Material): boolean {
    const properties = this.renderer.properties.get(material) as { currentProgram?: WebGLProgram };
    const program = properties.currentProgram;
    if (program === undefined) return false;
    program.getUniforms();
    const gl = this.renderer.getContext();
    return gl.getProgramParameter(program.program as globalThis.WebGLProgram, gl.LINK_STATUS) === true;
  }

  private drawable(index: number): boolean {
    const form = this.cellForms[index];
    return this.individuals[index] !== undefined && form !== null && form !== undefined && this.programErrors.get(form.key) === null;
  }

  private resizeIfNeeded(): void {
    const width = this.canvas.clientWidth;
    const height = this.canvas.clientHeight;
    if (width === this.width && height === this.height && !this.layoutChanged) return;
    if (width !== this.width || height !== this.height) this.renderer.setSize(width, height, false);
    this.width = width;
    this.height = height;
    this.layoutChanged = false;
    this.rects = this.solo === null ? layoutCells(width, height, GAP) : soloCells(width, height, this.solo);
    this.overlays.place(this.rects);
    const cellHeight = this.rects.find((rect) => rect.h > 0)?.h ?? height;
    this.rig.fitPanToCell(height, cellHeight);
  }
}

/** The first error lines of a shader info log, without ANGLE's line prefixes. */
export function shaderMessage(log: string): string {
  const lines = log
    .split('\n')
    .map((line) => line.trim())
    .filter((line) => line !== '')
    .map((line) => line.replace(/^ERROR:\s*\d+:\d+:\s*/, ''));
  return lines.slice(0, 2).join('; ') || 'unknown error';
}
