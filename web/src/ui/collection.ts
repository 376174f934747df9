// What a person keeps and brings: Save (to the public gallery), the Gallery, Export
// (shader and baked mesh), Load perturbation, and the models (modelChoice.ts). It
// puts its buttons in the panel's slots (index.html #slots) and builds its dialogs
// itself; main.ts hands it the page's parts and passes it its keyboard commands.
//
//   const collection = new Collection({ api, grid, breeding, status, time, amplitude, redraw });
//   new Breeding(api, { prepare: (evolution) => collection.models.prepare(evolution) });
//   collection.run('gallery');
import './collection.css';
import { PerspectiveCamera } from 'three';
import { ApiError } from '../data/api';
import type { ApiClient, Evolution, ExportSource, Genome, Individual, Perturbation } from '../data/api';
import type { Breeding } from '../data/breeding';
import type { Grid } from '../rendering/grid';
import { ModelStage } from '../rendering/modelStage';
import type { RecordOptions } from '../rendering/loopRecorder';
import { OffscreenView } from '../rendering/offscreen';
import { Ownership, genomeAs, genomeKey } from '../data/ownership';
import { button, download, fileInput, fileStem } from './dom';
import { EXPORT_KEYS, ExportDialog } from './exportDialog';
import type { ExportSubject, FileFormat, PreparedFile } from './exportDialog';
import { GALLERY_KEYS, Gallery } from './gallery';
import type { HelpSection } from './help';
import { ModelChoice } from './modelChoice';
import { MODEL_KEYS } from './modelPicker';
import { SaveDialog } from './saveDialog';
import type { StatusBanner } from './status';

export type CollectionCommand =
  | 'save'
  | 'exportShader'
  | 'downloadMesh'
  | 'gallery'
  | 'loadPerturbation'
  | 'models'
  | 'loadModel'
  | 'shareModel';

export const THUMBNAIL_SIZE = 256;

/** The keys inside its dialogs, for the help overlay (HelpDialog). */
export const DIALOG_KEYS: HelpSection[] = [
  { title: 'In the gallery', rows: GALLERY_KEYS },
  { title: 'In Export and Models', rows: [...EXPORT_KEYS, ...MODEL_KEYS, [['Esc'], 'Close the dialog']] },
];
const NOTICE_MS = 6000;

export interface CollectionHost {
  api: ApiClient;
  grid: Grid;
  breeding: Breeding;
  status: StatusBanner;
  /** The animation's time now. */
  time(): number;
  /** The amplitude on show. */
  amplitude(): number;
  /** Draw a frame soon: the model or the nine changed. */
  redraw(): void;
}

/** What browser tests read (window.__shapebreederCollection). */
export interface CollectionHooks {
  model(): { kind: string; name: string; vertices: number; id: string | null } | null;
  /** Record loops with these fps and size (browser tests draw few frames on a software GPU). */
  setRecording(options: Partial<RecordOptions>): void;
}

declare global {
  interface Window {
    __shapebreederCollection: CollectionHooks;
  }
}

/** The perturbation file Download writes and Load perturbation reads. */
export interface PerturbationFile {
  name: string;
  genome: Genome;
  text: string;
}

export class Collection {
  readonly models: ModelStage;
  private readonly ownership = new Ownership();
  private readonly offscreen: OffscreenView;
  private readonly saveDialog = new SaveDialog();
  private readonly gallery: Gallery;
  private readonly exportDialog: ExportDialog;
  private readonly modelChoice: ModelChoice;
  private readonly perturbationInput: HTMLInputElement;
  private readonly buttons: Record<'save' | 'export', HTMLButtonElement>;
  private readonly perturbationNames = new Map<number, string>();
  private readonly glslCache = new Map<number, Promise<string>>();
  private readonly hooks: CollectionHooks;
  /** Browser tests record few frames: fps and size over the defaults. */
  private recordingOverride: Partial<RecordOptions> = {};

