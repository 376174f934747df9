import { describe, expect, it } from 'vitest';
import type { Genome } from './api';
import { Ownership, genomeAs, genomeKey } from './ownership';

class MemoryStorage {
  private readonly values = new Map<string, string>();
  get length() {
    return this.values.size;
  }
  clear() {
    this.values.clear();
  }
  getItem(key: string) {
    return this.values.get(key) ?? null;
  }
  key(index: number) {
    return [...this.values.keys()][index] ?? null;
  }
  removeItem(key: string) {
    this.values.delete(key);
  }
  setItem(key: string, value: string) {
    this.values.set(key, value);
  }
}

const wave: Genome = { mode: 'uniform', trees: [['sin', ['mul', 'y', 't']]] };

describe('Ownership', () => {
  it('keeps what two tabs of one browser each saved (each had written back its own copy)', () => {
    const storage = new MemoryStorage();
    const tab1 = new Ownership(storage);
    const tab2 = new Ownership(storage);
    tab1.ownPerturbation(5, 'five');
    tab2.ownPerturbation(6, 'six');
    tab1.ownModel('m1', 'one');
    tab2.forgetModel('m2');
    const fresh = new Ownership(storage);
    expect([fresh.perturbationToken(5), fresh.perturbationToken(6), fresh.modelToken('m1')]).toEqual(['five', 'six', 'one']);
    expect(tab1.perturbationToken(6)).toBe('six');
  });

  it('keeps a token for the page when storage refuses to hold it', () => {
    const storage = new MemoryStorage();
    storage.setItem = () => {
      throw new Error('QuotaExceededError');
    };
    const ownership = new Ownership(storage);
    ownership.ownPerturbation(9, 'nine');
    expect(ownership.perturbationToken(9)).toBe('nine');
  });

  it('keeps owner tokens across instances (a reload) and forgets them', () => {
    const storage = new MemoryStorage();
    const first = new Ownership(storage);
    first.ownPerturbation(7, 'secret');
    first.ownModel('m1', 'model-secret');
    const again = new Ownership(storage);
    expect(again.perturbationToken(7)).toBe('secret');
    expect(again.perturbationToken(8)).toBeNull();
    expect(again.modelToken('m1')).toBe('model-secret');
    again.forgetPerturbation(7);
    expect(new Ownership(storage).perturbationToken(7)).toBeNull();
  });

  it('remembers where a seeded genome came from, also as an axes run holds it', () => {
    const ownership = new Ownership(new MemoryStorage());
    ownership.noteSeed(wave, 3);
    expect(ownership.seedOf(wave)).toBe(3);
    expect(ownership.seedOf(genomeAs(wave, 'axes'))).toBe(3);
    expect(ownership.seedOf({ mode: 'uniform', trees: ['x'] })).toBeNull();
    expect(ownership.savedAs(wave)).toBe(3);
    ownership.noteSaved(wave, 9);
    expect(ownership.savedAs(wave)).toBe(9);
    expect(ownership.seedOf(wave)).toBe(3);
  });

  it('survives refused or corrupt storage', () => {
    const broken = new MemoryStorage();
    broken.setItem('shapebreeder:owner-tokens:perturbations', '{not json');
    expect(new Ownership(broken).perturbationToken(1)).toBeNull();
    const ownership = new Ownership(null);
    ownership.ownPerturbation(1, 't');
    expect(ownership.perturbationToken(1)).toBe('t');
  });

  it('keys genomes by mode and trees', () => {
    expect(genomeKey(wave)).toBe(genomeKey({ trees: wave.trees, mode: 'uniform' } as Genome));
    expect(genomeKey(wave)).not.toBe(genomeKey({ ...wave, mode: 'normal' }));
  });
});
