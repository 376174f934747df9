// The DOM over each cell: its number, the equation as a caption, and any error.
// Text goes in through textContent only: equations are never HTML.
import type { Rect } from '../layout';

interface CellElements {
  root: HTMLElement;
  caption: HTMLElement;
  error: HTMLElement;
}

export class CellOverlays {
  private readonly cells: CellElements[] = [];

  constructor(root: HTMLElement, count: number) {
    for (let i = 0; i < count; i++) {
      const cell = element('div', 'cell');
      cell.dataset['cell'] = String(i);
      const number = element('span', 'cell-number');
      number.textContent = String(i + 1);
      const caption = element('div', 'cell-caption');
      caption.hidden = true;
      const error = element('div', 'cell-error');
      error.hidden = true;
      error.setAttribute('role', 'alert');
      cell.append(number, caption, error);
      root.append(cell);
      this.cells.push({ root: cell, caption, error });
    }
  }

  /** Move each overlay onto its cell's rectangle. */
  place(rects: Rect[]): void {
    this.cells.forEach((cell, i) => {
      const rect = rects[i];
      cell.root.hidden = rect === undefined;
      if (rect === undefined) return;
      cell.root.style.left = `${rect.x}px`;
      cell.root.style.top = `${rect.y}px`;
      cell.root.style.width = `${rect.w}px`;
      cell.root.style.height = `${rect.h}px`;
    });
  }

  /** The equation under cell `index` (null hides it); the full text is its tooltip. */
  showCaption(index: number, text: string | null): void {
    const caption = this.cells[index]?.caption;
    if (caption === undefined) return;
    caption.textContent = text ?? '';
    caption.title = text ?? '';
    caption.hidden = text === null;
  }

  /** An error message over cell `index` (null clears it). */
  showError(index: number, message: string | null): void {
    const error = this.cells[index]?.error;
    if (error === undefined) return;
    error.textContent = message ?? '';
    error.hidden = message === null;
  }
}

function element(tag: string, className: string): HTMLElement {
  const node = document.createElement(tag);
  node.className = className;
  return node;
}
