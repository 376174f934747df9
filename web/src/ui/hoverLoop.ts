// A gallery card plays a short loop while the pointer is on it: the still thumbnail is
// swapped for a canvas drawn live (the whole -10..10 loop in HOVER_LOOP_SECONDS), and
// back when the pointer leaves. Not for people who asked for reduced motion.
import { TIME_MAX, TIME_MIN } from '../rendering/clock';
import { el } from './dom';

export const HOVER_LOOP_SECONDS = 5;
const SIZE = 256;

export interface HoverLoopActions {
  glsl(): Promise<string>;
  /** Draw the shape into `canvas` at time t. */
  draw(canvas: HTMLCanvasElement, glsl: string, t: number): void;
}

/** The loop's t, `elapsed` ms after the pointer came: the whole loop in HOVER_LOOP_SECONDS. */
export function hoverTime(elapsed: number): number {
  const span = TIME_MAX - TIME_MIN;
  const fraction = (elapsed / 1000 / HOVER_LOOP_SECONDS) % 1;
  return TIME_MIN + fraction * span;
}

export function bindHoverLoop(card: HTMLElement, picture: HTMLElement, actions: HoverLoopActions): void {
  if (window.matchMedia?.('(prefers-reduced-motion: reduce)').matches) return;
  let frame = 0;
  let canvas: HTMLCanvasElement | null = null;
  let hovered = false;
  card.addEventListener('pointerenter', () => {
    hovered = true;
    void actions.glsl().then((glsl) => {
      if (!hovered || canvas !== null) return;
      canvas = el('canvas', { className: 'gallery-thumb gallery-hover', attrs: { width: SIZE, height: SIZE, 'aria-hidden': 'true' } });
      picture.replaceWith(canvas);
      const since = performance.now();
      const tick = (now: number) => {
        if (canvas === null) return;
        actions.draw(canvas, glsl, hoverTime(now - since));
        canvas.dataset['frames'] = String(Number(canvas.dataset['frames'] ?? '0') + 1);
        frame = requestAnimationFrame(tick);
      };
      frame = requestAnimationFrame(tick);
    }, () => undefined);
  });
  card.addEventListener('pointerleave', () => {
    hovered = false;
    cancelAnimationFrame(frame);
    canvas?.replaceWith(picture);
    canvas = null;
  });
}
