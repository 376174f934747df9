import { describe, expect, it } from 'vitest';
import { ApiError } from './api';
import type { Evolution, Generation, Individual } from './api';
import { Breeding, chunkSize, generationsPerRequest, whyNotBreed } from './breeding';
import type { BreedingApi } from './breeding';

function individual(id: string): Individual {
  return { id, genome: { mode: 'uniform', trees: ['x'] }, text: `f${id}`, glsl: `// ${id}` };
}

/** A server in memory: picks survive a step at the front of the nine, like the real one. */
class FakeServer implements BreedingApi {
  calls: string[] = [];
  nextId = 100;
  evolutions = new Map<string, { evolution: Evolution; history: Generation[] }>();
  failNext: Error | null = null;
  gate: Promise<void> | null = null;

  private record(id: string) {
    const record = this.evolutions.get(id);
    if (record === undefined) throw new ApiError('Not Found', 404);
    return record;
  }

  private fresh(): Individual[] {
    return Array.from({ length: 9 }, () => individual(String(this.nextId++)));
  }

  private check(): void {
    const error = this.failNext;
    this.failNext = null;
    if (error !== null) throw error;
  }

  async createEvolution(params: Record<string, unknown>): Promise<Evolution> {
    this.calls.push('create');
    this.check();
    const id = `e${this.evolutions.size}`;
    const evolution: Evolution = { id, generation: 0, version: 1, params: { population: 100, ...params }, shown: this.fresh() };
    this.evolutions.set(id, { evolution, history: [{ evolution_id: id, number: 0, shown: evolution.shown, picks: [] }] });
    return evolution;
  }

  async getEvolution(id: string): Promise<Evolution> {
    this.calls.push(`get ${id}`);
    this.check();
    return this.record(id).evolution;
  }

  async getGeneration(id: string, number: number): Promise<Generation> {
    this.calls.push(`generation ${id} ${number}`);
    this.check();
    const generation = this.record(id).history[number];
    if (generation === undefined) throw new ApiError('Not Found', 404);
    return generation;
  }

  async getGenerationNumbers(id: string): Promise<number[]> {
    this.calls.push(`numbers ${id}`);
    this.check();
    return Object.keys(this.record(id).history).map(Number).sort((a, b) => a - b);
  }

  async step(id: string, picks: string[], generations: number, expectedVersion?: number, rejects: string[] = []): Promise<Evolution> {
    this.calls.push(`step ${id} ${picks.join(',')} ${generations} v${expectedVersion}${rejects.length ? ` not ${rejects.join(',')}` : ''}`);
    if (this.gate !== null) await this.gate;
    this.check();
    const record = this.record(id);
    if (expectedVersion !== undefined && expectedVersion !== record.evolution.version) {
      throw new ApiError('Conflict: the evolution is at another version', 409);
    }
    const current = record.history[record.evolution.generation]!;
    current.picks = picks;
    const survivors = current.shown.filter((i) => picks.includes(String(i.id)));
    const shown = [...survivors, ...this.fresh()].slice(0, 9);
    const generation = record.evolution.generation + generations;
    // Like the real server: a many-generation step stores only the generation it ends at.
    record.history[generation] = { evolution_id: id, number: generation, shown, picks: [] };
    record.evolution = { ...record.evolution, generation, version: record.evolution.version! + 1, shown };
    return record.evolution;
  }

  async branch(id: string, generation: number): Promise<Evolution> {
    this.calls.push(`branch ${id} ${generation}`);
    this.check();
    const source = this.record(id);
    const newId = `e${this.evolutions.size}`;
    const history = source.history.slice(0, generation + 1).map((g) => ({ ...g, evolution_id: newId }));
    history[generation] = { ...history[generation]!, picks: [] };
    const evolution: Evolution = { ...source.evolution, id: newId, generation, version: 1, shown: history[generation]!.shown, branched_from: id };
    this.evolutions.set(newId, { evolution, history });
    return evolution;
  }
}

async function started(): Promise<{ server: FakeServer; breeding: Breeding }> {
  const server = new FakeServer();
  const breeding = new Breeding(server);
  expect(await breeding.start({})).toBe(true);
  return { server, breeding };
}

describe('chunkSize', () => {
  it('splits a run into about twenty requests', () => {
    expect(chunkSize(1, 100)).toBe(1);
    expect(chunkSize(5, 100)).toBe(1);
    expect(chunkSize(100, 100)).toBe(5);
    expect(chunkSize(1000, 100)).toBe(50);
  });

  it('keeps each request under the server’s work limit', () => {
    expect(chunkSize(1000, 20)).toBe(20);
    expect(chunkSize(1000, 1)).toBe(1);
  });
});

