import { describe, expect, it } from 'vitest';
import { boxAt, frameOf, unionOf } from './framing';
import type { Box } from './framing';

const model: Box = { low: [-3, -5, -1], high: [3, 5, 1] };

describe('framing', () => {
  it('is the model box when nothing is known', () => {
    expect(unionOf([null, undefined], model, 1)).toEqual(model);
    const { centre, radius } = frameOf([], model, 1);
    expect(centre).toEqual([0, 0, 0]);
    expect(radius).toBeCloseTo(Math.hypot(3, 5, 1));
  });

  it('joins the nine and follows a shift', () => {
    const shifted = { low: [2, 0, 4] as [number, number, number], high: [8, 10, 6] as [number, number, number] };
    const box = unionOf([{ low: model.low, high: model.high }, shifted], model, 1);
    expect(box).toEqual({ low: [-3, -5, -1], high: [8, 10, 6] });
    const { centre } = frameOf([shifted], model, 1);
    expect(centre).toEqual([5, 5, 5]);
  });

  it('scales the reach with the amplitude', () => {
    const shifted = { low: [2, 0, 4] as [number, number, number], high: [8, 10, 6] as [number, number, number] };
    expect(boxAt(shifted, model, 0)).toEqual(model);
    expect(boxAt(shifted, model, 2)).toEqual({ low: [7, 5, 9], high: [13, 15, 11] });
    expect(boxAt(shifted, model, 0.5).high).toEqual([5.5, 7.5, 3.5]);
  });

  it('ignores boxes that are not finite', () => {
    const bad = { low: [Number.NaN, 0, 0] as [number, number, number], high: [1, 1, 1] as [number, number, number] };
    expect(unionOf([bad], model, 1)).toEqual(model);
  });
});
