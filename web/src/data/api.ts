// The typed REST client. Every failure becomes an ApiError whose message a person
// can read on the page: the server's problem+json title and detail when there is one.

/** A node of a genome's expression tree, as the server sends it (s-expression JSON). */
export type Tree = number | string | [string, ...Tree[]];

export interface Genome {
  mode: 'uniform' | 'axes' | 'normal';
  trees: Tree[];
}

/** One individual shown in the grid. */
export interface Individual {
  /** Unique within its evolution (the server may send a string or a number). */
  id: string | number;
  genome: Genome;
  /** Infix text of the equation, for people (shown as text, never as HTML). */
  text: string;
  /** GLSL declarations: the sb* uniforms, helpers and sb_displacement(). */
  glsl: string;
  /**
   * The same displacement split at time (shapebreeder/expr/glsl.py): `prepass`
   * computes its time-free parts once per vertex into `sbStatic`, which `glsl` reads.
   * `values`: how many of its components are used (1-4). Absent or null when every
   * operation depends on time.
   */
  split?: { prepass: string; glsl: string; values: number } | null;
  /** Where it reaches over the loop at amplitude 1 (robust to a few outlier vertices). */
  extent?: Extent | null;
}

/** A box, [x, y, z] corners, in model units (the server's evolution/extents.py). */
export interface Extent {
  low: [number, number, number];
  high: [number, number, number];
}

export interface Evolution {
  id: string;
  generation: number;
  params: Record<string, unknown>;
  shown: Individual[];
  /** The model it evolves on (the server also keeps it in params.model_id). */
  model_id?: string | null;
  /** Optimistic-concurrency version: a step sent with an older one gets a 409. */
  version?: number;
  /** The evolution this one was branched from, if any. */
  branched_from?: string | null;
  /** The most generations one step request may ask for (the server's work limit). */
  max_generations_per_step?: number;
}

/** One generation of an evolution's history. */
export interface Generation {
  evolution_id: string;
  number: number;
  shown: Individual[];
  /** The ids picked at this generation to breed the next (empty for the latest). */
  picks: string[];
}

export interface ModelSummary {
  id: string;
  name: string;
  vertex_count: number;
  /** True for the models the server ships (human, bunny, Suzanne). */
  sample?: boolean;
  created_at: string;
}

export interface Model extends ModelSummary {
  /** three.js JSON, Object format 4. */
  model: unknown;
}

export interface Page<T> {
  items: T[];
  total: number;
  next: string | null;
}

export interface ModelCreated extends ModelSummary {
  /** Deletes the model (Authorization: Bearer); only its sharer has it. */
  owner_token: string;
}

/** A perturbation saved to the public gallery. */
export interface Perturbation {
  id: number;
  name: string;
  note: string;
  genome: Genome;
  text: string;
  model_id: string | null;
  /** The perturbation it was seeded from, if any. */
  parent_id: number | null;
  thumbnail_url: string | null;
  created_at: string;
}

export interface PerturbationCreated extends Perturbation {
  /** Deletes it (Authorization: Bearer); only its saver has it. */
  owner_token: string;
}

export interface NewPerturbation {
  name: string;
  note?: string;
  genome: Genome;
  model_id?: string | null;
  parent_id?: number | null;
  /** A PNG as a data: URL. */
  thumbnail?: string;
}

export interface GalleryQuery {
  q?: string;
  sort?: 'newest' | 'oldest';
  limit?: number;
  cursor?: string | null;
}

export interface PerturbationPage extends Page<Perturbation> {
  /** False when the server stopped counting (there are more than total). */
  total_is_exact?: boolean;
}

export type ShaderTarget = 'three' | 'glsl' | 'godot' | 'unity' | 'unreal';

export interface ShaderCode {
  target: ShaderTarget;
  filename: string;
  code: string;
}

/** An expression parsed by the server: its genome, canonical text and GLSL. */
export interface Expression {
  genome: Genome;
  text: string;
  glsl: string;
}