  constructor(private readonly host: CollectionHost) {
    const { api, grid } = host;
    this.modelChoice = new ModelChoice({
      api,
      breeding: host.breeding,
      status: host.status,
      ownership: this.ownership,
      show: (geometry) => {
        grid.setGeometry(geometry);
        host.redraw();
      },
      loadPerturbation: (file) => this.loadPerturbation(file),
    });
    this.models = this.modelChoice.stage;
    this.offscreen = new OffscreenView(grid.renderer, grid.uniforms, grid.quality.shading);
    this.gallery = new Gallery({
      list: async (query) => {
        const page = await api.listPerturbations(query);
        for (const item of page.items) this.perturbationNames.set(item.id, item.name);
        return page;
      },
      owns: (item) => this.ownership.perturbationToken(item.id) !== null,
      modelName: (id) => this.modelChoice.modelName(id),
      glslOf: (item) => this.glslOf(item),
      ancestors: (item) => ancestorsOf(item, (id) => this.host.api.getPerturbation(id)),
      draw: (canvas, glsl, pose, t) => {
        const model = this.models.current;
        if (model === null) return;
        grid.uniforms.sbTime.value = t ?? host.time();
        this.offscreen.draw(canvas, model.geometry, glsl, pose);
      },
      time: () => host.time(),
      pose: () => this.previewPose(),
      release: () => this.offscreen.dispose(),
      seed: (item) => this.seed(item),
      startFrom: (item) => this.startFrom(item),
      remove: (item) => this.removePerturbation(item),
      downloadMesh: (item, format) => this.downloadMesh(item.id, format),
      whyNoMesh: () => this.whyNoMesh(),
      download: (item) => this.downloadPerturbation(item),
      exportShader: (item) => this.exportDialog.open({ id: item.id, genome: item.genome, name: item.name, text: item.text }),
      loadPerturbation: () => this.perturbationInput.click(),
    });
    this.exportDialog = new ExportDialog({
      shader: (subject, target) => api.shader(exportSource(subject), target, this.modelChoice.serverModelId()),
      makeFile: (subject, format, progress) => this.makeFile(subject, format, progress),
      whyNoFile: (format) => this.whyNoFile(format),
    });
    this.perturbationInput = fileInput('.json,application/json', 'Perturbation file', (file) => void this.loadPerturbation(file));
    this.perturbationInput.id = 'perturbation-file';
    document.body.append(this.perturbationInput);

    this.buttons = {
      save: button('Save…', () => this.run('save'), { attrs: { id: 'save', 'aria-keyshortcuts': 'K' } }),
      export: button('Export…', () => this.run('exportShader'), { attrs: { id: 'export', 'aria-keyshortcuts': 'E' } }),
    };
    this.fillSlots();
    host.breeding.store.subscribe((state, previous) => {
      if (state.picks !== previous.picks || state.shown !== previous.shown || state.busy !== previous.busy) this.refreshButtons();
    });
    this.refreshButtons();

    this.hooks = {
      model: () => {
        const model = this.models.current;
        if (model === null) return null;
        const source = model.source;
        return { kind: source.kind, name: source.name, vertices: model.vertices, id: 'id' in source ? source.id : null };
      },
      setRecording: (options) => (this.recordingOverride = options),
    };
    window.__shapebreederCollection = this.hooks;
  }

  /** True while one of its dialogs is open (the page's shortcuts then rest). */
  get isOpen(): boolean {
    return this.saveDialog.isOpen || this.gallery.isOpen || this.exportDialog.isOpen || this.modelChoice.isOpen;
  }

  /** New evolutions start on the model on show when it is on the server. */
  evolutionParams(): Record<string, unknown> {
    const model = this.modelChoice.serverModelId();
    return model === null ? {} : { model_id: model };
  }

  run(command: CollectionCommand): void {
    switch (command) {
      case 'save':
        return this.openSave();
      case 'exportShader':
        return this.openExport();
      case 'downloadMesh':
        return void this.downloadPickedMesh();
      case 'gallery':
        return this.gallery.open();
      case 'loadPerturbation':
        return this.perturbationInput.click();
      case 'models':
      case 'shareModel':
        return this.modelChoice.openPicker();
      case 'loadModel':
        return this.modelChoice.openFile();
    }
  }

  // --- the panel ---------------------------------------------------------------------

