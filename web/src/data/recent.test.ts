import { describe, expect, it } from 'vitest';
import { lastRun, rememberRun } from './recent';

function memoryStorage(): Storage {
  const items = new Map<string, string>();
  return {
    get length() {
      return items.size;
    },
    clear: () => items.clear(),
    getItem: (key) => items.get(key) ?? null,
    key: (index) => [...items.keys()][index] ?? null,
    removeItem: (key) => void items.delete(key),
    setItem: (key, value) => void items.set(key, String(value)),
  };
}

describe('the last run on show', () => {
  it('reads back what was remembered, the latest last', () => {
    const storage = memoryStorage();
    expect(lastRun(storage)).toBeNull();
    rememberRun({ id: 'abc_DEF-1', generation: 3 }, storage);
    rememberRun({ id: 'abc_DEF-1', generation: 4 }, storage);
    expect(lastRun(storage)).toEqual({ id: 'abc_DEF-1', generation: 4 });
  });

  it('ignores what it did not write: other JSON, a bad id, no storage', () => {
    const storage = memoryStorage();
    for (const text of ['{nope', '[]', '{"id": "../x", "generation": 1}', '{"id": "a", "generation": -1}', '"a"']) {
      storage.setItem('shapebreeder.lastEvolution', text);
      expect(lastRun(storage)).toBeNull();
    }
    expect(lastRun(null)).toBeNull();
    expect(() => rememberRun({ id: 'a', generation: 0 }, null)).not.toThrow();
  });
});