/** What goes into an evolution's population: a saved perturbation or a bare genome. */
export type Seed = { perturbation_id: number } | { genome: Genome };

export type BakeFormat = 'glb' | 'obj' | 'json' | 'stl' | '3mf' | 'glb-animation';

export interface BakeOptions {
  model?: string | null;
  t?: number;
  amplitude?: number;
  format?: BakeFormat;
  /** glb-animation: frames of the loop (the server picks by the model's size when missing). */
  frames?: number;
}

/** A baked file and what the server said about it (X-Shapebreeder-* headers, e.g. Folded-Faces). */
export interface BakedFile {
  blob: Blob;
  facts: Record<string, string>;
}

/** A saved perturbation by id, or a genome not saved. */
export type ExportSource = { id: number } | { genome: Genome };

const FACT_PREFIX = 'x-shapebreeder-';

/** An RFC 9457 problem, as the server sends for every error. */
export interface Problem {
  type?: string;
  title?: string;
  status?: number;
  detail?: string;
}

export class ApiError extends Error {
  override name = 'ApiError';

  constructor(
    message: string,
    /** HTTP status, or 0 when no response came. */
    readonly status: number,
    readonly problem: Problem | null = null,
  ) {
    super(message);
  }
}

type Fetch = (input: string, init?: RequestInit) => Promise<Response>;

export class ApiClient {
  constructor(
    private readonly base = '',
    private readonly fetchImpl: Fetch = (input, init) => fetch(input, init),
  ) {}

  health(): Promise<{ status: string }> {
    return this.request('GET', '/api/health');
  }

  listModels(cursor: string | null = null): Promise<Page<ModelSummary>> {
    return this.request('GET', `/api/models${query({ cursor })}`);
  }

  async getModel(id: string): Promise<Model> {
    const model = await this.request<Model>('GET', `/api/models/${encodeURIComponent(id)}`);
    if (!isObject(model) || !isObject(model.model)) {
      throw new ApiError(`Model “${id}” came without its geometry`, 200);
    }
    return model;
  }

  /** A new evolution; `seed` starts it with a saved perturbation or a genome on show. */
  async createEvolution(
    params: Record<string, unknown> = {},
    seed?: { seed_perturbation_id: number } | { seed_genome: Genome },
  ): Promise<Evolution> {
    return checkEvolution(await this.request('POST', '/api/evolutions', { params, ...seed }));
  }

  async getEvolution(id: string): Promise<Evolution> {
    return checkEvolution(await this.request('GET', evolutionPath(id)));
  }

  /**
   * Breed `generations` generations from `picks`, steering away from `rejects` (cells
   * marked "not like this"); 409 unless at `expectedVersion` (when given).
   */
  async step(id: string, picks: string[], generations = 1, expectedVersion?: number, rejects: string[] = []): Promise<Evolution> {
    const body: Record<string, unknown> = { picks, generations };
    if (rejects.length > 0) body['rejects'] = rejects;
    if (expectedVersion !== undefined) body['expected_version'] = expectedVersion;
    return checkEvolution(await this.request('POST', `${evolutionPath(id)}/steps`, body));
  }

  /** The generation numbers `id`'s history holds, oldest first. */
  async getGenerationNumbers(id: string): Promise<number[]> {
    const body = await this.request('GET', `${evolutionPath(id)}/generations`);
    const numbers = isObject(body) && Array.isArray(body.numbers) ? body.numbers : null;
    if (numbers === null || !numbers.every((n) => typeof n === 'number')) {
      throw new ApiError('The server sent a history without its generation numbers', 200);
    }
    return numbers as number[];
  }

  async getGeneration(id: string, number: number): Promise<Generation> {
    return checkGeneration(await this.request('GET', `${evolutionPath(id)}/generations/${number}`));
  }

