// The model the nine are shown on, as the person chooses it: the Models dialog
// (samples, shared, built in, the last file), a file from the file dialog or dropped
// on the page, and sharing the model on show. The model stage (modelStage.ts) keeps
// what is on show; this is the part a person touches.
import type { BufferGeometry } from 'three';
import { ApiError } from '../data/api';
import type { ApiClient, Genome, ModelSummary } from '../data/api';
import type { Breeding } from '../data/breeding';
import { MODEL_ACCEPT, ModelFileError, formatOf, loadModelFile } from '../rendering/loaders';
import type { LoadedModel } from '../rendering/loaders';
import { modelJson, whyNotShareable } from '../data/modelJson';
import { ModelStage } from '../rendering/modelStage';
import type { ShownModel } from '../rendering/modelStage';
import type { Ownership } from '../data/ownership';
import { PROCEDURAL_MODELS, proceduralGeometry } from '../rendering/procedural';
import { button, el, fileInput } from './dom';
import { ModelPicker } from './modelPicker';
import type { StatusBanner } from './status';

const NOTICE_MS = 6000;
/** A dropped .json smaller than this is looked into: it may be a perturbation. */
const SNIFF_BYTES = 1024 * 1024;

export interface ModelChoiceHost {
  api: ApiClient;
  breeding: Breeding;
  status: StatusBanner;
  ownership: Ownership;
  /** Show a geometry in all nine (Grid.setGeometry, then a frame). */
  show(geometry: BufferGeometry): void;
  /** A dropped perturbation .json goes here. */
  loadPerturbation(file: File): Promise<void>;
}

export class ModelChoice {
  readonly stage: ModelStage;
  /** Models, Load model…: for the panel. */
  readonly buttons: HTMLButtonElement[];
  /** The model on show, for the panel. */
  readonly line: HTMLElement;
  private readonly picker: ModelPicker;
  private readonly modelInput: HTMLInputElement;
  private readonly dropOverlay: HTMLElement;
  private readonly modelNames = new Map<string, string>();
  private lastFile: LoadedModel | null = null;
  private loadingModel = false;

  constructor(private readonly host: ModelChoiceHost) {
    this.stage = new ModelStage(host.api, (geometry) => host.show(geometry));
    this.picker = new ModelPicker({
      list: async (cursor) => {
        const page = await host.api.listModels(cursor);
        for (const model of page.items) this.modelNames.set(model.id, model.name);
        return page;
      },
      current: () => this.stage.current,
      lastFile: () => this.lastFile,
      ownsModel: (id) => host.ownership.modelToken(id) !== null,
      pickServer: (model) => this.pickServerModel(model),
      pickProcedural: (id) => this.pickProcedural(id),
      pickLastFile: async () => {
        if (this.lastFile === null) return 'No file model is loaded.';
        this.stage.showLocal(this.lastFile.geometry, { kind: 'file', name: this.lastFile.name });
        return null;
      },
      openFile: () => this.openFile(),
      share: (name) => this.shareModel(name),
      whyNoShare: () => this.whyNoShare(),
      deleteModel: (model) => this.deleteModel(model),
    });
    this.modelInput = fileInput(MODEL_ACCEPT, 'Model file', (file) => void this.loadModel(file));
    this.modelInput.id = 'model-file';
    document.body.append(this.modelInput);
    this.buttons = [
      button('Models…', () => this.openPicker(), {
        attrs: { id: 'models', 'aria-keyshortcuts': 'M', title: 'Pick the model the nine are shown on, or share yours (M)' },
      }),
      button('Load model…', () => this.openFile(), {
        attrs: { id: 'load-model', 'aria-keyshortcuts': 'O', title: 'Show a model file in all nine: glTF/GLB, OBJ, STL, PLY, three.js JSON (O); or drop it on the page' },
      }),
    ];
    this.line = el('p', { className: 'model-line', attrs: { id: 'model-line', 'aria-live': 'polite' } });
    this.stage.onChange((model) => this.showModelLine(model));
    this.dropOverlay = el('div', { className: 'drop-overlay', attrs: { id: 'drop-overlay', 'aria-hidden': 'true' } },
      el('div', {}, 'Drop a model (.glb, .gltf, .obj, .stl, .ply, three.js .json) or a perturbation .json'),
    ); // prettier-ignore
    this.dropOverlay.hidden = true;
    document.body.append(this.dropOverlay);
    this.bindDrop();
    void this.learnModelNames();
  }