  private fillSlots(): void {
    const slot = (name: string) => document.querySelector<HTMLElement>(`#slots [data-slot="${name}"]`);
    const gallery = button('Gallery', () => this.run('gallery'), {
      attrs: { id: 'gallery', 'aria-keyshortcuts': 'G', title: 'Saved perturbations: search, preview, seed, export (G)' },
    });
    const loadPerturbation = button('Load perturbation…', () => this.run('loadPerturbation'), {
      attrs: { id: 'load-perturbation', 'aria-keyshortcuts': 'L', title: 'Seed the evolution with a perturbation .json file (L)' },
    });
    slot('save')?.replaceChildren(this.buttons.save, this.buttons.export);
    slot('load-model')?.replaceChildren(this.modelChoice.line, ...this.modelChoice.buttons);
    loadPerturbation.classList.add('quiet', 'wide');
    gallery.classList.add('wide');
    slot('gallery')?.replaceChildren(gallery, loadPerturbation);
    document.getElementById('slots')?.classList.add('collection-slots');
  }

  private refreshButtons(): void {
    const why = this.whyNoPick();
    const busy = this.host.breeding.state.busy !== null;
    // Without one pick they look unavailable but still answer a click or a tap with
    // why (openSave, openExport): a disabled button says it only in a tooltip, which
    // a touch screen never shows (found from outside).
    for (const [control, title] of [
      [this.buttons.save, 'Save the picked shape to the public gallery (K)'],
      [this.buttons.export, 'Its shader (three.js, GLSL, Godot, Unity, Unreal), its mesh, one loop as animated GLB or video, and files to 3D print (E; X downloads the GLB)'],
    ] as const) {
      control.disabled = busy;
      control.setAttribute('aria-disabled', String(why !== null));
      control.title = why ?? title;
    }
  }

  // --- save and export -------------------------------------------------------------

  /** The one picked individual, or null. */
  private picked(): Individual | null {
    const { picks, shown } = this.host.breeding.state;
    if (picks.length !== 1) return null;
    return shown.find((individual) => String(individual.id) === picks[0]) ?? null;
  }

  private whyNoPick(): string | null {
    const { evolution, picks } = this.host.breeding.state;
    if (evolution === null) return 'Start an evolution first.';
    if (picks.length === 0) return 'Pick the shape first: click it or press its number (1–9).';
    if (picks.length > 1) return `${picks.length} shapes are picked: pick just one to save or export it.`;
    return null;
  }

  private openSave(after?: (saved: Perturbation) => void): void {
    const individual = this.picked();
    const model = this.models.current;
    if (individual === null || model === null) {
      this.host.status.info(this.whyNoPick() ?? 'Nothing to save yet.', { fadeAfterMs: NOTICE_MS });
      return;
    }
    this.host.grid.uniforms.sbTime.value = this.host.time();
    const thumbnail = this.offscreen.snapshot(model.geometry, individual.glsl, this.host.grid.rig.master, THUMBNAIL_SIZE);
    // Its program and target are not needed again: keep the renderer's programs to the nine.
    this.offscreen.dispose();
    this.host.redraw();
    const parentId = this.ownership.seedOf(individual.genome);
    const parent = parentId === null ? null : { id: parentId, name: this.perturbationNames.get(parentId) ?? null };
    const modelId = this.modelChoice.serverModelId();
    const listedOn = this.modelChoice.modelName(modelId);
    const modelName = model.source.kind === 'server' ? model.source.name : `${model.source.name} (the gallery lists it on ${listedOn}, the evolution’s model)`;
    this.saveDialog.open({ individual, thumbnail, modelName, parent }, async (name, note) => {
      const body = { name, note, genome: individual.genome, model_id: modelId, parent_id: parentId, thumbnail };
      let saved;
      try {
        saved = await this.host.api.savePerturbation(body);
      } catch (error) {
        // The parent may have been deleted since it was seeded: save without the lineage.
        if (!(error instanceof ApiError && error.status === 404 && parentId !== null)) return messageOf(error);
        try {
          saved = await this.host.api.savePerturbation({ ...body, parent_id: null });
        } catch (again) {
          return messageOf(again);
        }
      }
      this.ownership.ownPerturbation(saved.id, saved.owner_token);
      this.ownership.noteSaved(individual.genome, saved.id);
      this.perturbationNames.set(saved.id, saved.name);
      this.host.status.info(`Saved “${saved.name}” to the gallery (G shows it).`, { fadeAfterMs: NOTICE_MS });
      after?.(saved);
      return null;
    });
  }

