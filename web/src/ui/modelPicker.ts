// "Models": pick the model the nine are shown on: the server's samples and shared
// models, the ones built in the page (teapot, torus knot, sphere), or a file; and
// share the model on show to the public list.
import type { ModelSummary } from '../data/api';
import { PROCEDURAL_MODELS } from '../rendering/procedural';
import type { ModelSource } from '../rendering/modelStage';
import { button, el, modal } from './dom';

/** The keys inside Models, for the help overlay. */
export const MODEL_KEYS: Array<[string[], string]> = [
  [['O'], 'Load a model file'],
  [['U'], 'Share the model on show: type its name'],
];

export interface ModelPickerActions {
  list(cursor: string | null): Promise<{ items: ModelSummary[]; next: string | null }>;
  current(): { source: ModelSource; vertices: number } | null;
  /** The file model loaded in this page, if any (it can be picked again). */
  lastFile(): { name: string; vertices: number } | null;
  ownsModel(id: string): boolean;
  /** Each resolves to null when done, else the reason it was not. */
  pickServer(model: ModelSummary): Promise<string | null>;
  pickProcedural(id: string): Promise<string | null>;
  pickLastFile(): Promise<string | null>;
  openFile(): void;
  share(name: string): Promise<string | null>;
  /** Why the model on show cannot be shared, or null. */
  whyNoShare(): string | null;
  deleteModel(model: ModelSummary): Promise<string | null>;
}

export class ModelPicker {
  private readonly dialog: HTMLDialogElement;
  private readonly serverList: HTMLElement;
  private readonly builtInList: HTMLElement;
  private readonly fileList: HTMLElement;
  private readonly more: HTMLButtonElement;
  private readonly shareName: HTMLInputElement;
  private readonly shareButton: HTMLButtonElement;
  private readonly shareNote: HTMLElement;
  private readonly message: HTMLElement;
  private next: string | null = null;
  private busy = false;

