// Where the nine cells sit on the canvas. Pure: no DOM, no WebGL.

/** A rectangle in CSS pixels, from the top-left of the canvas. */
export interface Rect {
  x: number;
  y: number;
  w: number;
  h: number;
}

export const GRID_COLUMNS = 3;
export const GRID_ROWS = 3;
export const CELL_COUNT = GRID_COLUMNS * GRID_ROWS;

/**
 * Split a width × height canvas into columns × rows cells separated by `gap` pixels,
 * row by row from the top-left. Edges are whole pixels, so cells tile the canvas
 * exactly: no overlap, and no stray pixel column at the right or bottom.
 */
export function layoutCells(
  width: number,
  height: number,
  gap = 2,
  columns = GRID_COLUMNS,
  rows = GRID_ROWS,
): Rect[] {
  const xs = edges(width, columns, gap);
  const ys = edges(height, rows, gap);
  const cells: Rect[] = [];
  for (const [y, h] of ys) {
    for (const [x, w] of xs) cells.push({ x, y, w, h });
  }
  return cells;
}

/** [start, length] of `count` spans over `length` pixels with `gap` between them. */
function edges(length: number, count: number, gap: number): Array<[number, number]> {
  const step = (length + gap) / count;
  const spans: Array<[number, number]> = [];
  for (let i = 0; i < count; i++) {
    const start = Math.round(i * step);
    const end = Math.round((i + 1) * step) - gap;
    spans.push([start, Math.max(0, end - start)]);
  }
  return spans;
}

/** The same rectangle in WebGL's convention (origin at the bottom-left). */
export function toGlRect(cell: Rect, canvasHeight: number): Rect {
  return { x: cell.x, y: canvasHeight - cell.y - cell.h, w: cell.w, h: cell.h };
}

/** An empty rectangle: a cell that is not drawn (the others, while one is shown alone). */
export const HIDDEN: Rect = Object.freeze({ x: 0, y: 0, w: 0, h: 0 });

/** Cell `solo` filling the whole canvas, the others hidden. */
export function soloCells(width: number, height: number, solo: number, count = CELL_COUNT): Rect[] {
  return Array.from({ length: count }, (_, i) => (i === solo ? { x: 0, y: 0, w: width, h: height } : { ...HIDDEN }));
}

/** The index of the cell under point (x, y) in canvas CSS pixels, or null (a gap, outside). */
export function cellAt(cells: Rect[], x: number, y: number): number | null {
  const index = cells.findIndex((c) => c.w > 0 && x >= c.x && x < c.x + c.w && y >= c.y && y < c.y + c.h);
  return index < 0 ? null : index;
}
