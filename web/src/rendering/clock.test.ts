import { describe, expect, it } from 'vitest';
import { AnimationClock, TIME_MAX, TIME_MIN, wrapTime } from './clock';

describe('AnimationClock', () => {
  it('runs at its speed from where it started', () => {
    const clock = new AnimationClock(1000);
    expect(clock.time(3000)).toBeCloseTo(2, 9);
    clock.setSpeed(2, 3000);
    expect(clock.time(4000)).toBeCloseTo(4, 9);
  });

  it('holds still while paused and goes on from there', () => {
    const clock = new AnimationClock(0, 1);
    clock.pause(500);
    expect(clock.time(9000)).toBeCloseTo(1.5, 9);
    clock.play(10_000);
    expect(clock.time(11_000)).toBeCloseTo(2.5, 9);
  });

  it('loops over the sampled interval of t', () => {
    const clock = new AnimationClock(0, 9);
    expect(clock.time(2000)).toBeCloseTo(-9, 9);
  });

  it('clamps the speed', () => {
    const clock = new AnimationClock(0);
    clock.setSpeed(100, 0);
    expect(clock.speed).toBe(4);
  });
});

describe('wrapTime', () => {
  it('folds times into the interval', () => {
    expect(wrapTime(0)).toBe(0);
    expect(wrapTime(TIME_MAX)).toBe(TIME_MAX);
    expect(wrapTime(TIME_MIN - 1)).toBeCloseTo(TIME_MAX - 1, 9);
    expect(wrapTime(31)).toBeCloseTo(-9, 9);
  });
});