  /** A new evolution going on from generation `generation` of evolution `id`. */
  async branch(id: string, generation: number): Promise<Evolution> {
    return checkEvolution(await this.request('POST', `${evolutionPath(id)}/branches`, { generation }));
  }

  /** Put a saved perturbation or a genome into evolution `id`'s population, on show at once. */
  async seed(id: string, seed: Seed): Promise<Evolution> {
    return checkEvolution(await this.request('POST', `${evolutionPath(id)}/seeds`, seed));
  }

  // --- the gallery ---------------------------------------------------------------

  listPerturbations(options: GalleryQuery = {}): Promise<PerturbationPage> {
    return this.request('GET', `/api/perturbations${query({ ...options, q: options.q || null })}`);
  }

  getPerturbation(id: number): Promise<Perturbation> {
    return this.request('GET', perturbationPath(id));
  }

  savePerturbation(perturbation: NewPerturbation): Promise<PerturbationCreated> {
    return this.request('POST', '/api/perturbations', perturbation);
  }

  async deletePerturbation(id: number, ownerToken: string): Promise<void> {
    await this.send('DELETE', perturbationPath(id), undefined, ownerToken);
  }

  perturbationShader(id: number, target: ShaderTarget): Promise<ShaderCode> {
    return this.request('GET', `${perturbationPath(id)}/shader${query({ target })}`);
  }

  /** Shader code of a saved perturbation or an unsaved genome; `model` is for unity and unreal. */
  shader(source: ExportSource, target: ShaderTarget, model?: string | null): Promise<ShaderCode> {
    if ('id' in source) return this.request('GET', `${perturbationPath(source.id)}/shader${query({ target, model })}`);
    return this.request('POST', '/api/shaders', { genome: source.genome, target, ...(model ? { model } : {}) });
  }

  /** A file of a saved perturbation or an unsaved genome: one frame, or one loop (glb-animation). */
  async bakeFile(source: ExportSource, options: BakeOptions): Promise<BakedFile> {
    let response: Response;
    if ('genome' in source) {
      const body = Object.fromEntries(Object.entries({ genome: source.genome, ...options }).filter(([, v]) => v !== null && v !== undefined));
      response = await this.send('POST', '/api/bakes', body);
    } else if (options.format === 'glb-animation') {
      const { model, amplitude, frames } = options;
      response = await this.send('GET', `${perturbationPath(source.id)}/animation${query({ model, amplitude, frames })}`);
    } else {
      response = await this.send('GET', `${perturbationPath(source.id)}/bake${query({ ...options })}`);
    }
    const facts: Record<string, string> = {};
    response.headers.forEach((value, name) => {
      if (name.toLowerCase().startsWith(FACT_PREFIX)) facts[name.slice(FACT_PREFIX.length).toLowerCase()] = value;
    });
    return { blob: await response.blob(), facts };
  }

  /** The perturbation baked onto a model at time t, as a file (GLB by default). */
  async bakePerturbation(id: number, options: BakeOptions = {}): Promise<Blob> {
    const response = await this.send('GET', `${perturbationPath(id)}/bake${query({ ...options })}`);
    return response.blob();
  }

  parseExpression(text: string, mode: Genome['mode']): Promise<Expression> {
    return this.request('POST', '/api/expressions/parse', { text, mode });
  }

  // --- models --------------------------------------------------------------------

  shareModel(name: string, model: unknown): Promise<ModelCreated> {
    return this.request('POST', '/api/models', { name, model });
  }

  async deleteModel(id: string, ownerToken: string): Promise<void> {
    await this.send('DELETE', `/api/models/${encodeURIComponent(id)}`, undefined, ownerToken);
  }

  private async request<T>(method: string, path: string, body?: unknown): Promise<T> {
    const response = await this.send(method, path, body);
    const json = parseJson(await response.text());
    if (json === undefined) {
      throw new ApiError(`The server answered ${method} ${path} with something that is not JSON`, response.status);
    }
    return json as T;
  }

