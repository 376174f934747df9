// The history strip (index.html's #history): one small picture per generation of
// what was picked there, newest last, a fork where a branch left its parent. A click
// goes back to that generation. Pictures are drawn once each, offscreen (as the
// gallery's thumbnails are), only when their tile scrolls into view, one per task:
// the strip costs the grid no frames, and a run of a thousand generations no more
// than the dozen tiles on screen.
import type { Evolution, Generation, Individual } from '../data/api';
import type { Lineage, Segment } from '../data/lineage';
import { el } from './dom';

export const THUMB_SIZE = 56;
/** Tiles whose picture (and what it says) is kept: a long session's strip holds many more than a screen. */
export const KEPT_PICTURES = 300;
/** Generations asked for ahead of the one being drawn. */
const LOOKAHEAD = 4;

export interface HistoryActions {
  lineage: Lineage;
  /** Draw `individual` alone into `canvas`, framed to where it reaches. */
  draw(canvas: HTMLCanvasElement, individual: Individual): void;
  /** Show generation `number` of evolution `id` (null: its latest). */
  go(id: string, number: number | null): void;
}

interface Tile {
  id: string;
  number: number;
  latest: boolean;
  button: HTMLButtonElement;
}

export class HistoryStrip {
  private readonly list: HTMLOListElement;
  /** Each drawn tile's picture, what it says to a screen reader (the picks' equations), and how many more picks it had. */
  private readonly pictures = new Map<string, { canvas: HTMLCanvasElement; about: string; more: number }>();
  private readonly observer: IntersectionObserver;
  private readonly queue: Tile[] = [];
  private readonly tiles = new Map<Element, Tile>();
  /** A tile was chosen since the strip was last drawn (its focus is to come back). */
  private keyed = false;
  private drawing = false;
  private shownKey = '';
  /** The evolution whose strip is on screen. */
  private renderedId = '';
  private token = 0;

  constructor(
    private readonly root: HTMLElement,
    private readonly actions: HistoryActions,
  ) {
    this.list = el('ol', { className: 'history-list' });
    root.append(this.list);
    root.hidden = true;
    this.observer = new IntersectionObserver((entries) => {
      for (const entry of entries) {
        const tile = this.tiles.get(entry.target);
        if (entry.isIntersecting && tile !== undefined && !tile.latest && !this.pictures.has(keyOf(tile))) this.enqueue(tile);
      }
    }, { root, rootMargin: '0px 200px' });
    // One stop in the tab order; arrows, Home and End move along the strip.
    this.list.addEventListener('keydown', (event) => this.onKey(event));
  }

  /** Show the history leading to `evolution`, with generation `viewing` marked. */
  async show(evolution: Evolution | null, viewing: number): Promise<void> {
    if (evolution === null) {
      this.root.hidden = true;
      return;
    }
    const token = ++this.token;
    const fallback: Segment[] = [{ id: evolution.id, numbers: [evolution.generation] }];
    // Another evolution's strip (after Back, Forward or a branch) stays on screen until this
    // one's lineage answers, a second or more: not to be clicked meanwhile (found from outside).
    if (this.renderedId !== '' && this.renderedId !== evolution.id) this.setStale(true);
    if (this.root.hidden) {
      // Shown at once, with the latest generation alone until the lineage answers:
      // the strip's height is there from the first frame, so the grid above it
      // never shrinks under a person's first look or click.
      this.root.hidden = false;
      this.shownKey = JSON.stringify([fallback, viewing]);
      this.render(fallback, evolution.id, viewing);
    }
    let segments: Segment[];
    try {
      segments = await this.actions.lineage.of(evolution);
    } catch {
      segments = fallback;
    }
    if (token !== this.token) return;
    const key = JSON.stringify([segments, viewing]);
    this.root.hidden = false;
    this.setStale(false);
    if (key === this.shownKey) return;
    this.shownKey = key;
    this.render(segments, evolution.id, viewing);
  }

  private setStale(stale: boolean): void {
    this.list.inert = stale;
    this.list.classList.toggle('stale', stale);
  }

  private render(segments: Segment[], currentId: string, viewing: number): void {
    this.renderedId = currentId;
    this.observer.disconnect();
    this.tiles.clear();
    this.queue.length = 0;
    const items: HTMLElement[] = [];
    let current: HTMLButtonElement | null = null;
    segments.forEach((segment, s) => {
      if (s > 0) items.push(this.fork(segments[s - 1] as Segment, segment));
      const last = segment.numbers[segment.numbers.length - 1];
      for (const number of segment.numbers) {
        const latest = segment.id === currentId && number === last;
        const here = segment.id === currentId && number === viewing;
        const tile = this.tile(segment.id, number, latest, here);
        if (here) current = tile.button;
        items.push(el('li', {}, tile.button));
      }
    });
    // A tile chosen from the keyboard is replaced here: keep the focus in the strip,
    // on the tile now on show, or the next Tab starts again from the top of the page.
    const hadFocus = this.list.contains(document.activeElement) || (document.activeElement === document.body && this.keyed);
    this.keyed = false;
    this.list.replaceChildren(...items);
    for (const tile of this.tiles.values()) this.observer.observe(tile.button);
    const focus = current ?? this.list.querySelector('button:last-of-type');
    if (focus instanceof HTMLButtonElement) {
      focus.tabIndex = 0;
      if (hadFocus) focus.focus({ preventScroll: true });
      // The newest is last: at the latest, the strip shows its end.
      if (focus.classList.contains('latest')) this.root.scrollLeft = this.root.scrollWidth;
      else focus.scrollIntoView({ block: 'nearest', inline: 'nearest' });
    }
  }

