// What this browser remembers of the public gallery: the owner tokens of what it
// saved or shared (localStorage, so only its owner can delete an item, even after
// a reload), and which genomes came from which saved perturbation (the lineage a
// save sends as parent_id).
import type { Genome } from './api';
import { safeLocalStorage } from './localStore';

const PERTURBATION_TOKENS = 'shapebreeder:owner-tokens:perturbations';
const MODEL_TOKENS = 'shapebreeder:owner-tokens:models';
const SEEDS = 'shapebreeder:seeded-from';
const SAVED = 'shapebreeder:saved-as';
/** Genomes remembered at most in each map; the oldest are forgotten first. */
const MAX_GENOMES = 500;

/** A genome's identity: its JSON with keys in a fixed order. */
export function genomeKey(genome: Genome): string {
  return JSON.stringify([genome.mode, genome.trees]);
}

/** The genome as an evolution of `mode` runs it: a uniform one joins an axes run as (f, f, f). */
export function genomeAs(genome: Genome, mode: string): Genome {
  if (genome.mode === 'uniform' && mode === 'axes') return { mode: 'axes', trees: [genome.trees[0]!, genome.trees[0]!, genome.trees[0]!] };
  return genome;
}

/**
 * A string map kept as JSON under one localStorage key; storage refused means memory only.
 * Read again before every use: other tabs of this browser write the same key, and a
 * tab that wrote back its own copy had dropped their tokens (found from outside).
 */
class StoredMap {
  private values: Map<string, string>;
  /** A write was refused (storage full): from then on the page's own copy is the map. */
  private memoryOnly = false;

  constructor(
    private readonly key: string,
    private readonly storage: Storage | null,
    private readonly limit = Infinity,
  ) {
    this.values = new Map(Object.entries(this.read() ?? {}));
  }

  get(name: string): string | null {
    return this.current().get(name) ?? null;
  }

  set(name: string, value: string): void {
    const values = this.current();
    values.delete(name);
    values.set(name, value);
    while (values.size > this.limit) values.delete(values.keys().next().value as string);
    this.write();
  }

  delete(name: string): void {
    if (this.current().delete(name)) this.write();
  }

  private current(): Map<string, string> {
    const stored = this.memoryOnly ? null : this.read();
    if (stored !== null) this.values = new Map(Object.entries(stored));
    return this.values;
  }

  /** What storage holds (empty when nothing or not a map), or null when it cannot be read. */
  private read(): Record<string, string> | null {
    if (this.storage === null) return null;
    let text: string | null;
    try {
      text = this.storage.getItem(this.key);
    } catch {
      return null;
    }
    try {
      const value = JSON.parse(text ?? '{}') as unknown;
      if (typeof value !== 'object' || value === null || Array.isArray(value)) return {};
      return Object.fromEntries(Object.entries(value).filter((entry): entry is [string, string] => typeof entry[1] === 'string'));
    } catch {
      return {};
    }
  }

  private write(): void {
    try {
      this.storage?.setItem(this.key, JSON.stringify(Object.fromEntries(this.values)));
    } catch {
      // Full or refused: the map lasts as long as the page.
      this.memoryOnly = true;
    }
  }
}

export class Ownership {
  private readonly perturbations: StoredMap;
  private readonly models: StoredMap;
  private readonly seeds: StoredMap;
  private readonly saved: StoredMap;

  constructor(storage: Storage | null = safeLocalStorage()) {
    this.perturbations = new StoredMap(PERTURBATION_TOKENS, storage);
    this.models = new StoredMap(MODEL_TOKENS, storage);
    this.seeds = new StoredMap(SEEDS, storage, MAX_GENOMES);
    this.saved = new StoredMap(SAVED, storage, MAX_GENOMES);
  }

  /** The owner token of saved perturbation `id`, when this browser saved it. */
  perturbationToken(id: number): string | null {
    return this.perturbations.get(String(id));
  }

  ownPerturbation(id: number, token: string): void {
    this.perturbations.set(String(id), token);
  }

  forgetPerturbation(id: number): void {
    this.perturbations.delete(String(id));
  }

  modelToken(id: string): string | null {
    return this.models.get(id);
  }

  ownModel(id: string, token: string): void {
    this.models.set(id, token);
  }

  forgetModel(id: string): void {
    this.models.delete(id);
  }

  /** Remember that `genome` was seeded from saved perturbation `id`: its parent when saved. */
  noteSeed(genome: Genome, id: number): void {
    this.noteIn(this.seeds, genome, id);
  }

  /** The saved perturbation `genome` was seeded from, or null. */
  seedOf(genome: Genome): number | null {
    return this.lookUp(this.seeds, genome);
  }

  /** Remember that `genome` was saved as perturbation `id`. */
  noteSaved(genome: Genome, id: number): void {
    this.noteIn(this.saved, genome, id);
  }

  /** A saved perturbation with `genome`'s deformation (saved as it, or seeded from it), or null. */
  savedAs(genome: Genome): number | null {
    return this.lookUp(this.saved, genome) ?? this.seedOf(genome);
  }

  private noteIn(map: StoredMap, genome: Genome, id: number): void {
    map.set(genomeKey(genome), String(id));
    if (genome.mode === 'uniform') map.set(genomeKey(genomeAs(genome, 'axes')), String(id));
  }

  private lookUp(map: StoredMap, genome: Genome): number | null {
    const id = map.get(genomeKey(genome));
    return id === null ? null : Number(id);
  }
}