  /** The response to a request, or the ApiError for a failure (no response or not 2xx). */
  private async send(method: string, path: string, body?: unknown, bearer?: string): Promise<Response> {
    const headers: Record<string, string> = { Accept: 'application/json' };
    if (bearer !== undefined) headers['Authorization'] = `Bearer ${bearer}`;
    const init: RequestInit = { method, headers };
    if (body !== undefined) {
      headers['Content-Type'] = 'application/json';
      init.body = JSON.stringify(body);
    }
    let response: Response;
    try {
      response = await this.fetchImpl(this.base + path, init);
    } catch (error) {
      throw new ApiError(`Could not reach the server (${method} ${path}): ${messageOf(error)}`, 0);
    }
    if (!response.ok) throw errorFor(method, path, response, parseJson(await response.text()));
    return response;
  }
}

/** The readable error for a failed response; exported for tests. */
export function errorFor(method: string, path: string, response: Response, json: unknown): ApiError {
  const problem = isObject(json) ? (json as Problem) : null;
  const title = stringOr(problem?.title, response.statusText || `HTTP ${response.status}`);
  const detail = stringOr(problem?.detail, '');
  const message = `${title}${detail && detail !== title ? `: ${detail}` : ''} (${method} ${path}, ${response.status})`;
  return new ApiError(message, response.status, problem);
}

/** The evolution in `json`, or an ApiError saying what is missing. */
export function checkEvolution(json: unknown): Evolution {
  const fail = (what: string): never => {
    throw new ApiError(`The server sent an evolution without ${what}`, 200);
  };
  if (!isObject(json)) return fail('a body');
  if (typeof json.id !== 'string') fail('an id');
  if (typeof json.generation !== 'number') fail('a generation');
  checkShown(json.shown, fail);
  return { ...json, params: isObject(json.params) ? json.params : {} } as unknown as Evolution;
}

/** The generation in `json`, or an ApiError saying what is missing. */
export function checkGeneration(json: unknown): Generation {
  const fail = (what: string): never => {
    throw new ApiError(`The server sent a generation without ${what}`, 200);
  };
  if (!isObject(json)) return fail('a body');
  if (typeof json.number !== 'number') fail('a number');
  checkShown(json.shown, fail);
  const picks = Array.isArray(json.picks) ? json.picks.map(String) : [];
  return { ...json, picks } as unknown as Generation;
}

function checkShown(shown: unknown, fail: (what: string) => never): void {
  if (!Array.isArray(shown)) return fail('the individuals shown');
  shown.forEach((individual: unknown, i: number) => {
    if (!isObject(individual)) return fail(`individual ${i + 1}`);
    if (typeof individual.id !== 'string' && typeof individual.id !== 'number') fail(`an id for individual ${i + 1}`);
    for (const field of ['text', 'glsl'] as const) {
      if (typeof individual[field] !== 'string') fail(`a ${field} for individual ${i + 1}`);
    }
  });
}

function evolutionPath(id: string): string {
  return `/api/evolutions/${encodeURIComponent(id)}`;
}

function perturbationPath(id: number): string {
  return `/api/perturbations/${encodeURIComponent(String(id))}`;
}

/** `?a=1&b=2` of the values that are set (none: ''). */
export function query(values: Record<string, string | number | null | undefined>): string {
  const params = new URLSearchParams();
  for (const [name, value] of Object.entries(values)) {
    if (value !== null && value !== undefined) params.set(name, String(value));
  }
  const text = params.toString();
  return text === '' ? '' : `?${text}`;
}

function parseJson(text: string): unknown {
  if (text === '') return undefined;
  try {
    return JSON.parse(text) as unknown;
  } catch {
    return undefined;
  }
}

function isObject(value: unknown): value is Record<string, unknown> {
  return typeof value === 'object' && value !== null && !Array.isArray(value);
}

function stringOr(value: unknown, fallback: string): string {
  return typeof value === 'string' && value !== '' ? value : fallback;
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