describe('generationsPerRequest', () => {
  const evolution = (extra: Record<string, unknown>) =>
    ({ id: 'e', generation: 0, params: { population: 10_000 }, shown: [], ...extra }) as never;

  it('takes the limit the server says', () => {
    expect(generationsPerRequest(evolution({ max_generations_per_step: 7 }))).toBe(7);
  });

  it('works it out from the population when the server says nothing', () => {
    expect(generationsPerRequest(evolution({}))).toBe(20);
  });
});

describe('Breeding', () => {
  it('starts an evolution and shows its nine', async () => {
    const { breeding } = await started();
    expect(breeding.state.viewing).toBe(0);
    expect(breeding.state.shown).toHaveLength(9);
    expect(breeding.state.busy).toBeNull();
  });

  it('says why it cannot breed without a pick', async () => {
    const { server, breeding } = await started();
    expect(whyNotBreed(breeding.state)).toMatch(/Pick at least one/);
    expect(await breeding.next()).toBe(false);
    expect(server.calls).toEqual(['create']);
  });

  it('toggles picks by cell and breeds from them; the picks survive', async () => {
    const { server, breeding } = await started();
    const ids = breeding.state.shown.map((i) => String(i.id));
    breeding.togglePick(0);
    breeding.togglePick(3);
    breeding.togglePick(5);
    breeding.togglePick(5);
    expect(breeding.state.picks).toEqual([ids[0], ids[3]]);
    expect(await breeding.next()).toBe(true);
    expect(server.calls.at(-1)).toBe(`step e0 ${ids[0]},${ids[3]} 1 v1`);
    expect(breeding.state.viewing).toBe(1);
    expect(breeding.state.picks).toEqual([ids[0], ids[3]]);
    expect(breeding.state.shown.slice(0, 2).map((i) => String(i.id))).toEqual([ids[0], ids[3]]);
  });

  it('marks cells “not like this”, never a picked one, and sends the marks with the first request only', async () => {
    const { server, breeding } = await started();
    const ids = breeding.state.shown.map((i) => String(i.id));
    breeding.togglePick(1);
    breeding.toggleReject(4);
    breeding.toggleReject(6);
    breeding.toggleReject(6);
    breeding.toggleReject(7);
    expect(breeding.state.rejects).toEqual([ids[4], ids[7]]);
    breeding.togglePick(7); // picking a marked cell takes its mark away
    breeding.toggleReject(1); // and marking a picked one unpicks it
    expect(breeding.state.picks).toEqual([ids[7]]);
    expect(breeding.state.rejects).toEqual([ids[4], ids[1]]);
    expect(await breeding.step(10)).toBe(true);
    const steps = server.calls.filter((c) => c.startsWith('step'));
    expect(steps[0]).toBe(`step e0 ${ids[7]} 1 v1 not ${ids[4]},${ids[1]}`);
    expect(steps.slice(1).every((c) => !c.includes(' not '))).toBe(true);
    expect(breeding.state.rejects).toEqual([]); // the marks were of the nine before
  });

  it('sends one step for two quick Next presses', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(0);
    const [first, second] = await Promise.all([breeding.next(), breeding.next()]);
    expect([first, second]).toEqual([true, false]);
    expect(server.calls.filter((c) => c.startsWith('step'))).toHaveLength(1);
  });

  it('ignores picks while a request runs', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(0);
    let open!: () => void;
    server.gate = new Promise((resolve) => (open = resolve));
    const running = breeding.next();
    expect(breeding.state.busy).toBe('next');
    breeding.togglePick(4);
    expect(breeding.state.picks).toHaveLength(1);
    open();
    await running;
  });

  it('steps many generations in chunks with progress, re-sending the same picks', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(2);
    const pick = breeding.state.picks[0];
    const progress: number[] = [];
    breeding.store.subscribe((s) => s.progress && progress.push(s.progress.done));
    expect(await breeding.step(100)).toBe(true);
    const steps = server.calls.filter((c) => c.startsWith('step'));
    expect(steps).toHaveLength(20);
    expect(steps.every((c) => c.startsWith(`step e0 ${pick} 5 `))).toBe(true);
    expect([...new Set(progress)]).toEqual([0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70, 75, 80, 85, 90, 95, 100]);
    expect(breeding.state.viewing).toBe(100);
    expect(breeding.state.progress).toBeNull();
  });

  it('stops between chunks on Cancel and shows the nine reached', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(0);
    const unsubscribe = breeding.store.subscribe((s) => {
      if (s.progress?.done === 3 && !s.cancelling) breeding.cancel();
    });
    await breeding.step(10);
    unsubscribe();
    expect(server.calls.filter((c) => c.startsWith('step'))).toHaveLength(3);
    expect(breeding.state.viewing).toBe(3);
    expect(breeding.state.notice?.text).toMatch(/Stopped after 3 of 10/);
  });

  it('keeps the screen and the picks when a step fails', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(1);
    const before = breeding.state.shown;
    server.failNext = new ApiError('Invalid pick: no such individual (POST /steps, 422)', 422);
    expect(await breeding.next()).toBe(false);
    expect(breeding.state.shown).toBe(before);
    expect(breeding.state.picks).toHaveLength(1);
    expect(breeding.state.busy).toBeNull();
    expect(breeding.state.notice).toEqual({ kind: 'error', text: 'Invalid pick: no such individual (POST /steps, 422)' });
    expect(await breeding.next()).toBe(true);
  });

  it('reloads the evolution on a 409 and says so', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(0);
    const pick = breeding.state.picks[0]!;
    await server.step('e0', [pick], 2, undefined); // another tab moves it on
    expect(await breeding.next()).toBe(false);
    expect(breeding.state.viewing).toBe(2);
    expect(breeding.state.picks).toEqual([pick]);
    expect(breeding.state.notice?.text).toMatch(/changed elsewhere.*generation 2/);
  });

  it('goes back through the history with the picks made there, and forward again', async () => {
    const { breeding } = await started();
    breeding.togglePick(0);
    const first = breeding.state.picks;
    await breeding.next();
    breeding.togglePick(4);
    const latestPicks = breeding.state.picks;
    const latestShown = breeding.state.shown;
    expect(await breeding.back()).toBe(true);
    expect(breeding.state.viewing).toBe(0);
    expect(breeding.state.evolution?.generation).toBe(1);
    expect(breeding.state.picks).toEqual(first);
    expect(await breeding.back()).toBe(false);
    expect(await breeding.forward()).toBe(true);
    expect(breeding.state.viewing).toBe(1);
    expect(breeding.state.shown.map((i) => i.id)).toEqual(latestShown.map((i) => i.id));
    expect(breeding.state.picks).toEqual(latestPicks);
  });

  it('steps back and forward over the generations a many-generation step did not store', async () => {
    const { breeding } = await started();
    breeding.togglePick(0);
    await breeding.step(40); // chunks of 2 generations: 2, 4, ... 40 are stored
    expect(breeding.state.viewing).toBe(40);
    expect(await breeding.back()).toBe(true);
    expect(breeding.state.viewing).toBe(38);
    expect(await breeding.back()).toBe(true);
    expect(breeding.state.viewing).toBe(36);
    expect(await breeding.forward()).toBe(true);
    expect(breeding.state.viewing).toBe(38);
    expect(await breeding.forward()).toBe(true);
    expect(breeding.state.viewing).toBe(40);
    expect(breeding.state.notice).toBeNull();
  });

  it('branches when breeding from a past generation', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(0);
    await breeding.next();
    await breeding.next();
    await breeding.back();
    expect(breeding.state.viewing).toBe(1);
    breeding.togglePick(8);
    expect(await breeding.next()).toBe(true);
    expect(server.calls).toContain('branch e0 1');
    expect(breeding.state.evolution?.id).toBe('e1');
    expect(breeding.state.viewing).toBe(2);
    expect(breeding.state.notice?.text).toMatch(/Branched from generation 1/);
    expect(server.evolutions.get('e0')!.evolution.generation).toBe(2);
  });

  it('opens an evolution at a past generation', async () => {
    const { server, breeding } = await started();
    breeding.togglePick(0);
    await breeding.step(3);
    const other = new Breeding(server);
    expect(await other.open('e0', 1)).toBe(true);
    expect(other.state.viewing).toBe(1);
    expect(other.state.evolution?.generation).toBe(3);
    expect(await other.open('nope')).toBe(false);
    expect(other.state.notice?.kind).toBe('error');
    expect(other.state.viewing).toBe(1);
  });
});

describe('Breeding.adopt', () => {
  it('shows what a seed made of the evolution, keeping the picks still on show', async () => {
    const { breeding } = await started();
    const before = breeding.state.evolution!;
    const ids = breeding.state.shown.map((i) => String(i.id));
    breeding.togglePick(1);
    breeding.togglePick(8);
    const seeded = { ...before, version: 2, shown: [individual('seed'), ...before.shown.slice(0, 8)] };
    expect(await breeding.adopt(async () => seeded)).toBe(true);
    expect(breeding.state.shown[0]!.id).toBe('seed');
    expect(breeding.state.picks).toEqual([ids[1]]);
    expect(breeding.state.evolution?.version).toBe(2);
  });

  it('leaves everything as it was when the change fails', async () => {
    const { breeding } = await started();
    const shown = breeding.state.shown;
    expect(await breeding.adopt(async () => Promise.reject(new ApiError('Invalid seed: a normal genome cannot join', 422)))).toBe(false);
    expect(breeding.state.shown).toBe(shown);
    expect(breeding.state.notice?.text).toMatch(/cannot join/);
    expect(breeding.state.busy).toBeNull();
  });
});
