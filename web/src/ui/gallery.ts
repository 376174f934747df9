// "Gallery": the public perturbations as still thumbnails with their name, equation
// and model; search (debounced) and newest/oldest, more on scrolling or "Load more".
// An item opens a large live preview on the model on show, with what can be done
// with it: seed the running evolution, start from it, download it, export its
// shader or a baked mesh, and delete it (only where this browser saved it).
import { PerspectiveCamera } from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import type { GalleryQuery, Perturbation, PerturbationPage } from '../data/api';
import { FIELD_OF_VIEW, FRAMED_RADIUS, framingDistance } from '../rendering/cameras';
import { button, el, modal } from './dom';
import { bindHoverLoop } from './hoverLoop';

export const SEARCH_DEBOUNCE_MS = 300;

/** The keys inside the gallery, for the help overlay. */
export const GALLERY_KEYS: Array<[string[], string]> = [
  [['/'], 'Search names and equations'],
  [['S'], 'Seed the evolution with the item on show'],
  [['T'], 'Start a new evolution from it'],
  [['D'], 'Download it as .json'],
  [['E'], 'Export its shader'],
  [['X'], 'Download its mesh, baked now, as GLB'],
  [['Delete'], 'Delete it (yours only; press twice)'],
  [['Backspace'], 'Back to all of them'],
  [['Esc'], 'Close the gallery'],
];
const PAGE_SIZE = 24;
const PREVIEW_SIZE = 420;
const CONFIRM_MS = 4000;

export interface GalleryActions {
  list(query: GalleryQuery): Promise<PerturbationPage>;
  /** True when this browser holds the item's owner token. */
  owns(item: Perturbation): boolean;
  modelName(id: string | null): string;
  /** What the item was seeded from, nearest first (its parent_id chain). */
  ancestors(item: Perturbation): Promise<Perturbation[]>;
  /** The GLSL declarations of the item's genome (the grid's kind). */
  glslOf(item: Perturbation): Promise<string>;
  /** Draw the item on the model on show into `canvas`, seen from `pose`, at time t (default: the clock's). */
  draw(canvas: HTMLCanvasElement, glsl: string, pose: PerspectiveCamera, t?: number): void;
  /** The animation's time now (changes while it plays). */
  time(): number;
  /** A camera posed as the grid's view. */
  pose(): PerspectiveCamera;
  /** The preview is gone: free what draw() held. */
  release(): void;
  /** Each resolves to null when done, else the reason it was not. */
  seed(item: Perturbation): Promise<string | null>;
  startFrom(item: Perturbation): Promise<string | null>;
  remove(item: Perturbation): Promise<string | null>;
  downloadMesh(item: Perturbation, format: 'glb' | 'obj'): Promise<string | null>;
  /** Why a mesh cannot be baked now (e.g. a local model on show), or null. */
  whyNoMesh(): string | null;
  download(item: Perturbation): void;
  exportShader(item: Perturbation): void;
  loadPerturbation(): void;
}

export class Gallery {
  private readonly dialog: HTMLDialogElement;
  private readonly search: HTMLInputElement;
  private readonly sort: HTMLSelectElement;
  private readonly listView: HTMLElement;
  private readonly list: HTMLElement;
  private readonly count: HTMLElement;
  private readonly more: HTMLButtonElement;
  private readonly empty: HTMLElement;
  private readonly detailView: HTMLElement;
  private readonly observer: IntersectionObserver | null;
  private items: Perturbation[] = [];
  private next: string | null = null;
  private loading = false;
  /** Bumped by every new search, so a late answer to an old one is dropped. */
  private generation = 0;
  private debounce: number | undefined;
  private detail: Detail | null = null;

