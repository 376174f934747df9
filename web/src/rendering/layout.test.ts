import { describe, expect, it } from 'vitest';
import { cellAt, layoutCells, soloCells, toGlRect } from './layout';

describe('layoutCells', () => {
  it('gives nine cells row by row from the top-left', () => {
    const cells = layoutCells(900, 900, 0);
    expect(cells).toHaveLength(9);
    expect(cells[0]).toEqual({ x: 0, y: 0, w: 300, h: 300 });
    expect(cells[1]).toEqual({ x: 300, y: 0, w: 300, h: 300 });
    expect(cells[3]).toEqual({ x: 0, y: 300, w: 300, h: 300 });
    expect(cells[8]).toEqual({ x: 600, y: 600, w: 300, h: 300 });
  });

  it.each([
    [900, 900, 2],
    [1001, 667, 2],
    [317, 1280, 3],
    [10, 10, 1],
  ])('tiles %i x %i with gap %i exactly, in whole pixels', (width, height, gap) => {
    const cells = layoutCells(width, height, gap);
    for (const cell of cells) {
      for (const v of [cell.x, cell.y, cell.w, cell.h]) expect(Number.isInteger(v)).toBe(true);
      expect(cell.x).toBeGreaterThanOrEqual(0);
      expect(cell.y).toBeGreaterThanOrEqual(0);
      expect(cell.x + cell.w).toBeLessThanOrEqual(width);
      expect(cell.y + cell.h).toBeLessThanOrEqual(height);
    }
    // The last column and row reach the far edges; neighbours sit exactly `gap` apart.
    const [a, b, c] = cells;
    expect(a!.x).toBe(0);
    expect(c!.x + c!.w).toBe(width);
    expect(cells[8]!.y + cells[8]!.h).toBe(height);
    expect(b!.x - (a!.x + a!.w)).toBe(gap);
    expect(cells[3]!.y - (a!.y + a!.h)).toBe(gap);
    // Cell sizes differ by at most a pixel.
    const widths = cells.map((cell) => cell.w);
    expect(Math.max(...widths) - Math.min(...widths)).toBeLessThanOrEqual(1);
  });

  it('never gives a negative size', () => {
    for (const cell of layoutCells(1, 1, 4)) {
      expect(cell.w).toBeGreaterThanOrEqual(0);
      expect(cell.h).toBeGreaterThanOrEqual(0);
    }
  });
});

describe('toGlRect', () => {
  it('flips y to a bottom-left origin', () => {
    expect(toGlRect({ x: 10, y: 0, w: 100, h: 50 }, 300)).toEqual({ x: 10, y: 250, w: 100, h: 50 });
    expect(toGlRect({ x: 0, y: 250, w: 100, h: 50 }, 300)).toEqual({ x: 0, y: 0, w: 100, h: 50 });
  });
});

describe('soloCells', () => {
  it('gives one cell the whole canvas and hides the rest', () => {
    const cells = soloCells(600, 400, 4);
    expect(cells).toHaveLength(9);
    expect(cells[4]).toEqual({ x: 0, y: 0, w: 600, h: 400 });
    expect(cells.filter((c) => c.w === 0 && c.h === 0)).toHaveLength(8);
  });
});

describe('cellAt', () => {
  const cells = layoutCells(302, 302, 4);

  it('finds the cell under a point, row by row', () => {
    expect(cellAt(cells, 0, 0)).toBe(0);
    expect(cellAt(cells, 301, 0)).toBe(2);
    expect(cellAt(cells, 150, 150)).toBe(4);
    expect(cellAt(cells, 301, 301)).toBe(8);
  });

  it('finds none in a gap or outside', () => {
    expect(cellAt(cells, 99, 10)).toBeNull();
    expect(cellAt(cells, -1, 10)).toBeNull();
    expect(cellAt(cells, 10, 302)).toBeNull();
  });

  it('never finds a hidden cell', () => {
    expect(cellAt(soloCells(100, 100, 2), 0, 0)).toBe(2);
  });
});
