import { describe, expect, it } from 'vitest';
import { VisibilityCheck } from './visibility';

/** Just enough of WebGL2's queries: each query answers once `available` is set. */
function fakeGl() {
  const samples = new Map<object, boolean>();
  let active: object | null = null;
  const gl = {
    ANY_SAMPLES_PASSED: 1,
    QUERY_RESULT_AVAILABLE: 2,
    QUERY_RESULT: 3,
    available: false,
    drawn: false,
    createQuery: () => ({}),
    beginQuery: (_target: number, query: object) => {
      active = query;
      samples.set(query, false);
    },
    endQuery: () => {
      if (active !== null) samples.set(active, gl.drawn);
      active = null;
    },
    getQueryParameter: (query: object, name: number) => (name === 2 ? gl.available : samples.get(query)),
  };
  return gl;
}

function draw(check: VisibilityCheck, gl: ReturnType<typeof fakeGl>, now: number, drawn: boolean[]): boolean {
  const checked = check.begin(now);
  drawn.forEach((d, i) => {
    gl.drawn = d;
    if (checked) check.beginCell(i);
    if (checked) check.endCell();
  });
  check.end();
  return checked;
}

describe('VisibilityCheck', () => {
  it('answers per cell once the GPU has, without waiting', () => {
    const gl = fakeGl();
    const check = new VisibilityCheck(gl as unknown as WebGL2RenderingContext, 3);
    expect(draw(check, gl, 0, [true, false])).toBe(true);
    expect(check.poll(10)).toBeNull();
    gl.available = true;
    expect(check.poll(20)).toEqual([true, false, null]);
    expect(check.poll(30)).toBeNull();
  });

  it('checks at most every half second, and asks for a frame when it skipped one', () => {
    const gl = fakeGl();
    gl.available = true;
    const check = new VisibilityCheck(gl as unknown as WebGL2RenderingContext, 1);
    draw(check, gl, 0, [true]);
    check.poll(10);
    expect(check.wantsFrame(100)).toBe(false);
    expect(draw(check, gl, 100, [true])).toBe(false);
    expect(check.wantsFrame(400)).toBe(false);
    expect(check.wantsFrame(600)).toBe(true);
  });

  it('drops an answer about cells that changed since', () => {
    const gl = fakeGl();
    const check = new VisibilityCheck(gl as unknown as WebGL2RenderingContext, 1);
    draw(check, gl, 0, [true]);
    check.reset();
    gl.available = true;
    expect(check.poll(10)).toBeNull();
    expect(check.wantsFrame(11)).toBe(true);
    expect(draw(check, gl, 11, [false])).toBe(true);
    expect(check.poll(20)).toEqual([false]);
  });

  it('gives up on an answer that never comes', () => {
    const gl = fakeGl();
    const check = new VisibilityCheck(gl as unknown as WebGL2RenderingContext, 1);
    draw(check, gl, 0, [true]);
    expect(check.poll(4000)).toBeNull();
    expect(check.wantsFrame(4000)).toBe(false);
    expect(check.poll(6000)).toBeNull();
    expect(check.wantsFrame(6000)).toBe(true);
  });
});