  get isOpen(): boolean {
    return this.picker.isOpen;
  }

  openPicker(): void {
    this.picker.open();
  }

  openFile(): void {
    this.modelInput.click();
  }

  modelName(id: string | null): string {
    if (id === null) return 'no model';
    return this.modelNames.get(id) ?? id;
  }

  private async learnModelNames(): Promise<void> {
    try {
      let cursor: string | null = null;
      do {
        const page = await this.host.api.listModels(cursor);
        for (const model of page.items) this.modelNames.set(model.id, model.name);
        cursor = page.next;
      } while (cursor !== null);
    } catch {
      // Names then show as ids; the picker lists them again when opened.
    }
  }

  private async pickServerModel(model: ModelSummary): Promise<string | null> {
    const evolution = this.host.breeding.state.evolution;
    const wasPinned = this.stage.unpin();
    try {
      if (evolution !== null && ModelStage.modelIdOf(evolution) === model.id) {
        // The evolution already runs on it: only what the nine are drawn on changes back.
        await this.stage.showServer(model.id);
        return null;
      }
      const params = { ...this.newParams(), model_id: model.id };
      if (await this.host.breeding.start(params)) {
        this.host.status.info(`A new evolution on ${model.name}.`, { fadeAfterMs: NOTICE_MS });
        return null;
      }
      const problem = this.host.breeding.state.notice?.text ?? 'The evolution could not be started.';
      this.host.breeding.dismissNotice();
      if (wasPinned) this.stage.pin();
      return problem;
    } catch (error) {
      if (wasPinned) this.stage.pin();
      return messageOf(error);
    }
  }

  private async pickProcedural(id: string): Promise<string | null> {
    const model = PROCEDURAL_MODELS.find((m) => m.id === id);
    if (model === undefined) return `No built-in model “${id}”.`;
    try {
      this.stage.showLocal(await proceduralGeometry(id), { kind: 'procedural', id, name: model.name });
      return null;
    } catch (error) {
      return messageOf(error);
    }
  }

  /** Read, parse and show a model file; a bad one leaves the model on show as it was. */
  async loadModel(file: File): Promise<void> {
    if (this.loadingModel) {
      this.host.status.info('A model is still loading; wait for it first.', { fadeAfterMs: NOTICE_MS });
      return;
    }
    this.loadingModel = true;
    const status = this.host.status;
    status.info(`Reading “${file.name}”…`);
    try {
      const model = await loadModelFile(file, (progress) => {
        if (progress.phase === 'parsing') status.info(`Reading “${file.name}”: making one welded mesh of it…`);
        else if (progress.fraction !== null) status.info(`Reading “${file.name}”: ${Math.round(progress.fraction * 100)}%`);
      });
      this.lastFile = model;
      this.picker.closeChosen();
      this.stage.showLocal(model.geometry, { kind: 'file', name: model.name });
      status.info(`Showing “${model.name}” in all nine: ${count(model.vertices, 'vertex', 'vertices')}, ${count(model.triangles, 'triangle')}.`, { fadeAfterMs: NOTICE_MS });
    } catch (error) {
      const message = error instanceof ModelFileError ? error.message : `“${file.name}” could not be loaded: ${messageOf(error)}`;
      status.error(`${message} The model on show stays.`);
    } finally {
      this.loadingModel = false;
    }
  }

  private whyNoShare(): string | null {
    const model = this.stage.current;
    if (model === null) return 'No model is on show.';
    if (model.source.kind === 'server') return `“${model.source.name}” is on the server already. Load a file or pick a built-in model to share it.`;
    return whyNotShareable(model.geometry);
  }

