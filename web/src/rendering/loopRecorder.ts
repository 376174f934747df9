// One loop of the animation as a video file, from frames drawn at fixed times, so the
// file is the same whatever the machine's speed: frame k shows t = -10 + k / fps, and
// one loop is the front end's 20 s at speed 1x (clock.ts). WebM (VP8) goes through
// WebCodecs' VideoEncoder and webm-muxer; GIF through gifenc.
import { ArrayBufferTarget, Muxer } from 'webm-muxer';
import { GIFEncoder, applyPalette, quantize } from 'gifenc';
import { TIME_MAX, TIME_MIN } from './clock';

export const LOOP_SECONDS = TIME_MAX - TIME_MIN;

/** What a loop is recorded from: a canvas, and how to draw it at time t. */
export interface LoopSource {
  canvas: HTMLCanvasElement;
  render(t: number): void;
}

export interface RecordOptions {
  fps: number;
  /** The file's largest side in pixels (the canvas is scaled down to it). */
  maxSize: number;
  progress?: (done: number, total: number) => void;
}

export const WEBM_DEFAULTS: RecordOptions = { fps: 30, maxSize: 720 };
export const GIF_DEFAULTS: RecordOptions = { fps: 10, maxSize: 360 };

/** The times of one loop's frames: t = -10 + k / fps, for k = 0 .. 20 fps - 1 (t = 10 is the next -10). */
export function loopTimes(fps: number): number[] {
  const count = Math.round(LOOP_SECONDS * fps);
  return Array.from({ length: count }, (_, k) => TIME_MIN + k / fps);
}

/** Even width and height (VP8 wants them) with the canvas's aspect, the largest side at most maxSize. */
export function frameSize(width: number, height: number, maxSize: number): { width: number; height: number } {
  const scale = Math.min(1, maxSize / Math.max(width, height, 1));
  const even = (value: number) => Math.max(2, 2 * Math.round((value * scale) / 2));
  return { width: even(width), height: even(height) };
}

function frameCanvas(source: LoopSource, maxSize: number): { canvas: HTMLCanvasElement; context: CanvasRenderingContext2D } {
  const size = frameSize(source.canvas.width, source.canvas.height, maxSize);
  const canvas = document.createElement('canvas');
  canvas.width = size.width;
  canvas.height = size.height;
  const context = canvas.getContext('2d', { willReadFrequently: true });
  if (context === null) throw new Error('This browser has no 2D canvas to scale the frames with.');
  return { canvas, context };
}

/** Let the page breathe (and the progress show) between frames. */
const breathe = () => new Promise<void>((resolve) => setTimeout(resolve, 0));

function drawFrame(source: LoopSource, t: number, context: CanvasRenderingContext2D): void {
  source.render(t);
  // In the same task as the render, so the WebGL drawing buffer still holds the frame.
  context.drawImage(source.canvas, 0, 0, context.canvas.width, context.canvas.height);
}

export async function recordWebm(source: LoopSource, options: RecordOptions = WEBM_DEFAULTS): Promise<Blob> {
  if (typeof VideoEncoder === 'undefined') throw new Error('This browser cannot encode video (it has no WebCodecs VideoEncoder).');
  const { canvas, context } = frameCanvas(source, options.maxSize);
  const { width, height } = canvas;
  const muxer = new Muxer({ target: new ArrayBufferTarget(), video: { codec: 'V_VP8', width, height, frameRate: options.fps } });
  let failure: unknown = null;
  const encoder = new VideoEncoder({
    output: (chunk, meta) => muxer.addVideoChunk(chunk, meta),
    error: (error) => (failure = error),
  });
  encoder.configure({ codec: 'vp8', width, height, bitrate: 4_000_000, framerate: options.fps });
  const times = loopTimes(options.fps);
  const frameMicros = 1e6 / options.fps;
  for (const [k, t] of times.entries()) {
    drawFrame(source, t, context);
    const frame = new VideoFrame(canvas, { timestamp: Math.round(k * frameMicros), duration: Math.round(frameMicros) });
    encoder.encode(frame, { keyFrame: k % (2 * options.fps) === 0 });
    frame.close();
    options.progress?.(k + 1, times.length);
    if (failure !== null) break;
    await breathe();
  }
  await encoder.flush();
  encoder.close();
  if (failure !== null) throw failure instanceof Error ? failure : new Error(String(failure));
  muxer.finalize();
  return new Blob([muxer.target.buffer], { type: 'video/webm' });
}

export async function recordGif(source: LoopSource, options: RecordOptions = GIF_DEFAULTS): Promise<Blob> {
  const { canvas, context } = frameCanvas(source, options.maxSize);
  const gif = GIFEncoder();
  const times = loopTimes(options.fps);
  const delay = Math.round(1000 / options.fps);
  for (const [k, t] of times.entries()) {
    drawFrame(source, t, context);
    const { data } = context.getImageData(0, 0, canvas.width, canvas.height);
    const palette = quantize(data, 256);
    gif.writeFrame(applyPalette(data, palette), canvas.width, canvas.height, { palette, delay });
    options.progress?.(k + 1, times.length);
    await breathe();
  }
  gif.finish();
  return new Blob([gif.bytes()], { type: 'image/gif' });
}
