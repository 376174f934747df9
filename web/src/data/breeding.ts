// The breeding loop: start an evolution, pick, step one or many generations, go
// back through the history and branch from it. All of it is state in one store;
// the page draws whatever the store holds. No DOM and no WebGL here.
//
//   const breeding = new Breeding(new ApiClient());
//   breeding.store.subscribe((state) => draw(state));
//   await breeding.start({ population: 100 });
//   breeding.togglePick(0);
//   await breeding.next();
import { ApiError } from './api';
import type { Evolution, Generation, Individual } from './api';
import { createStore } from './store';
import type { Store } from './store';
import type { StepTimer } from './timing';

export const MAX_STEP = 1000;
/** Chunks per "Step generations" run, so the progress bar moves and Cancel is quick. */
export const STEP_CHUNKS = 20;
/**
 * The server refuses a step of more than this many individual evaluations
 * (population × generations; MAX_WORK_PER_REQUEST in shapebreeder/api/evolutions.py).
 * Only for an evolution that does not say its own max_generations_per_step.
 */
export const MAX_WORK_PER_REQUEST = 200_000;

/** The most generations one request for `evolution` may ask for. */
export function generationsPerRequest(evolution: Evolution): number {
  const said = evolution.max_generations_per_step;
  if (typeof said === 'number' && said >= 1) return Math.floor(said);
  const population = Number(evolution.params['population'] ?? 100);
  return Math.max(1, Math.floor(MAX_WORK_PER_REQUEST / Math.max(1, population)));
}

export type BusyKind = 'start' | 'load' | 'next' | 'step' | 'back' | 'forward' | 'seed';

export interface Notice {
  kind: 'info' | 'error';
  text: string;
}

export interface BreedingState {
  /** The server's record of the evolution being bred, at its latest generation. */
  evolution: Evolution | null;
  /** The generation whose nine are on show (below evolution.generation after Back). */
  viewing: number;
  shown: Individual[];
  /** Ids of the picked individuals, in the order they were picked. */
  picks: string[];
  /** Ids of the cells on show marked "not like this" (never also picked). */
  rejects: string[];
  busy: BusyKind | null;
  /** Generations done of a "Step generations" run. */
  progress: { done: number; total: number } | null;
  /** True once Cancel was asked for during a run. */
  cancelling: boolean;
  notice: Notice | null;
}

/** What Breeding needs of the REST client (ApiClient has it). */
export interface BreedingApi {
  createEvolution(params: Record<string, unknown>): Promise<Evolution>;
  getEvolution(id: string): Promise<Evolution>;
  getGeneration(id: string, number: number): Promise<Generation>;
  /** The generation numbers the history holds, oldest first (a many-generation step keeps its last only). */
  getGenerationNumbers(id: string): Promise<number[]>;
  step(id: string, picks: string[], generations: number, expectedVersion?: number, rejects?: string[]): Promise<Evolution>;
  branch(id: string, generation: number): Promise<Evolution>;
}

/** Remembers the picks a person made at each generation, e.g. across a reload. */
export interface PickMemory {
  get(evolutionId: string, generation: number): string[] | null;
  set(evolutionId: string, generation: number, picks: string[]): void;
}

export interface BreedingOptions {
  /** Called with an evolution before its nine go into the store (to load its model). */
  prepare?: (evolution: Evolution) => Promise<void>;
  memory?: PickMemory;
  timer?: StepTimer;
}

/** How many generations each request of an n-generation run asks for, at most `limit`. */
export function chunkSize(generations: number, limit: number): number {
  const chunk = Math.max(1, Math.ceil(generations / STEP_CHUNKS));
  return Math.max(1, Math.min(chunk, Math.floor(limit)));
}

/** Why the person cannot breed right now, or null when they can. */
export function whyNotBreed(state: BreedingState): string | null {
  if (state.evolution === null) return 'Start an evolution first.';
  if (state.busy !== null) return 'Wait for the current request to finish.';
  if (state.picks.length === 0) return 'Pick at least one shape first: click it or press its number (1–9).';
  return null;
}

export class Breeding {
  readonly store: Store<BreedingState>;
  private readonly prepare: (evolution: Evolution) => Promise<void>;
  private readonly memory: PickMemory;
  private readonly timer: StepTimer | undefined;

  constructor(
    private readonly api: BreedingApi,
    options: BreedingOptions = {},
  ) {
    this.store = createStore<BreedingState>({
      evolution: null,
      viewing: 0,
      shown: [],
      picks: [],
      rejects: [],
      busy: null,
      progress: null,
      cancelling: false,
      notice: null,
    });
    this.prepare = options.prepare ?? (async () => undefined);
    this.memory = options.memory ?? inMemoryPicks();
    this.timer = options.timer;
  }

