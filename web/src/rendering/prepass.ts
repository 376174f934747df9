// The time-free parts of the nine's displacements, computed once per vertex instead
// of every frame (shapebreeder/expr/glsl.py, "the grid's split"): the server's
// prepass shader runs over the model's positions with transform feedback, on the
// GPU, so the values are GLSL's own; they are read back into each cell's `sbStatic`
// attribute, an ordinary vertex buffer. (Drawing straight from the transform-feedback
// buffer cost more per frame than it saved on SwiftShader: docs/design-notes.md.)
// three.js has no transform feedback, so this is raw WebGL2 on three's context,
// which is told afterwards (resetState) that its cached GL state is gone.
import { BufferAttribute, BufferGeometry, DynamicDrawUsage } from 'three';
import type { WebGLRenderer } from 'three';

/** The attribute the split snippet declares (glsl.STATIC_ATTRIBUTE). */
export const STATIC_ATTRIBUTE = 'sbStatic';

const FRAGMENT = '#version 300 es\nprecision highp float;\nout vec4 sbColour;\nvoid main() { sbColour = vec4(0.0); }\n';
const POSITION_LOCATION = 0;

/**
 * Models with more vertices than this draw every cell whole: the copies would take
 * 9 x 4-16 bytes a vertex (the server's own limit for a stored model, meshes.py).
 */
export const MAX_SPLIT_VERTICES = 500_000;

/** Programs kept by source; a nine rarely repeats one, so few are worth keeping. */
const PROGRAM_CACHE = 32;

export class Prepass {
  private readonly gl: WebGL2RenderingContext;
  private readonly programs = new Map<string, WebGLProgram | string>();
  private scratch = new Float32Array(0);
  private positions: {
    geometry: BufferGeometry;
    buffer: WebGLBuffer;
    vao: WebGLVertexArrayObject;
    count: number;
    /** Where the pass writes, count vec4s, before it is read back. */
    output: WebGLBuffer;
  } | null = null;

  constructor(private readonly renderer: WebGLRenderer) {
    this.gl = renderer.getContext() as WebGL2RenderingContext;
  }

