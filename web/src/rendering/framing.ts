// "Frame the nine": one shared view fitted to where all nine reach over the loop.
// The server sends each shown individual's displaced box at amplitude 1 (robust to
// outlier vertices, see shapebreeder/evolution/extents.py); at another amplitude the
// box is taken as the model's own box moved that much of the way towards it.
//
//   const { low, high } = frameOf(shown.map((i) => i.extent), modelBox, amplitude);
//   rig.frame(low, high);
import type { Extent } from '../data/api';

export interface Box {
  low: [number, number, number];
  high: [number, number, number];
}

export interface Framing extends Box {
  centre: [number, number, number];
  /** The radius of a sphere holding the union of the boxes. */
  radius: number;
}

/** The box `extent` reaches at `amplitude`, from the undisplaced `model` box. */
export function boxAt(extent: Extent, model: Box, amplitude: number): Box {
  const at = (m: number, e: number) => m + amplitude * (e - m);
  return {
    low: [0, 1, 2].map((k) => Math.min(at(model.low[k]!, extent.low[k]!), at(model.high[k]!, extent.high[k]!))) as Box['low'],
    high: [0, 1, 2].map((k) => Math.max(at(model.low[k]!, extent.low[k]!), at(model.high[k]!, extent.high[k]!))) as Box['high'],
  };
}

/** The union of the boxes; the model's box when none is known. */
export function unionOf(extents: Array<Extent | null | undefined>, model: Box, amplitude: number): Box {
  const known = extents.filter((extent): extent is Extent => isFiniteExtent(extent));
  if (known.length === 0) return model;
  const boxes = known.map((extent) => boxAt(extent, model, amplitude));
  return {
    low: [0, 1, 2].map((k) => Math.min(...boxes.map((box) => box.low[k]!))) as Box['low'],
    high: [0, 1, 2].map((k) => Math.max(...boxes.map((box) => box.high[k]!))) as Box['high'],
  };
}

/** Where to look and how big a sphere to fit, for the nine's `extents`. */
export function frameOf(extents: Array<Extent | null | undefined>, model: Box, amplitude: number, minRadius = 0.5): Framing {
  const box = unionOf(extents, model, amplitude);
  const centre = [0, 1, 2].map((k) => (box.low[k]! + box.high[k]!) / 2) as Framing['centre'];
  const half = [0, 1, 2].map((k) => (box.high[k]! - box.low[k]!) / 2);
  return { ...box, centre, radius: Math.max(minRadius, Math.hypot(...half)) };
}

function isFiniteExtent(extent: Extent | null | undefined): extent is Extent {
  if (extent === null || extent === undefined) return false;
  const values = [...extent.low, ...extent.high];
  return values.length === 6 && values.every((v) => typeof v === 'number' && Number.isFinite(v));
}
