import { describe, expect, it } from 'vitest';
import { BoxGeometry, BufferAttribute } from 'three';
import { STATIC_ATTRIBUTE, cellGeometry } from './prepass';

describe('cellGeometry', () => {
  it("shares the model's attributes and index and adds only the time-free attribute", () => {
    const base = new BoxGeometry(1, 1, 1);
    base.computeBoundingBox();
    const count = base.getAttribute('position').count;
    const values = new BufferAttribute(new Float32Array(count * 4), 4);
    const cell = cellGeometry(base, values);
    for (const name of Object.keys(base.attributes)) expect(cell.getAttribute(name)).toBe(base.getAttribute(name));
    expect(cell.index).toBe(base.index);
    expect(cell.getAttribute(STATIC_ATTRIBUTE)).toBe(values);
    expect(Object.keys(cell.attributes).sort()).toEqual([...Object.keys(base.attributes), STATIC_ATTRIBUTE].sort());
    expect(cell.boundingBox).toBe(base.boundingBox);
  });
});
