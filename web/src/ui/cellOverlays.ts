// The DOM over each cell: its number, a "picked" mark, a "not like this" toggle, the
// equation with a copy button, a compile error or a note. Text goes in through textContent only:
// equations are never HTML. The overlays let drags and clicks through to the canvas
// except on the caption and its button.
import type { Rect } from '../rendering/layout';

interface CellElements {
  root: HTMLElement;
  badge: HTMLElement;
  reject: HTMLButtonElement;
  footer: HTMLElement;
  caption: HTMLElement;
  copy: HTMLButtonElement;
  error: HTMLElement;
  note: HTMLElement;
}

const COPIED_MS = 1500;

export class CellOverlays {
  private readonly cells: CellElements[] = [];

  /** `onReject(i)`: the person toggled cell i's "not like this" mark. */
  constructor(root: HTMLElement, count: number, onReject: (index: number) => void = () => undefined) {
    for (let i = 0; i < count; i++) {
      const cell = element('div', 'cell');
      cell.dataset['cell'] = String(i);
      const number = element('span', 'cell-number');
      number.textContent = String(i + 1);
      number.setAttribute('aria-hidden', 'true');
      const badge = element('span', 'cell-badge');
      badge.textContent = 'picked';
      badge.hidden = true;
      const reject = element('button', 'cell-reject') as HTMLButtonElement;
      reject.type = 'button';
      reject.textContent = '✕';
      reject.title = 'Not like this (V, then the cell’s number): the next nine steer away from it';
      reject.setAttribute('aria-label', `Not like this: cell ${i + 1}`);
      reject.setAttribute('aria-pressed', 'false');
      reject.addEventListener('click', () => onReject(i));
      const footer = element('div', 'cell-footer');
      footer.hidden = true;
      const caption = element('div', 'cell-caption');
      const copy = element('button', 'cell-copy') as HTMLButtonElement;
      copy.type = 'button';
      copy.textContent = 'Copy';
      copy.setAttribute('aria-label', `Copy the equation of cell ${i + 1}`);
      copy.addEventListener('click', () => void this.copy(i));
      // A tap (or a click) on a cut equation shows it whole, as hovering does; again hides it.
      caption.addEventListener('click', () => {
        const open = !caption.classList.contains('open');
        for (const other of this.cells) other.caption.classList.remove('open');
        caption.classList.toggle('open', open);
      });
      footer.append(caption, copy);
      const error = element('div', 'cell-error');
      error.hidden = true;
      error.setAttribute('role', 'alert');
      const note = element('div', 'cell-note');
      note.hidden = true;
      note.setAttribute('role', 'status');
      cell.append(number, badge, reject, footer, error, note);
      root.append(cell);
      this.cells.push({ root: cell, badge, reject, footer, caption, copy, error, note });
    }
  }

  /** Move each overlay onto its cell's rectangle; an empty rectangle hides it. */
  place(rects: Rect[]): void {
    this.cells.forEach((cell, i) => {
      const rect = rects[i];
      cell.root.hidden = rect === undefined || rect.w === 0 || rect.h === 0;
      if (rect === undefined) return;
      cell.root.style.left = `${rect.x}px`;
      cell.root.style.top = `${rect.y}px`;
      cell.root.style.width = `${rect.w}px`;
      cell.root.style.height = `${rect.h}px`;
    });
  }

  /** The equation under cell `index` (null hides it); the full text is its tooltip. */
  showCaption(index: number, text: string | null): void {
    const cell = this.cells[index];
    if (cell === undefined) return;
    cell.caption.textContent = text ?? '';
    cell.caption.classList.remove('open');
    cell.caption.title = text ?? '';
    cell.footer.hidden = text === null;
    cell.copy.textContent = 'Copy';
  }

  /** An error message over cell `index` (null clears it). */
  showError(index: number, message: string | null): void {
    show(this.cells[index]?.error, message);
  }

  /** A quieter note over cell `index`, e.g. that nothing is visible (null clears it). */
  showNote(index: number, message: string | null): void {
    show(this.cells[index]?.note, message);
  }

  setPicked(index: number, picked: boolean): void {
    const cell = this.cells[index];
    if (cell === undefined) return;
    cell.root.classList.toggle('picked', picked);
    cell.badge.hidden = !picked;
  }

  /** Show cell `index` marked "not like this" (dimmed, its toggle pressed) or not. */
  setRejected(index: number, rejected: boolean): void {
    const cell = this.cells[index];
    if (cell === undefined) return;
    cell.root.classList.toggle('rejected', rejected);
    cell.reject.setAttribute('aria-pressed', String(rejected));
  }

  /** Highlight the cell under the pointer (null: none). */
  setHover(index: number | null): void {
    this.cells.forEach((cell, i) => cell.root.classList.toggle('hover', i === index));
  }

  /** Copy cell `index`'s equation; where the clipboard is refused, select it instead. */
  private async copy(index: number): Promise<void> {
    const cell = this.cells[index];
    if (cell === undefined) return;
    const text = cell.caption.textContent ?? '';
    try {
      await navigator.clipboard.writeText(text);
      flash(cell.copy, 'Copied');
    } catch {
      const selection = window.getSelection();
      const range = document.createRange();
      range.selectNodeContents(cell.caption);
      selection?.removeAllRanges();
      selection?.addRange(range);
      cell.caption.classList.add('selected');
      flash(cell.copy, 'Ctrl+C', () => cell.caption.classList.remove('selected'));
    }
  }
}

function show(node: HTMLElement | undefined, message: string | null): void {
  if (node === undefined) return;
  if (node.textContent !== (message ?? '')) node.textContent = message ?? '';
  node.hidden = message === null;
}

function flash(button: HTMLButtonElement, text: string, after?: () => void): void {
  button.textContent = text;
  window.setTimeout(() => {
    button.textContent = 'Copy';
    after?.();
  }, COPIED_MS);
}

function element(tag: string, className: string): HTMLElement {
  const node = document.createElement(tag);
  node.className = className;
  return node;
}