  private async shareModel(name: string): Promise<string | null> {
    const why = this.whyNoShare();
    const model = this.stage.current;
    if (why !== null || model === null) return why;
    let body;
    try {
      body = modelJson(model.geometry);
    } catch (error) {
      return messageOf(error);
    }
    try {
      const created = await this.host.api.shareModel(name, body.json);
      this.host.ownership.ownModel(created.id, created.owner_token);
      this.modelNames.set(created.id, created.name);
      this.stage.markShared(created.id, created.name);
      this.host.status.info(`Shared “${created.name}”: anyone can pick it in Models.`, { fadeAfterMs: NOTICE_MS });
      return null;
    } catch (error) {
      if (error instanceof ApiError && error.status === 413) {
        return `The server refused it as too large (${(body.bytes / 1024 / 1024).toFixed(1)} MB): it takes at most 50 MB and 500,000 vertices.`;
      }
      return messageOf(error);
    }
  }

  private async deleteModel(model: ModelSummary): Promise<string | null> {
    const token = this.host.ownership.modelToken(model.id);
    if (token === null) return 'Only the browser that shared it can delete it.';
    try {
      await this.host.api.deleteModel(model.id, token);
    } catch (error) {
      return messageOf(error);
    }
    this.host.ownership.forgetModel(model.id);
    const shown = this.stage.current;
    // The model stays on show, as a model the server no longer has.
    if (shown?.source.kind === 'server' && shown.source.id === model.id) this.stage.showLocal(shown.geometry, { kind: 'file', name: model.name });
    this.host.status.info(`Deleted the shared model “${model.name}”.`, { fadeAfterMs: NOTICE_MS });
    return null;
  }

  private bindDrop(): void {
    let depth = 0;
    const hasFiles = (event: DragEvent) => event.dataTransfer?.types.includes('Files') ?? false;
    window.addEventListener('dragenter', (event) => {
      if (!hasFiles(event)) return;
      depth++;
      this.dropOverlay.hidden = false;
    });
    window.addEventListener('dragleave', (event) => {
      if (!hasFiles(event)) return;
      depth = Math.max(0, depth - 1);
      if (depth === 0) this.dropOverlay.hidden = true;
    });
    window.addEventListener('dragover', (event) => {
      if (!hasFiles(event)) return;
      event.preventDefault();
      if (event.dataTransfer) event.dataTransfer.dropEffect = 'copy';
    });
    window.addEventListener('drop', (event) => {
      if (!hasFiles(event)) return;
      event.preventDefault();
      depth = 0;
      this.dropOverlay.hidden = true;
      const file = event.dataTransfer?.files[0];
      if (file !== undefined) void this.takeDropped(file);
    });
  }

  /** A dropped .json may be a perturbation (it has a genome) or a three.js model. */
  private async takeDropped(file: File): Promise<void> {
    if (formatOf(file.name) === 'json' && file.size < SNIFF_BYTES) {
      const text = await file.text();
      if (looksLikePerturbation(text)) return this.host.loadPerturbation(file);
    }
    return this.loadModel(file);
  }

  private showModelLine(model: ShownModel): void {
    const where = model.source.kind === 'server' ? '' : model.source.kind === 'file' ? ' · from a file' : ' · built in';
    this.line.replaceChildren(
      el('span', { className: 'model-line-label' }, 'Model'),
      el('span', { className: 'model-line-name', attrs: { title: model.source.name } }, model.source.name),
      el('span', { className: 'model-line-detail' }, `${model.vertices.toLocaleString('en')} vertices${where}`),
    );
  }

  /** The model a save names: the one on show when the server has it, else the evolution's. */
  serverModelId(): string | null {
    const source = this.stage.current?.source;
    if (source?.kind === 'server') return source.id;
    const evolution = this.host.breeding.state.evolution;
    return evolution === null ? null : ModelStage.modelIdOf(evolution);
  }

  /** Parameters for a new evolution like the current one (a fresh random seed), on the model on show. */
  newParams(mode?: Genome['mode']): Record<string, unknown> {
    const params: Record<string, unknown> = { ...(this.host.breeding.state.evolution?.params ?? {}) };
    delete params['seed'];
    delete params['model_id'];
    if (mode !== undefined) params['mode'] = mode;
    const model = this.serverModelId();
    if (model !== null) params['model_id'] = model;
    return params;
  }
}

function looksLikePerturbation(text: string): boolean {
  try {
    const json = JSON.parse(text) as unknown;
    return typeof json === 'object' && json !== null && 'genome' in json;
  } catch {
    return false;
  }
}

function count(n: number, one: string, many = `${one}s`): string {
  return `${n.toLocaleString('en')} ${n === 1 ? one : many}`;
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
