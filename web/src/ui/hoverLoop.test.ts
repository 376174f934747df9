import { describe, expect, it } from 'vitest';
import { HOVER_LOOP_SECONDS, hoverTime } from './hoverLoop';

describe('hover loop', () => {
  it('runs the whole loop in a few seconds, then again', () => {
    expect(hoverTime(0)).toBe(-10);
    expect(hoverTime((HOVER_LOOP_SECONDS * 1000) / 2)).toBeCloseTo(0);
    expect(hoverTime(HOVER_LOOP_SECONDS * 1000 * 1.25)).toBeCloseTo(-5);
  });
});
