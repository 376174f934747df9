// Where the generations on show came from: an evolution's own generations, and for a
// branch, its parent's before the fork (and so on up, a few branches deep). A step of
// many generations keeps only its last, and a branch holds its history from the
// generation it was made at on, so which generations there are is asked, not assumed.
//
//   const segments = await lineage.of(evolution);
//   // [{ id: parent, numbers: [0, 1, 4] }, { id: branch, numbers: [5, 6, 16] }]
import type { Evolution, Generation } from './api';

/** Generations of evolution `id` on the way to what is on show, oldest first. */
export interface Segment {
  id: string;
  numbers: number[];
}

export interface LineageApi {
  getEvolution(id: string): Promise<Evolution>;
  getGenerationNumbers(id: string): Promise<number[]>;
  getGeneration(id: string, number: number): Promise<Generation>;
}

/** How many branches up the strip follows. */
export const MAX_FORKS = 4;
/** Generations kept once fetched (about 30 kB each): a long session asks for many more. */
export const KEPT_GENERATIONS = 200;

export class Lineage {
  private readonly generations = new Map<string, Promise<Generation>>();
  private readonly parents = new Map<string, Promise<Evolution>>();

  constructor(private readonly api: LineageApi) {}

  /** The segments leading to `evolution`'s latest generation, oldest first. */
  async of(evolution: Evolution): Promise<Segment[]> {
    const segments: Segment[] = [];
    let current: Evolution = evolution;
    let below = Number.POSITIVE_INFINITY;
    for (let depth = 0; ; depth++) {
      const numbers = (await this.api.getGenerationNumbers(current.id)).filter((n) => n < below);
      segments.unshift({ id: current.id, numbers });
      const parent = current.branched_from;
      const first = numbers[0] ?? 0;
      if (parent === null || parent === undefined || first === 0 || depth >= MAX_FORKS) break;
      try {
        current = await this.parent(parent);
      } catch {
        break;
      }
      // The branch was made at its first generation, which it holds itself.
      below = first;
    }
    return segments;
  }

  /** One generation, fetched once (history never changes). */
  generation(id: string, number: number): Promise<Generation> {
    const key = `${id}:${number}`;
    let found = this.generations.get(key);
    if (found === undefined) {
      found = this.api.getGeneration(id, number);
      found.catch(() => this.generations.delete(key));
      this.generations.set(key, found);
      // The oldest asked goes first past the limit (fetched again if it is asked again).
      if (this.generations.size > KEPT_GENERATIONS) this.generations.delete(this.generations.keys().next().value as string);
    }
    return found;
  }

  private parent(id: string): Promise<Evolution> {
    let found = this.parents.get(id);
    if (found === undefined) {
      found = this.api.getEvolution(id);
      found.catch(() => this.parents.delete(id));
      this.parents.set(id, found);
    }
    return found;
  }
}
