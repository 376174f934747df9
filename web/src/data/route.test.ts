import { describe, expect, it } from 'vitest';
import { evolutionHash, evolutionIdFromHash, parseEvolutionHash } from './route';

describe('evolution hash', () => {
  it('round-trips an id', () => {
    expect(evolutionIdFromHash(evolutionHash('aZ09_-x'))).toBe('aZ09_-x');
    expect(parseEvolutionHash(evolutionHash('aZ09_-x'))).toEqual({ id: 'aZ09_-x', generation: null });
  });

  it('round-trips an id at a generation', () => {
    expect(evolutionHash('abc', 12)).toBe('#/evolution/abc/generation/12');
    expect(parseEvolutionHash('#/evolution/abc/generation/12')).toEqual({ id: 'abc', generation: 12 });
    expect(parseEvolutionHash('#/evolution/abc/generation/0')).toEqual({ id: 'abc', generation: 0 });
  });

  it.each([
    '',
    '#',
    '#/evolution/',
    '#/evolution/a/b',
    '#/model/abc',
    '#/evolution/a%20b',
    '#/evolution/<x>',
    '#/evolution/a/generation/',
    '#/evolution/a/generation/01',
    '#/evolution/a/generation/-1',
    '#/evolution/a/generation/1e3',
  ])('finds no evolution in %j', (hash) => {
    expect(evolutionIdFromHash(hash)).toBeNull();
  });
});
