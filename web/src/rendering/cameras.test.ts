import { describe, expect, it } from 'vitest';
import { fitVerticalFov, framingDistance } from './cameras';

describe('fitVerticalFov', () => {
  it('keeps the field of view for a wide or square cell', () => {
    expect(fitVerticalFov(35, 1)).toBe(35);
    expect(fitVerticalFov(35, 2)).toBe(35);
  });

  it('widens it for a tall cell so the horizontal view keeps the angle', () => {
    const fov = fitVerticalFov(35, 0.5);
    const horizontal = 2 * Math.atan(Math.tan((fov * Math.PI) / 360) * 0.5);
    expect((horizontal * 180) / Math.PI).toBeCloseTo(35, 9);
  });
});

describe('framingDistance', () => {
  it('puts a sphere tangent to the view cone', () => {
    expect(framingDistance(1, 60)).toBeCloseTo(2, 9);
  });
});
