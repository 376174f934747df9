import { describe, expect, it } from 'vitest';
import { ApiClient, ApiError, checkEvolution, checkGeneration } from './api';

interface Call {
  url: string;
  init: RequestInit | undefined;
}

function client(respond: (call: Call) => Response | Promise<Response>): { api: ApiClient; calls: Call[] } {
  const calls: Call[] = [];
  const api = new ApiClient('', async (url, init) => {
    const call = { url, init };
    calls.push(call);
    return respond(call);
  });
  return { api, calls };
}

function json(body: unknown, status = 200, type = 'application/json'): Response {
  return new Response(JSON.stringify(body), { status, headers: { 'Content-Type': type } });
}

const individual = { id: 'i0', genome: { mode: 'uniform', trees: ['x'] }, text: 'x', glsl: 'vec3 sb_displacement' };
const evolution = { id: 'abc', generation: 0, params: { population: 100 }, shown: Array(9).fill(individual) };

describe('ApiClient', () => {
  it('creates an evolution with a JSON body', async () => {
    const { api, calls } = client(() => json(evolution, 201));
    const created = await api.createEvolution({});
    expect(created.id).toBe('abc');
    expect(created.shown).toHaveLength(9);
    expect(calls[0]!.url).toBe('/api/evolutions');
    expect(calls[0]!.init?.method).toBe('POST');
    expect(calls[0]!.init?.body).toBe('{"params":{}}');
    expect((calls[0]!.init?.headers as Record<string, string>)['Content-Type']).toBe('application/json');
  });

  it('escapes ids in paths', async () => {
    const { api, calls } = client(() => json(evolution));
    await api.getEvolution('a/b c');
    expect(calls[0]!.url).toBe('/api/evolutions/a%2Fb%20c');
  });

  it('turns a problem+json response into a readable ApiError', async () => {
    const problem = { type: 'about:blank', title: 'Not Found', status: 404, detail: 'No evolution "zzz".' };
    const { api } = client(() => json(problem, 404, 'application/problem+json'));
    const error = await api.getEvolution('zzz').catch((e: unknown) => e);
    expect(error).toBeInstanceOf(ApiError);
    expect((error as ApiError).status).toBe(404);
    expect((error as ApiError).problem).toEqual(problem);
    expect((error as ApiError).message).toBe('Not Found: No evolution "zzz". (GET /api/evolutions/zzz, 404)');
  });

  it('explains an error response that is not JSON', async () => {
    const { api } = client(() => new Response('<html>oops</html>', { status: 502, statusText: 'Bad Gateway' }));
    await expect(api.health()).rejects.toThrow('Bad Gateway (GET /api/health, 502)');
  });

  it('explains a server it cannot reach', async () => {
    const { api } = client(() => Promise.reject(new TypeError('Failed to fetch')));
    await expect(api.listModels()).rejects.toThrow(/Could not reach the server \(GET \/api\/models\): Failed to fetch/);
  });

  it('explains a success that is not JSON', async () => {
    const { api } = client(() => new Response('hello', { status: 200 }));
    await expect(api.health()).rejects.toThrow(/not JSON/);
  });

  it('steps with the picks, the count and the expected version', async () => {
    const { api, calls } = client(() => json({ ...evolution, generation: 5 }));
    const stepped = await api.step('abc', ['1', '7'], 5, 3);
    expect(stepped.generation).toBe(5);
    expect(calls[0]!.url).toBe('/api/evolutions/abc/steps');
    expect(calls[0]!.init?.method).toBe('POST');
    expect(JSON.parse(calls[0]!.init?.body as string)).toEqual({ picks: ['1', '7'], generations: 5, expected_version: 3 });
  });

  it('leaves the version out of a step when none is known', async () => {
    const { api, calls } = client(() => json(evolution));
    await api.step('abc', ['1']);
    expect(JSON.parse(calls[0]!.init?.body as string)).toEqual({ picks: ['1'], generations: 1 });
  });

  it('reads a generation of the history and branches from one', async () => {
    const generation = { evolution_id: 'abc', number: 2, shown: [individual], picks: ['i0'] };
    const { api, calls } = client((call) => (call.url.endsWith('/branches') ? json({ ...evolution, id: 'new' }, 201) : json(generation)));
    expect((await api.getGeneration('abc', 2)).picks).toEqual(['i0']);
    expect(calls[0]!.url).toBe('/api/evolutions/abc/generations/2');
    expect((await api.branch('abc', 2)).id).toBe('new');
    expect(calls[1]!.init?.body).toBe('{"generation":2}');
  });

  it('wants the geometry with a model', async () => {
    const { api } = client(() => json({ id: 'human', name: 'Human', vertex_count: 3, created_at: '' }));
    await expect(api.getModel('human')).rejects.toThrow(/without its geometry/);
  });
});