  get state(): BreedingState {
    return this.store.getState();
  }

  /** Start a new evolution with `params`; true when it is on show. */
  start(params: Record<string, unknown>): Promise<boolean> {
    return this.run('start', async () => {
      const evolution = await this.api.createEvolution(params);
      await this.prepare(evolution);
      this.showLatest(evolution, []);
    });
  }

  /** Show evolution `id` at `generation` (its latest when null); true on success. */
  open(id: string, generation: number | null = null): Promise<boolean> {
    return this.run('load', async () => {
      const evolution = await this.api.getEvolution(id);
      await this.prepare(evolution);
      if (generation === null || generation >= evolution.generation) {
        this.showLatest(evolution, this.memory.get(evolution.id, evolution.generation) ?? []);
        return;
      }
      const past = await this.api.getGeneration(id, generation);
      this.showPast(evolution, past);
    });
  }

  /** Pick or unpick cell `index`; ignored while a request runs. */
  togglePick(index: number): void {
    const { shown, picks, busy, evolution } = this.state;
    const individual = shown[index];
    if (busy !== null || individual === undefined || evolution === null) return;
    const id = String(individual.id);
    const next = picks.includes(id) ? picks.filter((p) => p !== id) : [...picks, id];
    this.memory.set(evolution.id, this.state.viewing, next);
    this.store.setState({ picks: next, rejects: this.state.rejects.filter((r) => r !== id), notice: null });
  }

  /** Mark or unmark cell `index` "not like this" (a picked cell is unpicked); ignored while a request runs. */
  toggleReject(index: number): void {
    const { shown, rejects, busy, evolution, picks } = this.state;
    const individual = shown[index];
    if (busy !== null || individual === undefined || evolution === null) return;
    const id = String(individual.id);
    const next = rejects.includes(id) ? rejects.filter((r) => r !== id) : [...rejects, id];
    const unpicked = picks.filter((p) => p !== id);
    if (unpicked.length !== picks.length) this.memory.set(evolution.id, this.state.viewing, unpicked);
    this.store.setState({ rejects: next, picks: unpicked, notice: null });
  }

  /** Breed one generation from the picks. */
  next(): Promise<boolean> {
    return this.step(1);
  }

  /**
   * Breed `count` generations from the same picks, in chunks so progress shows and
   * Cancel stops between them; then show the last nine. From a past generation this
   * first branches: a new evolution going on from it.
   */
  async step(count: number): Promise<boolean> {
    const state = this.state;
    if (whyNotBreed(state) !== null || state.evolution === null) return false;
    const total = Math.max(1, Math.min(MAX_STEP, Math.round(count)));
    const picks = [...state.picks];
    const rejects = [...state.rejects];
    const chunk = chunkSize(total, generationsPerRequest(state.evolution));
    let evolution = state.evolution;
    let done = 0;
    let branched = false;
    this.timer?.start();
    this.store.setState({
      busy: total === 1 ? 'next' : 'step',
      progress: total === 1 ? null : { done: 0, total },
      cancelling: false,
      notice: null,
    });
    try {
      if (state.viewing < evolution.generation) {
        evolution = await this.api.branch(evolution.id, state.viewing);
        branched = true;
      }
      while (done < total && !(done > 0 && this.state.cancelling)) {
        const generations = Math.min(chunk, total - done);
        // The marks are of the nine on show: they go with the first request only.
        evolution = await this.api.step(evolution.id, picks, generations, evolution.version, done === 0 ? rejects : []);
        done += generations;
        if (total > 1) this.store.setState({ progress: { done, total } });
      }
      this.timer?.response();
      await this.prepare(evolution);
      const kept = picks.filter((id) => evolution.shown.some((i) => String(i.id) === id));
      this.showLatest(evolution, kept);
      const notices: string[] = [];
      if (branched) notices.push(`Branched from generation ${state.viewing}: this is a new evolution.`);
      if (done < total) notices.push(`Stopped after ${done} of ${total} generations.`);
      if (notices.length > 0) this.store.setState({ notice: { kind: 'info', text: notices.join(' ') } });
      return true;
    } catch (error) {
      this.timer?.abandon();
      await this.recoverFromStepError(error, evolution, done > 0 || branched, picks);
      return false;
    } finally {
      this.store.setState({ busy: null, progress: null, cancelling: false });
    }
  }

  /** Ask a running "Step generations" to stop after the request in flight. */
  cancel(): void {
    if (this.state.busy === 'step') this.store.setState({ cancelling: true });
  }

