import { describe, expect, it } from 'vitest';
import { ApiError } from './api';
import type { Evolution, Generation } from './api';
import { KEPT_GENERATIONS, Lineage } from './lineage';

/** Evolutions by id: their parent and the generation numbers they hold. */
function fakeApi(table: Record<string, { parent: string | null; numbers: number[] }>) {
  const calls: string[] = [];
  const row = (id: string) => {
    const found = table[id];
    if (found === undefined) throw new ApiError('gone', 404);
    return found;
  };
  return {
    calls,
    api: {
      async getEvolution(id: string): Promise<Evolution> {
        calls.push(`evolution ${id}`);
        const { numbers, parent } = row(id);
        return { id, generation: numbers[numbers.length - 1] ?? 0, params: {}, shown: [], branched_from: parent };
      },
      async getGenerationNumbers(id: string): Promise<number[]> {
        calls.push(`numbers ${id}`);
        return row(id).numbers;
      },
      async getGeneration(id: string, number: number): Promise<Generation> {
        calls.push(`generation ${id}:${number}`);
        return { evolution_id: id, number, shown: [], picks: [] };
      },
    },
  };
}

describe('Lineage', () => {
  it('is the numbers an evolution holds', async () => {
    const { api } = fakeApi({ a: { parent: null, numbers: [0, 1, 5, 15] } });
    expect(await new Lineage(api).of(await api.getEvolution('a'))).toEqual([{ id: 'a', numbers: [0, 1, 5, 15] }]);
  });

  it('follows branches up, each to its fork', async () => {
    const { api } = fakeApi({
      a: { parent: null, numbers: [0, 1, 2, 3, 10, 20] },
      b: { parent: 'a', numbers: [3, 4, 5, 9] },
      c: { parent: 'b', numbers: [5, 6, 30] },
    });
    expect(await new Lineage(api).of(await api.getEvolution('c'))).toEqual([
      { id: 'a', numbers: [0, 1, 2] },
      { id: 'b', numbers: [3, 4] },
      { id: 'c', numbers: [5, 6, 30] },
    ]);
  });

  it('stops at a parent that is gone, and fetches a generation once', async () => {
    const { api, calls } = fakeApi({ b: { parent: 'gone', numbers: [2, 3] } });
    const lineage = new Lineage(api);
    expect(await lineage.of(await api.getEvolution('b'))).toEqual([{ id: 'b', numbers: [2, 3] }]);
    await lineage.generation('b', 2);
    await lineage.generation('b', 2);
    expect(calls.filter((c) => c === 'generation b:2')).toHaveLength(1);
  });

  it('keeps at most KEPT_GENERATIONS, dropping the oldest asked', async () => {
    const { api, calls } = fakeApi({ a: { parent: null, numbers: [] } });
    const lineage = new Lineage(api);
    for (let n = 0; n <= KEPT_GENERATIONS; n++) await lineage.generation('a', n);
    await lineage.generation('a', KEPT_GENERATIONS); // the newest: still kept
    await lineage.generation('a', 0); // the oldest: fetched again
    expect(calls.filter((c) => c === `generation a:${KEPT_GENERATIONS}`)).toHaveLength(1);
    expect(calls.filter((c) => c === 'generation a:0')).toHaveLength(2);
  });
});