  private openExport(): void {
    const individual = this.picked();
    if (individual === null) {
      this.host.status.info(this.whyNoPick() ?? 'Pick a shape first.', { fadeAfterMs: NOTICE_MS });
      return;
    }
    this.exportDialog.open(this.exportSubject(individual));
  }

  private exportSubject(individual: Individual): ExportSubject {
    const id = this.ownership.savedAs(individual.genome);
    const name = id === null ? 'The picked shape' : (this.perturbationNames.get(id) ?? `Perturbation #${id}`);
    return { id, genome: individual.genome, name, text: individual.text };
  }

  private whyNoFile(format: FileFormat): string | null {
    if (format === 'webm') return typeof VideoEncoder === 'undefined' ? 'This browser cannot encode video (no WebCodecs).' : null;
    if (format === 'gif') return null;
    return this.whyNoMesh();
  }

  private async makeFile(subject: ExportSubject, format: FileFormat, progress: (text: string) => void): Promise<PreparedFile> {
    const stem = fileStem(subject.id === null ? 'perturbation' : (this.perturbationNames.get(subject.id) ?? `perturbation-${subject.id}`));
    if (format === 'webm' || format === 'gif') {
      const blob = await this.recordLoop(format, progress);
      const view = this.host.grid.soloCell === null ? 'grid' : 'solo';
      return { blob, filename: `${stem}-${view}-loop.${format}`, notes: [`one loop (20 s), ${view}`], warning: null };
    }
    const source = this.models.current?.source;
    const why = this.whyNoMesh();
    if (why !== null || source?.kind !== 'server') throw new Error(why ?? 'No server model is on show.');
    const t = Math.round(this.host.time() * 1000) / 1000;
    progress(format === 'glb-animation' ? 'Baking one loop…' : 'Baking…');
    const { blob, facts } = await this.host.api.bakeFile(exportSource(subject), { model: source.id, t, amplitude: this.host.amplitude(), format });
    const model = fileStem(source.id);
    if (format === 'glb-animation') {
      const targets = facts['targets'] ?? '?';
      const notes = [`one loop, ${facts['frames'] ?? '?'} frames in ${targets} morph target${targets === '1' ? '' : 's'}`];
      return { blob, filename: `${stem}-${model}-loop.glb`, notes, warning: null };
    }
    const notes: string[] = [`t = ${t}`];
    let warning: string | null = null;
    if (format === 'stl' || format === '3mf') {
      notes.push('millimetres, Z up');
      const folded = Number(facts['folded-faces'] ?? '0');
      const problems: string[] = [];
      if (folded > 0) {
        problems.push(`${folded.toLocaleString()} ${folded === 1 ? 'face folds' : 'faces fold'} through the surface at this time (turned against the rest pose): the print may fail or come out wrong. Try another time or a smaller amplitude.`);
      }
      if (facts['watertight'] === 'false') problems.push('The model is not closed (it has holes): a slicer has to repair it first.');
      warning = problems.length > 0 ? problems.join(' ') : null;
      if (folded === 0) notes.push('no folded faces');
    }
    return { blob, filename: `${stem}-${model}-t${t}.${format}`, notes, warning };
  }

  /** One loop of the grid (or the solo cell) drawn at fixed times, then the clock's time again. */
  private async recordLoop(format: 'webm' | 'gif', progress: (text: string) => void): Promise<Blob> {
    const { grid } = this.host;
    const source = {
      canvas: grid.canvas,
      render: (t: number) => {
        grid.uniforms.sbTime.value = t;
        grid.render();
      },
    };
    // The encoders load only when a loop is recorded (they are not needed to breed).
    const { GIF_DEFAULTS, WEBM_DEFAULTS, recordGif, recordWebm } = await import('../rendering/loopRecorder');
    const options = { ...(format === 'webm' ? WEBM_DEFAULTS : GIF_DEFAULTS), ...this.recordingOverride,
      progress: (done: number, total: number) => progress(`Recording frame ${done} of ${total}…`) }; // prettier-ignore
    try {
      return await (format === 'webm' ? recordWebm(source, options) : recordGif(source, options));
    } finally {
      grid.uniforms.sbTime.value = this.host.time();
      this.host.redraw();
    }
  }