  /** Show the stored generation before the one on show, from the server's history. */
  back(): Promise<boolean> {
    const { evolution, viewing, busy } = this.state;
    if (evolution === null || busy !== null || viewing <= 0) return Promise.resolve(false);
    return this.run('back', async () => {
      // Generations a many-generation step passed through are not stored: skip them.
      const numbers = await this.api.getGenerationNumbers(evolution.id);
      const earlier = numbers.filter((n) => n < viewing);
      if (earlier.length === 0) return;
      this.showPast(evolution, await this.api.getGeneration(evolution.id, Math.max(...earlier)));
    });
  }

  /** Show the stored generation after the one on show (after Back). */
  forward(): Promise<boolean> {
    const { evolution, viewing, busy } = this.state;
    if (evolution === null || busy !== null || viewing >= evolution.generation) return Promise.resolve(false);
    return this.run('forward', async () => {
      const numbers = await this.api.getGenerationNumbers(evolution.id);
      const later = numbers.filter((n) => n > viewing && n < evolution.generation);
      if (later.length > 0) {
        this.showPast(evolution, await this.api.getGeneration(evolution.id, Math.min(...later)));
        return;
      }
      const latest = await this.api.getEvolution(evolution.id);
      await this.prepare(latest);
      this.showLatest(latest, this.memory.get(latest.id, latest.generation) ?? []);
    });
  }

  /**
   * Show the evolution that `change` makes elsewhere (a seed put in, a new seeded
   * evolution), at its latest generation; picks still on show stay picked. True
   * when it is on show; a failure becomes an error notice and leaves all as it was.
   */
  adopt(change: () => Promise<Evolution>): Promise<boolean> {
    return this.run('seed', async () => {
      const previous = this.state;
      const evolution = await change();
      await this.prepare(evolution);
      const same = previous.evolution?.id === evolution.id;
      const kept = same ? previous.picks.filter((id) => evolution.shown.some((i) => String(i.id) === id)) : [];
      this.showLatest(evolution, kept);
    });
  }

  dismissNotice(): void {
    this.store.setState({ notice: null });
  }

  /** Run `action` as `kind` of busy; a failure becomes an error notice. */
  private async run(kind: BusyKind, action: () => Promise<void>): Promise<boolean> {
    if (this.state.busy !== null) return false;
    this.store.setState({ busy: kind, notice: null });
    try {
      await action();
      return true;
    } catch (error) {
      this.store.setState({ notice: { kind: 'error', text: messageOf(error) } });
      return false;
    } finally {
      this.store.setState({ busy: null });
    }
  }

  private showLatest(evolution: Evolution, picks: string[]): void {
    this.memory.set(evolution.id, evolution.generation, picks);
    this.store.setState({ evolution, viewing: evolution.generation, shown: evolution.shown, picks, rejects: [] });
  }

  private showPast(evolution: Evolution, past: Generation): void {
    const remembered = this.memory.get(evolution.id, past.number);
    const picks = (remembered ?? past.picks).filter((id) => past.shown.some((i) => String(i.id) === id));
    this.store.setState({ evolution, viewing: past.number, shown: past.shown, picks, rejects: [] });
  }

  /**
   * After a failed step: on a 409 the evolution moved on elsewhere, so show where
   * it is now; after partial progress show the last nine reached; else keep all.
   */
  private async recoverFromStepError(
    error: unknown,
    evolution: Evolution,
    progressed: boolean,
    picks: string[],
  ): Promise<void> {
    const message = messageOf(error);
    if (error instanceof ApiError && error.status === 409) {
      try {
        const latest = await this.api.getEvolution(evolution.id);
        await this.prepare(latest);
        const kept = picks.filter((id) => latest.shown.some((i) => String(i.id) === id));
        this.showLatest(latest, kept);
        this.store.setState({
          notice: {
            kind: 'error',
            text: `This evolution was changed elsewhere (in another tab, or by someone else with its address), so the step was not made. Reloaded it: now at generation ${latest.generation}.`,
          },
        });
        return;
      } catch (reloadError) {
        this.store.setState({ notice: { kind: 'error', text: `${message}; reloading failed too: ${messageOf(reloadError)}` } });
        return;
      }
    }
    if (progressed) {
      try {
        await this.prepare(evolution);
        this.showLatest(evolution, picks.filter((id) => evolution.shown.some((i) => String(i.id) === id)));
      } catch {
        // Keep what is on screen; the notice below says what failed.
      }
    }
    this.store.setState({ notice: { kind: 'error', text: message } });
  }
}

/** A PickMemory that lasts as long as the page. */
export function inMemoryPicks(): PickMemory {
  const picks = new Map<string, string[]>();
  return {
    get: (id, generation) => picks.get(`${id}/${generation}`) ?? null,
    set: (id, generation, value) => void picks.set(`${id}/${generation}`, value),
  };
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