  constructor(private readonly actions: GalleryActions) {
    const { dialog, header, body } = modal('gallery-dialog', 'Gallery', 'gallery-dialog');
    this.dialog = dialog;
    this.search = el('input', {
      attrs: { type: 'search', id: 'gallery-search', placeholder: 'Search names and equations', 'aria-label': 'Search the gallery by name or equation', autocomplete: 'off', maxlength: 100, 'aria-keyshortcuts': '/' },
    });
    this.sort = el('select', { attrs: { id: 'gallery-sort', 'aria-label': 'Order' } },
      el('option', { attrs: { value: 'newest' } }, 'Newest first'),
      el('option', { attrs: { value: 'oldest' } }, 'Oldest first'),
    ); // prettier-ignore
    const load = button('Load perturbation…', () => actions.loadPerturbation(), {
      attrs: { title: 'Seed the evolution with a perturbation downloaded as .json (L)', 'aria-keyshortcuts': 'L' },
    });
    header.insertBefore(el('div', { className: 'gallery-tools' }, this.search, this.sort, load), header.lastElementChild);

    this.list = el('ul', { className: 'gallery-list', attrs: { 'aria-label': 'Saved perturbations' } });
    this.count = el('p', { className: 'hint gallery-count', attrs: { 'aria-live': 'polite' } });
    this.empty = el('p', { className: 'gallery-empty' });
    this.empty.hidden = true;
    this.more = button('Load more', () => void this.loadMore(), { className: 'gallery-more' });
    this.more.hidden = true;
    this.listView = el('div', { className: 'gallery-list-view' }, this.count, this.list, this.empty, this.more);
    this.detailView = el('div', { className: 'gallery-detail-view' });
    this.detailView.hidden = true;
    body.append(this.listView, this.detailView);

    this.search.addEventListener('input', () => {
      window.clearTimeout(this.debounce);
      this.debounce = window.setTimeout(() => void this.reload(), SEARCH_DEBOUNCE_MS);
    });
    this.search.addEventListener('keydown', (event) => {
      if (event.key !== 'Enter') return;
      window.clearTimeout(this.debounce);
      void this.reload();
    });
    this.sort.addEventListener('change', () => void this.reload());
    dialog.addEventListener('keydown', (event) => {
      if (event.key === '/' && document.activeElement !== this.search && !(event.target instanceof HTMLTextAreaElement)) {
        event.preventDefault();
        this.showList();
        this.search.focus();
      }
    });
    dialog.addEventListener('close', () => this.closeDetail());
    // Scrolling to the end loads the next page, like pressing "Load more".
    this.observer =
      typeof IntersectionObserver === 'undefined'
        ? null
        : new IntersectionObserver((entries) => {
            if (entries.some((entry) => entry.isIntersecting) && !this.loading && this.next !== null) void this.loadMore();
          }, { root: body });
    this.observer?.observe(this.more);
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  /** Open on the list, fetched afresh (newest saves show at once). */
  open(): void {
    if (!this.dialog.open) this.dialog.showModal();
    this.showList();
    void this.reload();
    this.search.focus();
  }

  close(): void {
    this.dialog.close();
  }

  /** Open straight on `item`'s page. */
  openItem(item: Perturbation): void {
    if (!this.dialog.open) this.dialog.showModal();
    this.showDetail(item);
  }

  private async reload(): Promise<void> {
    this.generation++;
    this.items = [];
    this.next = null;
    this.list.replaceChildren();
    await this.fetchPage(null);
  }

  private async loadMore(): Promise<void> {
    if (this.next === null || this.loading) return;
    await this.fetchPage(this.next);
  }

  private async fetchPage(cursor: string | null): Promise<void> {
    const generation = this.generation;
    this.loading = true;
    this.more.disabled = true;
    this.more.textContent = 'Loading…';
    if (cursor === null) this.count.textContent = 'Loading…';
    try {
      const q = this.search.value.trim();
      const page = await this.actions.list({ q, sort: this.sort.value as 'newest' | 'oldest', limit: PAGE_SIZE, cursor });
      if (generation !== this.generation) return;
      this.items.push(...page.items);
      this.next = page.next;
      this.list.append(...page.items.map((item) => this.card(item)));
      const total = `${page.total.toLocaleString('en')}${page.total_is_exact === false ? '+' : ''}`;
      this.count.textContent = q === '' ? `${total} saved` : `${total} matching “${q}”`;
      this.empty.hidden = this.items.length > 0;
      this.empty.textContent = q === '' ? 'Nothing saved yet. Pick a shape you like and press Save.' : 'Nothing matches. Try part of a name or an equation, e.g. sin.';
    } catch (error) {
      if (generation !== this.generation) return;
      this.count.textContent = `The gallery could not be loaded: ${messageOf(error)}`;
    } finally {
      if (generation === this.generation) {
        this.loading = false;
        this.more.disabled = false;
        this.more.textContent = 'Load more';
        this.more.hidden = this.next === null;
      }
    }
  }

  private card(item: Perturbation): HTMLElement {
    const picture =
      item.thumbnail_url === null
        ? el('div', { className: 'gallery-thumb none', attrs: { 'aria-hidden': 'true' } }, 'No picture')
        : el('img', { className: 'gallery-thumb', attrs: { src: item.thumbnail_url, alt: '', loading: 'lazy', width: 256, height: 256 } });
    const name = el('span', { className: 'gallery-name' }, item.name);
    const equation = el('code', { className: 'gallery-equation' }, item.text);
    const meta = el('span', { className: 'gallery-meta' }, this.actions.modelName(item.model_id));
    if (this.actions.owns(item)) meta.append(' · ', el('span', { className: 'gallery-yours' }, 'yours'));
    const lineage = item.parent_id === null ? null : this.lineage(item);
    const open = el('button', { className: 'gallery-card', attrs: { type: 'button', 'data-id': item.id } },
      picture, name, equation, meta, lineage,
    ); // prettier-ignore
    open.title = item.text;
    open.addEventListener('click', () => this.showDetail(item));
    bindHoverLoop(open, picture, {
      glsl: () => this.actions.glslOf(item),
      draw: (canvas, glsl, t) => this.actions.draw(canvas, glsl, this.actions.pose(), t),
    });
    return el('li', {}, open);
  }

  /** The item's ancestors as small pictures, oldest first, as the history strip shows picks. */
  private lineage(item: Perturbation): HTMLElement {
    const root = el('span', { className: 'gallery-lineage' }, 'Seeded from…');
    void this.actions.ancestors(item).then((ancestors) => {
      if (ancestors.length === 0) return root.replaceChildren(`Seeded from #${item.parent_id}`);
      const steps = [...ancestors].reverse().map((ancestor) =>
        ancestor.thumbnail_url === null
          ? el('span', { className: 'gallery-lineage-step none', attrs: { title: `#${ancestor.id} ${ancestor.name}` } }, `#${ancestor.id}`)
          : el('img', { className: 'gallery-lineage-step', attrs: { src: ancestor.thumbnail_url, alt: `#${ancestor.id} ${ancestor.name}`, title: `#${ancestor.id} ${ancestor.name}`, width: 28, height: 28, loading: 'lazy' } }),
      ); // prettier-ignore
      root.replaceChildren(el('span', { className: 'visually-hidden' }, 'Seeded from: '), ...steps.flatMap((step) => [step, el('span', { attrs: { 'aria-hidden': 'true' } }, '›')]).slice(0, -1));
      root.setAttribute('title', `Seeded from ${ancestors.map((a) => `#${a.id} ${a.name}`).join(', seeded from ')}`);
    });
    return root;
  }

  private showList(): void {
    this.closeDetail();
    this.detailView.hidden = true;
    this.listView.hidden = false;
  }

  private showDetail(item: Perturbation): void {
    this.closeDetail();
    this.listView.hidden = true;
    this.detailView.hidden = false;
    this.detail = new Detail(item, this.actions, {
      back: () => {
        const id = item.id;
        this.showList();
        (this.list.querySelector(`[data-id="${id}"]`) as HTMLElement | null)?.focus();
      },
      removed: () => {
        this.items = this.items.filter((i) => i.id !== item.id);
        this.list.querySelector(`[data-id="${item.id}"]`)?.parentElement?.remove();
        this.showList();
      },
      close: () => this.close(),
    });
    this.detailView.replaceChildren(this.detail.root);
    this.detail.focus();
  }

  private closeDetail(): void {
    this.detail?.dispose();
    this.detail = null;
  }
}

/** One item's page: the live preview and its actions. */
class Detail {
  readonly root: HTMLElement;
  private readonly canvas: HTMLCanvasElement;
  private readonly camera: PerspectiveCamera;
  private readonly controls: OrbitControls;
  private readonly message: HTMLElement;
  private readonly backButton: HTMLButtonElement;
  private glsl: string | null = null;
  private frame = 0;
  private drawnTime = NaN;
  private dirty = true;
  private disposed = false;
  private busy = false;

  constructor(
    private readonly item: Perturbation,
    private readonly actions: GalleryActions,
    private readonly nav: { back(): void; removed(): void; close(): void },
  ) {
    this.canvas = el('canvas', { className: 'gallery-preview', attrs: { width: PREVIEW_SIZE, height: PREVIEW_SIZE, 'aria-label': `Live preview of ${item.name} on the model on show; drag to turn it` } });
    this.camera = actions.pose();
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.enableDamping = false;
    const distance = framingDistance(FRAMED_RADIUS, FIELD_OF_VIEW);
    this.controls.minDistance = distance * 0.25;
    this.controls.maxDistance = distance * 4;
    this.controls.addEventListener('change', () => (this.dirty = true));

    this.message = el('p', { className: 'gallery-message', attrs: { role: 'status' } });
    this.message.hidden = true;
    this.backButton = button('← All perturbations', () => nav.back(), { className: 'quiet gallery-back' });
    const owned = actions.owns(item);
    const whyNoMesh = actions.whyNoMesh();
    const mesh = (format: 'glb' | 'obj') =>
      button(`Mesh .${format}`, () => void this.act(() => actions.downloadMesh(item, format), 'Downloading…'), {
        attrs: { title: whyNoMesh ?? `The perturbation baked at the current time onto the model on show, as ${format.toUpperCase()}${format === 'glb' ? ' (X)' : ''}`, disabled: whyNoMesh !== null, 'aria-keyshortcuts': format === 'glb' ? 'X' : null },
      });
    const remove = owned ? this.deleteButton() : null;
    const info = el('div', { className: 'gallery-info' },
      el('h3', { className: 'gallery-title' }, item.name),
      item.note === '' ? null : el('p', { className: 'gallery-note' }, item.note),
      el('code', { className: 'equation gallery-full-equation' }, item.text),
      el('dl', { className: 'gallery-facts' },
        el('dt', {}, 'Model'), el('dd', {}, actions.modelName(item.model_id)),
        el('dt', {}, 'Mode'), el('dd', {}, item.genome.mode),
        el('dt', {}, 'Saved'), el('dd', {}, new Date(item.created_at).toLocaleString()),
        item.parent_id === null ? null : el('dt', {}, 'Seeded from'),
        item.parent_id === null ? null : el('dd', {}, `#${item.parent_id}`),
        el('dt', {}, 'Number'), el('dd', {}, `#${item.id}`),
      ),
      el('div', { className: 'gallery-actions' },
        button('Seed evolution', () => void this.act(() => actions.seed(item), 'Seeding…'), {
          className: 'primary', attrs: { title: 'Put it into the running evolution: it shows among the nine (S)', 'aria-keyshortcuts': 'S' },
        }),
        button('Start from this', () => void this.act(() => actions.startFrom(item), 'Starting…'), {
          attrs: { title: 'A new evolution, seeded with it (T)', 'aria-keyshortcuts': 'T' },
        }),
        button('Download', () => actions.download(item), {
          attrs: { title: 'Save its genome as a .json file; Load perturbation takes it back (D)', 'aria-keyshortcuts': 'D' },
        }),
        button('Export shader…', () => actions.exportShader(item), { attrs: { title: 'Shader code, animated GLB, video and print files (E)', 'aria-keyshortcuts': 'E' } }),
        mesh('glb'),
        mesh('obj'),
        remove,
      ),
      whyNoMesh === null ? null : el('p', { className: 'hint' }, whyNoMesh),
      this.message,
    ); // prettier-ignore
    this.root = el('article', { className: 'gallery-detail', attrs: { 'aria-label': item.name } },
      el('div', { className: 'gallery-detail-head' }, this.backButton),
      el('div', { className: 'gallery-detail-body' }, el('div', { className: 'gallery-stage' }, this.canvas), info),
    ); // prettier-ignore
    this.dialogKeys();
    void this.start();
  }

  focus(): void {
    this.backButton.focus();
  }

  dispose(): void {
    this.disposed = true;
    cancelAnimationFrame(this.frame);
    this.controls.dispose();
    this.actions.release();
  }

  /** The item's keys (listed in the help as GALLERY_KEYS). */
  private dialogKeys(): void {
    this.root.addEventListener('keydown', (event) => {
      if (event.target instanceof HTMLInputElement || event.ctrlKey || event.metaKey || event.altKey) return;
      const key = event.key.length === 1 ? event.key.toLowerCase() : event.key;
      const action: Record<string, () => void> = {
        Backspace: () => this.nav.back(),
        s: () => void this.act(() => this.actions.seed(this.item), 'Seeding…'),
        t: () => void this.act(() => this.actions.startFrom(this.item), 'Starting…'),
        d: () => this.actions.download(this.item),
        e: () => this.actions.exportShader(this.item),
        x: () => {
          if (this.actions.whyNoMesh() === null) void this.act(() => this.actions.downloadMesh(this.item, 'glb'), 'Downloading…');
        },
        Delete: () => this.root.querySelector<HTMLButtonElement>('.gallery-actions .danger')?.click(),
      };
      const run = action[key];
      if (run === undefined || this.busy) return;
      event.preventDefault();
      run();
    });
  }

  private async start(): Promise<void> {
    try {
      this.glsl = await this.actions.glslOf(this.item);
    } catch (error) {
      this.say(`The preview could not be made: ${messageOf(error)}`);
      return;
    }
    const loop = () => {
      if (this.disposed) return;
      const time = this.actions.time();
      if (this.dirty || time !== this.drawnTime) {
        this.actions.draw(this.canvas, this.glsl as string, this.camera);
        this.drawnTime = time;
        this.dirty = false;
        this.canvas.dataset['drawn'] = 'true';
      }
      this.frame = requestAnimationFrame(loop);
    };
    loop();
  }

  private deleteButton(): HTMLButtonElement {
    let armed = 0;
    const remove = button('Delete', () => {
      if (armed === 0) {
        remove.textContent = 'Really delete?';
        remove.classList.add('armed');
        armed = window.setTimeout(() => {
          armed = 0;
          remove.textContent = 'Delete';
          remove.classList.remove('armed');
        }, CONFIRM_MS);
        return;
      }
      window.clearTimeout(armed);
      void this.act(() => this.actions.remove(this.item), 'Deleting…').then((done) => done && this.nav.removed());
    }, { className: 'danger', attrs: { title: 'Delete it from the public gallery; you saved it in this browser (Delete, twice)', 'aria-keyshortcuts': 'Delete' } });
    return remove;
  }

  /** Run an action, showing `busy` meanwhile and the reason when it fails; true when done. */
  private async act(action: () => Promise<string | null>, busy: string): Promise<boolean> {
    if (this.busy) return false;
    this.busy = true;
    const buttons = [...this.root.querySelectorAll<HTMLButtonElement>('.gallery-actions button')];
    const enabled = buttons.filter((b) => !b.disabled);
    for (const b of enabled) b.disabled = true;
    this.say(busy, false);
    try {
      const problem = await action();
      if (problem !== null) this.say(problem);
      else this.message.hidden = true;
      return problem === null;
    } finally {
      this.busy = false;
      for (const b of enabled) b.disabled = false;
    }
  }

  private say(text: string, isError = true): void {
    this.message.textContent = text;
    this.message.classList.toggle('error', isError);
    this.message.hidden = false;
  }
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
