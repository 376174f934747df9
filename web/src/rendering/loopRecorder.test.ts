import { describe, expect, it } from 'vitest';
import { LOOP_SECONDS, frameSize, loopTimes } from './loopRecorder';

describe('loop recording', () => {
  it('draws one loop of the 1x clock at fixed times', () => {
    expect(LOOP_SECONDS).toBe(20);
    const times = loopTimes(2);
    expect(times).toHaveLength(40);
    expect(times[0]).toBe(-10);
    expect(times[1]).toBe(-9.5);
    expect(times[39]).toBe(9.5);
  });

  it('scales frames to even sizes within the limit', () => {
    expect(frameSize(1801, 900, 720)).toEqual({ width: 720, height: 360 });
    expect(frameSize(301, 201, 720)).toEqual({ width: 302, height: 202 });
  });
});