  private tile(id: string, number: number, latest: boolean, here: boolean): Tile {
    // The name comes from the content (what is seen, and more for screen readers).
    const button = el('button', {
      className: `history-tile${here ? ' current' : ''}${latest ? ' latest' : ''}`,
      attrs: { type: 'button', tabindex: -1, 'aria-current': here ? 'step' : null, 'data-generation': number, 'data-evolution': id },
    });
    const tile: Tile = { id, number, latest, button };
    const picture = this.pictures.get(keyOf(tile));
    button.append(picture?.canvas ?? el('span', { className: 'history-blank' }, latest ? 'now' : ''));
    button.append(el('span', { className: 'visually-hidden' }, ' Generation '), el('span', { className: 'history-number' }, String(number)));
    button.append(el('span', { className: 'history-about visually-hidden' }, latest ? ', the latest' : picture?.about ?? ''));
    if (picture !== undefined && picture.more > 0) button.append(moreBadge(picture.more));
    button.title = latest ? `Generation ${number}: the latest` : `Generation ${number}: go back here`;
    button.addEventListener('click', () => {
      this.keyed = true;
      this.actions.go(id, latest ? null : number);
    });
    this.tiles.set(button, tile);
    return tile;
  }

  private fork(parent: Segment, branch: Segment): HTMLElement {
    const at = branch.numbers[0] ?? 0;
    const button = el('button', {
      className: 'history-fork',
      attrs: { type: 'button', tabindex: -1, 'aria-label': `Branch: this evolution went on from generation ${at} of another; open that one` },
    }, forkIcon()); // prettier-ignore
    button.title = `A branch from generation ${at}: open the evolution it left`;
    button.addEventListener('click', () => this.actions.go(parent.id, null));
    return el('li', { className: 'history-fork-item' }, button);
  }

  private enqueue(tile: Tile): void {
    if (!this.queue.includes(tile)) this.queue.push(tile);
    if (!this.drawing) void this.drain();
  }

  /** Draw queued pictures one per task, newest first (the ones a person looks at). */
  private async drain(): Promise<void> {
    this.drawing = true;
    try {
      while (this.queue.length > 0) {
        const tile = this.queue.pop() as Tile;
        if (this.pictures.has(keyOf(tile))) continue;
        // The next few are asked for now, so that their answers arrive while this one is drawn
        // (one after another, each waited for behind the grid's frames, they took seconds).
        for (const next of this.queue.slice(-LOOKAHEAD)) void this.actions.lineage.generation(next.id, next.number).catch(() => undefined);
        let generation: Generation;
        try {
          generation = await this.actions.lineage.generation(tile.id, tile.number);
        } catch {
          continue;
        }
        const picks = generation.shown.filter((individual) => generation.picks.includes(String(individual.id)));
        const first = picks[0];
        if (first === undefined) continue;
        const canvas = el('canvas', { className: 'history-picture', attrs: { width: THUMB_SIZE, height: THUMB_SIZE, 'aria-hidden': 'true' } });
        this.actions.draw(canvas, first);
        const about = `: picked ${picks.map((p) => p.text).join('; ')}`;
        const more = picks.length - 1;
        this.pictures.set(keyOf(tile), { canvas, about, more });
        // The oldest drawn goes first past the limit (drawn again if its tile comes back into view).
        if (this.pictures.size > KEPT_PICTURES) this.pictures.delete(this.pictures.keys().next().value as string);
        tile.button.querySelector('.history-blank')?.replaceWith(canvas);
        if (more > 0) tile.button.append(moreBadge(more));
        const aboutNode = tile.button.querySelector('.history-about');
        if (aboutNode !== null) aboutNode.textContent = about;
        await new Promise((resolve) => setTimeout(resolve, 0));
      }
    } finally {
      this.drawing = false;
    }
  }

  private onKey(event: KeyboardEvent): void {
    const buttons = [...this.list.querySelectorAll('button')];
    const index = buttons.indexOf(document.activeElement as HTMLButtonElement);
    if (index < 0) return;
    const to = { ArrowLeft: index - 1, ArrowRight: index + 1, Home: 0, End: buttons.length - 1 }[event.key];
    if (to === undefined) return;
    event.preventDefault();
    event.stopPropagation();
    const target = buttons[Math.max(0, Math.min(buttons.length - 1, to))];
    if (target === undefined) return;
    for (const button of buttons) button.tabIndex = -1;
    target.tabIndex = 0;
    target.focus();
  }
}

/** A branch leaving a line, drawn (no font here has U+2442 ⑂). */
function forkIcon(): SVGSVGElement {
  const svg = document.createElementNS('http://www.w3.org/2000/svg', 'svg');
  svg.setAttribute('viewBox', '0 0 16 24');
  svg.setAttribute('width', '16');
  svg.setAttribute('height', '24');
  svg.setAttribute('aria-hidden', 'true');
  const path = document.createElementNS('http://www.w3.org/2000/svg', 'path');
  path.setAttribute('d', 'M3 22V2M3 14c0-5 10-4 10-10M13 4l-3 1M13 4l1 3');
  path.setAttribute('fill', 'none');
  path.setAttribute('stroke', 'currentColor');
  path.setAttribute('stroke-width', '2');
  path.setAttribute('stroke-linecap', 'round');
  svg.append(path);
  return svg;
}

function keyOf(tile: { id: string; number: number }): string {
  return `${tile.id}:${tile.number}`;
}

/** "+2": the picks past the one pictured (the equations are in the tile's name). */
function moreBadge(more: number): HTMLElement {
  return el('span', { className: 'history-more', attrs: { 'aria-hidden': 'true' } }, `+${more}`);
}
