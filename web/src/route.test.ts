import { describe, expect, it } from 'vitest';
import { evolutionHash, evolutionIdFromHash } from './route';

describe('evolution hash', () => {
  it('round-trips an id', () => {
    expect(evolutionIdFromHash(evolutionHash('aZ09_-x'))).toBe('aZ09_-x');
  });

  it.each(['', '#', '#/evolution/', '#/evolution/a/b', '#/model/abc', '#/evolution/a%20b', '#/evolution/<x>'])(
    'finds no id in %j',
    (hash) => {
      expect(evolutionIdFromHash(hash)).toBeNull();
    },
  );
});
