// The model on show in all nine cells, and where it came from. It follows the
// evolution (its params.model_id) until the person chooses one the server does not
// have (a file, a procedural one): that stays on show across steps and evolutions,
// since genomes do not depend on the model, until they pick a server model again.
//
//   const stage = new ModelStage(api, (geometry) => grid.setGeometry(geometry));
//   new Breeding(api, { prepare: (evolution) => stage.prepare(evolution) });
//   stage.showLocal(geometry, { kind: 'file', name: 'bunny.glb' });
import type { BufferGeometry } from 'three';
import type { Evolution } from '../data/api';
import { countsOf } from './loaders';
import { geometryFromJson } from './models';

export const DEFAULT_MODEL_ID = 'human';

export type ModelSource =
  | { kind: 'server'; id: string; name: string }
  | { kind: 'procedural'; id: string; name: string }
  | { kind: 'file'; name: string };

export interface ShownModel {
  source: ModelSource;
  geometry: BufferGeometry;
  vertices: number;
}

export interface ModelApi {
  getModel(id: string): Promise<{ id: string; name: string; model: unknown }>;
}

type Listener = (model: ShownModel) => void;

export class ModelStage {
  private shown: ShownModel | null = null;
  /** True when the person chose the model on show, so it stays whatever the evolution. */
  private pinned = false;
  private readonly listeners = new Set<Listener>();

  constructor(
    private readonly api: ModelApi,
    private readonly show: (geometry: BufferGeometry) => void,
  ) {}

  get current(): ShownModel | null {
    return this.shown;
  }

  /** True while the model on show was chosen by the person rather than by the evolution. */
  get isPinned(): boolean {
    return this.pinned;
  }

  /** The server model an evolution runs on. */
  static modelIdOf(evolution: Evolution): string {
    for (const id of [evolution.model_id, evolution.params['model_id']]) {
      if (typeof id === 'string' && id !== '') return id;
    }
    return DEFAULT_MODEL_ID;
  }

  /** Before an evolution's nine are shown: its server model, unless the person chose one. */
  async prepare(evolution: Evolution): Promise<void> {
    if (this.pinned) return;
    await this.showServer(ModelStage.modelIdOf(evolution));
  }

  /** Show server model `id` (fetched unless it is on show already). */
  async showServer(id: string): Promise<void> {
    const shown = this.shown;
    if (shown?.source.kind === 'server' && shown.source.id === id) return;
    const model = await this.api.getModel(id);
    this.replace({ kind: 'server', id, name: model.name }, geometryFromJson(model.model));
  }

  /** Show a prepared (normalised, welded) geometry the server does not have; it stays across evolutions. */
  showLocal(geometry: BufferGeometry, source: Exclude<ModelSource, { kind: 'server' }>): void {
    this.pinned = true;
    this.replace(source, geometry);
  }

  /** Let the evolutions choose the model again; returns whether the person had chosen one. */
  unpin(): boolean {
    const was = this.pinned;
    this.pinned = false;
    return was;
  }

  /** Keep the model on show across evolutions (again, after unpin). */
  pin(): void {
    this.pinned = true;
  }

  /** The model on show is now on the server as `id` (it was shared). */
  markShared(id: string, name: string): void {
    if (this.shown === null) return;
    this.shown = { ...this.shown, source: { kind: 'server', id, name } };
    for (const listener of this.listeners) listener(this.shown);
  }

  /** Call `listener` after each change of the model on show; returns the function that stops it. */
  onChange(listener: Listener): () => void {
    this.listeners.add(listener);
    return () => this.listeners.delete(listener);
  }

  private replace(source: ModelSource, geometry: BufferGeometry): void {
    this.show(geometry);
    this.shown = { source, geometry, vertices: countsOf(geometry).vertices };
    for (const listener of this.listeners) listener(this.shown);
  }
}