  constructor(private readonly actions: ModelPickerActions) {
    const { dialog, body } = modal('models-dialog', 'Models', 'models-dialog');
    this.dialog = dialog;
    this.serverList = el('ul', { className: 'model-list', attrs: { 'aria-label': 'Samples and shared models' } });
    this.builtInList = el('ul', { className: 'model-list', attrs: { 'aria-label': 'Built-in models' } });
    this.fileList = el('ul', { className: 'model-list', attrs: { 'aria-label': 'Loaded from a file' } });
    this.more = button('More models', () => void this.load(this.next), { className: 'quiet' });
    this.more.hidden = true;
    this.shareName = el('input', { attrs: { id: 'share-name', type: 'text', maxlength: 100, required: true, autocomplete: 'off', 'aria-label': 'Name of the shared model' } });
    this.shareButton = button('Share model', () => void this.share(), { attrs: { 'aria-keyshortcuts': 'U', title: 'Add the model on show to the public list (U)' } });
    this.shareNote = el('p', { className: 'hint' });
    this.message = el('p', { className: 'form-error', attrs: { role: 'alert' } });
    this.message.hidden = true;
    body.append(
      el('p', { className: 'hint' }, 'A server model starts a new evolution on it. A built-in or file model keeps the evolution and changes only what the nine are drawn on.'),
      el('h3', {}, 'Samples and shared'),
      this.serverList,
      this.more,
      el('h3', {}, 'Built in'),
      this.builtInList,
      el('h3', {}, 'From a file'),
      this.fileList,
      el('div', { className: 'row' },
        button('Load model file…', () => actions.openFile(), { attrs: { 'aria-keyshortcuts': 'O', title: 'glTF/GLB, OBJ, STL, PLY or three.js JSON (O); or drop a file on the page' } }),
      ),
      el('p', { className: 'hint' }, 'Or drop a .glb, .gltf, .obj, .stl, .ply or three.js .json file anywhere on the page.'),
      el('h3', {}, 'Share the model on show'),
      el('div', { className: 'share-row' }, this.shareName, this.shareButton),
      this.shareNote,
      this.message,
    ); // prettier-ignore
    this.dialog.addEventListener('keydown', (event) => {
      if (event.target instanceof HTMLInputElement || event.ctrlKey || event.metaKey || event.altKey) return;
      const key = event.key.toLowerCase();
      if (key === 'o') actions.openFile();
      else if (key === 'u' && !this.shareName.disabled) this.shareName.focus();
      else return;
      event.preventDefault();
    });
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  open(): void {
    this.message.hidden = true;
    if (!this.dialog.open) this.dialog.showModal();
    this.refreshLocal();
    void this.load(null);
  }

  close(): void {
    this.dialog.close();
  }

  /**
   * Close after a model was chosen: the nine show it now, and Enter is Next again.
   * The dialog gives the focus back to "Models…", where Enter opened it again instead
   * of breeding (found from outside).
   */
  closeChosen(): void {
    this.dialog.close();
    const focused = document.activeElement;
    if (focused instanceof HTMLElement && focused !== document.body && !this.dialog.contains(focused)) focused.blur();
  }

  /** Show the share section for the model on show. */
  private refreshShare(): void {
    const why = this.actions.whyNoShare();
    this.shareButton.disabled = why !== null;
    this.shareName.disabled = why !== null;
    this.shareNote.textContent = why ?? 'Anyone can then pick it here; only this browser can delete it. At most 500,000 vertices and 50 MB.';
    const current = this.actions.current();
    if (current !== null && this.shareName.value === '') this.shareName.value = current.source.name.replace(/\.[A-Za-z0-9]+$/, '');
  }

  private refreshLocal(): void {
    this.builtInList.replaceChildren(
      ...PROCEDURAL_MODELS.map((model) =>
        this.item(model.name, null, this.isCurrent({ kind: 'procedural', id: model.id }), () => this.actions.pickProcedural(model.id)),
      ),
    );
    const file = this.actions.lastFile();
    this.fileList.replaceChildren(
      file === null
        ? el('li', { className: 'hint' }, 'None loaded yet.')
        : this.item(file.name, `${file.vertices.toLocaleString('en')} vertices`, this.isCurrent({ kind: 'file' }), () => this.actions.pickLastFile()),
    );
    this.refreshShare();
  }

  private async load(cursor: string | null): Promise<void> {
    if (cursor === null) this.serverList.replaceChildren(el('li', { className: 'hint' }, 'Loading…'));
    try {
      const page = await this.actions.list(cursor);
      if (cursor === null) this.serverList.replaceChildren();
      this.next = page.next;
      this.more.hidden = page.next === null;
      this.serverList.append(...page.items.map((model) => this.serverItem(model)));
      // Start the keyboard on the model on show.
      if (cursor === null && this.dialog.open) this.dialog.querySelector<HTMLElement>('.model-choice[aria-current="true"]')?.focus();
    } catch (error) {
      this.serverList.replaceChildren(el('li', { className: 'form-error' }, `The models could not be listed: ${messageOf(error)}`));
    }
  }

  private serverItem(model: ModelSummary): HTMLElement {
    const detail = `${model.vertex_count.toLocaleString('en')} vertices${model.sample ? ' · sample' : ''}${this.actions.ownsModel(model.id) ? ' · yours' : ''}`;
    const item = this.item(model.name, detail, this.isCurrent({ kind: 'server', id: model.id }), () => this.actions.pickServer(model));
    if (this.actions.ownsModel(model.id)) {
      item.append(
        button('Delete', () => void this.run(async () => {
          const problem = await this.actions.deleteModel(model);
          if (problem === null) item.remove();
          return problem;
        }), { className: 'quiet danger', attrs: { 'aria-label': `Delete the shared model ${model.name}` } }),
      ); // prettier-ignore
    }
    return item;
  }

  private item(name: string, detail: string | null, current: boolean, pick: () => Promise<string | null>): HTMLElement {
    const choose = el('button', { className: 'model-choice', attrs: { type: 'button', 'aria-current': current ? 'true' : null } },
      el('span', { className: 'model-name' }, name),
      detail === null ? null : el('span', { className: 'model-detail' }, detail),
    ); // prettier-ignore
    choose.addEventListener('click', () => void this.run(async () => {
      const problem = await pick();
      if (problem === null) this.closeChosen();
      return problem;
    })); // prettier-ignore
    return el('li', {}, choose);
  }

  private isCurrent(which: { kind: ModelSource['kind']; id?: string }): boolean {
    const source = this.actions.current()?.source;
    if (source === undefined || source.kind !== which.kind) return false;
    return which.id === undefined || ('id' in source && source.id === which.id);
  }

  private async share(): Promise<void> {
    const name = this.shareName.value.trim();
    if (name === '') {
      this.fail('Give the model a name.');
      this.shareName.focus();
      return;
    }
    await this.run(async () => {
      const problem = await this.actions.share(name);
      if (problem === null) void this.load(null);
      return problem;
    });
    this.refreshShare();
  }

  private async run(action: () => Promise<string | null>): Promise<void> {
    if (this.busy) return;
    this.busy = true;
    this.dialog.setAttribute('aria-busy', 'true');
    this.message.hidden = true;
    try {
      const problem = await action();
      if (problem !== null) this.fail(problem);
    } finally {
      this.busy = false;
      this.dialog.removeAttribute('aria-busy');
    }
  }

  private fail(text: string): void {
    this.message.textContent = text;
    this.message.hidden = false;
  }
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