  private async downloadPickedMesh(): Promise<void> {
    const individual = this.picked();
    if (individual === null) return this.openExport();
    const subject = this.exportSubject(individual);
    if (this.whyNoMesh() !== null) return this.exportDialog.open(subject);
    this.host.status.info('Baking the mesh…');
    const problem = await this.downloadMesh(subject.id === null ? { genome: subject.genome } : subject.id, 'glb');
    if (problem === null) this.host.status.info('Downloaded the mesh (GLB).', { fadeAfterMs: NOTICE_MS });
    else this.host.status.error(problem);
  }

  private whyNoMesh(): string | null {
    const source = this.models.current?.source;
    if (source === undefined) return 'No model is on show.';
    if (source.kind !== 'server') {
      return 'The server bakes meshes onto its own models: share this model first (Models → Share model), or pick a server model.';
    }
    return null;
  }

  /** A saved perturbation (by id) or an unsaved genome, baked now and downloaded. */
  private async downloadMesh(what: number | { genome: Genome }, format: 'glb' | 'obj'): Promise<string | null> {
    const why = this.whyNoMesh();
    const source = this.models.current?.source;
    if (why !== null || source?.kind !== 'server') return why;
    const t = Math.round(this.host.time() * 1000) / 1000;
    const name = typeof what === 'number' ? (this.perturbationNames.get(what) ?? `perturbation-${what}`) : 'perturbation';
    try {
      const options = { model: source.id, t, amplitude: this.host.amplitude(), format };
      const { blob } = await this.host.api.bakeFile(typeof what === 'number' ? { id: what } : what, options);
      download(blob, `${fileStem(name)}-${fileStem(source.id)}-t${t}.${format}`);
      return null;
    } catch (error) {
      return `The mesh could not be baked: ${messageOf(error)}`;
    }
  }

  // --- the gallery's actions --------------------------------------------------------

  private glslOf(item: Perturbation): Promise<string> {
    let glsl = this.glslCache.get(item.id);
    if (glsl === undefined) {
      // The server's text reads back as exactly the genome (constants in repr form).
      glsl = this.host.api.parseExpression(item.text, item.genome.mode).then((expression) => expression.glsl);
      glsl.catch(() => this.glslCache.delete(item.id));
      this.glslCache.set(item.id, glsl);
    }
    return glsl;
  }

  /** A camera where the grid's is, looking at the model's centre. */
  private previewPose(): PerspectiveCamera {
    const rig = this.host.grid.rig;
    const camera = new PerspectiveCamera();
    camera.position.copy(rig.master.position).sub(rig.controls.target);
    camera.lookAt(0, 0, 0);
    return camera;
  }

  private async seed(item: Perturbation): Promise<string | null> {
    const evolution = this.host.breeding.state.evolution;
    if (evolution === null) return this.startFrom(item);
    const problem = await this.adopt(() => this.host.api.seed(evolution.id, { perturbation_id: item.id }));
    if (problem !== null) {
      return /cannot join/.test(problem) ? `${problem}. “Start from this” starts a ${item.genome.mode} evolution with it.` : problem;
    }
    this.seeded(item.genome, item.id, `“${item.name}”`);
    return null;
  }

  private async startFrom(item: Perturbation): Promise<string | null> {
    const params = this.modelChoice.newParams(item.genome.mode);
    const problem = await this.adopt(() => this.host.api.createEvolution(params, { seed_perturbation_id: item.id }));
    if (problem !== null) return problem;
    this.seeded(item.genome, item.id, `A new evolution from “${item.name}”`);
    return null;
  }

  /** After a seed is on show: remember its origin, close the gallery, say which cell. */
  private seeded(genome: Genome, id: number | null, what: string): void {
    if (id !== null) this.ownership.noteSeed(genome, id);
    this.gallery.close();
    const state = this.host.breeding.state;
    const mode = String(state.evolution?.params['mode'] ?? genome.mode);
    const key = genomeKey(genomeAs(genome, mode));
    const cell = state.shown.findIndex((individual) => genomeKey(individual.genome) === key);
    const where = cell < 0 ? 'it is in the population.' : `it is in cell ${cell + 1}.`;
    this.host.status.info(`${what}: ${where}`, { fadeAfterMs: NOTICE_MS });
  }