  /**
   * Write `source`'s outputs for every vertex of `geometry` into `target` (made by
   * staticAttribute for that geometry) and mark it for upload. Returns null, or why
   * it could not (a compile or link message): the cell should use the whole shader.
   */
  run(source: string, geometry: BufferGeometry, target: BufferAttribute): string | null {
    const program = this.program(source);
    if (typeof program === 'string') return program;
    const gl = this.gl;
    const { vao, count, output } = this.positionsOf(geometry);
    const feedback = gl.createTransformFeedback();
    gl.useProgram(program);
    gl.bindVertexArray(vao);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, feedback);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, output);
    gl.enable(gl.RASTERIZER_DISCARD);
    gl.beginTransformFeedback(gl.POINTS);
    gl.drawArrays(gl.POINTS, 0, count);
    gl.endTransformFeedback();
    gl.disable(gl.RASTERIZER_DISCARD);
    gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, null);
    gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
    gl.deleteTransformFeedback(feedback);
    gl.bindVertexArray(null);
    gl.useProgram(null);
    // Once per nine: the wait for the GPU is paid when the nine change, not per frame.
    if (this.scratch.length !== count * 4) this.scratch = new Float32Array(count * 4);
    gl.bindBuffer(gl.COPY_READ_BUFFER, output);
    gl.getBufferSubData(gl.COPY_READ_BUFFER, 0, this.scratch);
    gl.bindBuffer(gl.COPY_READ_BUFFER, null);
    this.renderer.resetState();
    // Only the components in use: a cell with one part keeps 4 bytes a vertex, not 16
    // (the shader's vec4 reads the rest as 0).
    const size = target.itemSize;
    const values = target.array as Float32Array;
    if (size === 4) values.set(this.scratch);
    else for (let i = 0; i < count; i++) for (let k = 0; k < size; k++) values[i * size + k] = this.scratch[i * 4 + k]!;
    target.needsUpdate = true;
    return null;
  }

  /** `values` floats per vertex of `geometry` (1-4), for run() to fill. */
  staticAttribute(geometry: BufferGeometry, values: number): BufferAttribute {
    const attribute = new BufferAttribute(new Float32Array(geometry.getAttribute('position').count * values), values);
    return attribute.setUsage(DynamicDrawUsage);
  }

  /** Free the programs and the positions' copy (the attributes belong to their geometries). */
  dispose(): void {
    for (const program of this.programs.values()) if (typeof program !== 'string') this.gl.deleteProgram(program);
    this.programs.clear();
    this.releasePositions();
  }

  private program(source: string): WebGLProgram | string {
    const cached = this.programs.get(source);
    if (cached !== undefined) return cached;
    const made = this.link(source);
    if (this.programs.size >= PROGRAM_CACHE) {
      const [oldest, program] = this.programs.entries().next().value as [string, WebGLProgram | string];
      if (typeof program !== 'string') this.gl.deleteProgram(program);
      this.programs.delete(oldest);
    }
    this.programs.set(source, made);
    return made;
  }

  private link(source: string): WebGLProgram | string {
    const gl = this.gl;
    const vertex = this.shader(gl.VERTEX_SHADER, source);
    const fragment = this.shader(gl.FRAGMENT_SHADER, FRAGMENT);
    if (typeof vertex === 'string' || typeof fragment === 'string') {
      if (typeof vertex !== 'string') gl.deleteShader(vertex);
      if (typeof fragment !== 'string') gl.deleteShader(fragment);
      return typeof vertex === 'string' ? vertex : (fragment as string);
    }
    const program = gl.createProgram();
    gl.attachShader(program, vertex);
    gl.attachShader(program, fragment);
    gl.bindAttribLocation(program, POSITION_LOCATION, 'position');
    gl.transformFeedbackVaryings(program, [STATIC_ATTRIBUTE], gl.INTERLEAVED_ATTRIBS);
    gl.linkProgram(program);
    gl.deleteShader(vertex);
    gl.deleteShader(fragment);
    if (gl.getProgramParameter(program, gl.LINK_STATUS) !== true) {
      const log = gl.getProgramInfoLog(program) ?? 'the prepass did not link';
      gl.deleteProgram(program);
      return log;
    }
    return program;
  }

  private shader(type: number, source: string): WebGLShader | string {
    const gl = this.gl;
    const shader = gl.createShader(type);
    if (shader === null) return 'no shader';
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (gl.getShaderParameter(shader, gl.COMPILE_STATUS) !== true) {
      const log = gl.getShaderInfoLog(shader) ?? 'the prepass did not compile';
      gl.deleteShader(shader);
      return log;
    }
    return shader;
  }

  /** The positions in a buffer and vertex array of our own: three's are its own business. */
  private positionsOf(geometry: BufferGeometry): { vao: WebGLVertexArrayObject; count: number; output: WebGLBuffer } {
    if (this.positions?.geometry === geometry) return this.positions;
    this.releasePositions();
    const gl = this.gl;
    const position = geometry.getAttribute('position');
    const data = new Float32Array(position.count * 3);
    for (let i = 0; i < position.count; i++) {
      data[3 * i] = position.getX(i);
      data[3 * i + 1] = position.getY(i);
      data[3 * i + 2] = position.getZ(i);
    }
    const vao = gl.createVertexArray();
    const buffer = gl.createBuffer();
    const output = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, output);
    gl.bufferData(gl.ARRAY_BUFFER, position.count * 16, gl.DYNAMIC_READ);
    gl.bindVertexArray(vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, buffer);
    gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
    gl.enableVertexAttribArray(POSITION_LOCATION);
    gl.vertexAttribPointer(POSITION_LOCATION, 3, gl.FLOAT, false, 0, 0);
    gl.bindVertexArray(null);
    gl.bindBuffer(gl.ARRAY_BUFFER, null);
    this.positions = { geometry, buffer, vao, count: position.count, output };
    return this.positions;
  }

  private releasePositions(): void {
    if (this.positions === null) return;
    this.gl.deleteVertexArray(this.positions.vao);
    this.gl.deleteBuffer(this.positions.buffer);
    this.gl.deleteBuffer(this.positions.output);
    this.positions = null;
  }
}

/** A geometry that shares `base`'s attributes and index, plus `staticValues` as sbStatic (replace it with setAttribute). */
export function cellGeometry(base: BufferGeometry, staticValues: BufferAttribute): BufferGeometry {
  const geometry = new BufferGeometry();
  for (const [name, attribute] of Object.entries(base.attributes)) geometry.setAttribute(name, attribute);
  geometry.setIndex(base.index);
  geometry.setAttribute(STATIC_ATTRIBUTE, staticValues);
  geometry.boundingBox = base.boundingBox;
  geometry.boundingSphere = base.boundingSphere;
  return geometry;
}