describe('checkEvolution', () => {
  it('accepts the documented shape, and numeric individual ids', () => {
    expect(checkEvolution({ ...evolution, shown: [{ ...individual, id: 3 }] }).shown[0]!.id).toBe(3);
  });

  it.each([
    [null, 'a body'],
    [{ ...evolution, id: 1 }, 'an id'],
    [{ ...evolution, shown: undefined }, 'the individuals shown'],
    [{ ...evolution, shown: [{ ...individual, glsl: null }] }, 'a glsl for individual 1'],
    [{ ...evolution, shown: [individual, { ...individual, text: 5 }] }, 'a text for individual 2'],
  ])('names what is missing in %j', (body, what) => {
    expect(() => checkEvolution(body)).toThrow(`The server sent an evolution without ${what}`);
  });
});

describe('checkGeneration', () => {
  it('accepts a generation and reads its picks as strings', () => {
    expect(checkGeneration({ number: 1, shown: [individual], picks: [3] }).picks).toEqual(['3']);
  });

  it('names what is missing', () => {
    expect(() => checkGeneration({ shown: [] })).toThrow('The server sent a generation without a number');
    expect(() => checkGeneration({ number: 1 })).toThrow('without the individuals shown');
  });
});

describe('ApiClient: gallery and models', () => {
  const saved = { id: 7, name: 'n', note: '', genome: individual.genome, text: 'x', model_id: 'human', parent_id: null,
    thumbnail_url: '/api/perturbations/7/thumbnail.png', created_at: '' };

  it('lists the gallery with only the query fields that are set', async () => {
    const { api, calls } = client(() => json({ items: [saved], total: 1, next: null }));
    await api.listPerturbations({ q: 'sin(y)', sort: 'oldest', cursor: null });
    expect(calls[0]!.url).toBe('/api/perturbations?q=sin%28y%29&sort=oldest');
    await api.listPerturbations({ q: '' });
    expect(calls[1]!.url).toBe('/api/perturbations');
  });

  it('deletes with the owner token as a bearer and takes an empty 204', async () => {
    const { api, calls } = client(() => new Response(null, { status: 204 }));
    await api.deletePerturbation(7, 'tok');
    expect(calls[0]!.init?.method).toBe('DELETE');
    expect((calls[0]!.init?.headers as Record<string, string>)['Authorization']).toBe('Bearer tok');
  });

  it('says why a delete was refused', async () => {
    const { api } = client(() => json({ title: 'Forbidden', detail: 'only the owner token', status: 403 }, 403));
    await expect(api.deletePerturbation(7, 'wrong')).rejects.toMatchObject({ status: 403 });
  });

  it('seeds an evolution and starts one seeded', async () => {
    const { api, calls } = client(() => json(evolution, 201));
    await api.seed('abc', { perturbation_id: 7 });
    expect(calls[0]!.url).toBe('/api/evolutions/abc/seeds');
    expect(calls[0]!.init?.body).toBe('{"perturbation_id":7}');
    await api.createEvolution({ mode: 'uniform' }, { seed_genome: individual.genome as never });
    expect(JSON.parse(calls[1]!.init?.body as string)).toEqual({ params: { mode: 'uniform' }, seed_genome: individual.genome });
  });

  it('bakes to a blob', async () => {
    const { api, calls } = client(() => new Response(new Uint8Array([1, 2, 3]), { status: 200 }));
    const blob = await api.bakePerturbation(7, { model: 'bunny', t: 1.5, amplitude: 1, format: 'obj' });
    expect(blob.size).toBe(3);
    expect(calls[0]!.url).toBe('/api/perturbations/7/bake?model=bunny&t=1.5&amplitude=1&format=obj');
  });
});