  /** Breeding.adopt, with its failure returned as text instead of left as the page's notice. */
  private async adopt(change: () => Promise<Evolution>): Promise<string | null> {
    const breeding = this.host.breeding;
    if (await breeding.adopt(change)) return null;
    const problem = breeding.state.notice?.text ?? 'The evolution did not change.';
    breeding.dismissNotice();
    return problem;
  }

  private async removePerturbation(item: Perturbation): Promise<string | null> {
    const token = this.ownership.perturbationToken(item.id);
    if (token === null) return 'Only the browser that saved it can delete it.';
    try {
      await this.host.api.deletePerturbation(item.id, token);
    } catch (error) {
      return messageOf(error);
    }
    this.ownership.forgetPerturbation(item.id);
    this.glslCache.delete(item.id);
    this.host.status.info(`Deleted “${item.name}” from the gallery.`, { fadeAfterMs: NOTICE_MS });
    return null;
  }

  private downloadPerturbation(item: Perturbation): void {
    const file: PerturbationFile = { name: item.name, genome: item.genome, text: item.text };
    download(new Blob([`${JSON.stringify(file, null, 2)}\n`], { type: 'application/json' }), `${fileStem(item.name)}.json`);
  }

  /** A perturbation .json (as Download writes it) into the evolution; the server checks the genome. */
  private async loadPerturbation(file: File): Promise<void> {
    let parsed: PerturbationFile;
    try {
      parsed = perturbationFromJson(await file.text());
    } catch (error) {
      this.host.status.error(`“${file.name}” is not a perturbation file: ${messageOf(error)}`);
      return;
    }
    const genome = parsed.genome;
    const evolution = this.host.breeding.state.evolution;
    const problem = await this.adopt(() =>
      evolution === null
        ? this.host.api.createEvolution(this.modelChoice.newParams(genome.mode), { seed_genome: genome })
        : this.host.api.seed(evolution.id, { genome }),
    );
    if (problem !== null) {
      this.host.status.error(`“${file.name}” was not taken: ${problem}`);
      return;
    }
    this.seeded(genome, null, `Loaded “${parsed.name}”`);
  }


}

/** The perturbation in a .json file's text; throws with what is wrong. */
export function perturbationFromJson(source: string): PerturbationFile {
  let json: unknown;
  try {
    json = JSON.parse(source);
  } catch {
    throw new Error('it is not JSON.');
  }
  if (typeof json !== 'object' || json === null || Array.isArray(json)) throw new Error('expected an object with name and genome.');
  const record = json as Record<string, unknown>;
  const genome = record['genome'];
  if (typeof genome !== 'object' || genome === null || !Array.isArray((genome as Record<string, unknown>)['trees'])) {
    throw new Error('it has no genome ({"mode", "trees"}).');
  }
  const mode = (genome as Record<string, unknown>)['mode'];
  if (typeof mode !== 'string') throw new Error('its genome has no mode.');
  const name = typeof record['name'] === 'string' && record['name'].trim() !== '' ? record['name'] : 'a perturbation';
  const text = typeof record['text'] === 'string' ? record['text'] : '';
  return { name, genome: genome as Genome, text };
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}

/**
 * What the server exports: the genome on show, saved or not. By a saved entry's id it
 * is the same genome, and a 404 once someone deleted the entry (found from outside).
 */
function exportSource(subject: ExportSubject): ExportSource {
  return { genome: subject.genome };
}

/** How far up a saved perturbation's parent_id chain the gallery shows. */
const MAX_ANCESTORS = 6;

/** The perturbations `item` was seeded from, nearest first; stops at a deleted one. */
async function ancestorsOf(item: Perturbation, get: (id: number) => Promise<Perturbation>): Promise<Perturbation[]> {
  const found: Perturbation[] = [];
  let parent = item.parent_id;
  while (parent !== null && found.length < MAX_ANCESTORS && !found.some((p) => p.id === parent)) {
    try {
      const next = await get(parent);
      found.push(next);
      parent = next.parent_id;
    } catch {
      break;
    }
  }
  return found;
}
