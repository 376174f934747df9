// Clicks on the canvas: a press that barely moves is a click on a cell (a pick);
// one that moves is a camera drag, which OrbitControls handles on the same element.
// A double-click shows the cell alone; hovering highlights it.

/** How far (CSS pixels) a press may move and still be a click. */
export const CLICK_SLOP = 4;

export interface PointerActions {
  /** The cell under a point in canvas CSS pixels, or null. */
  cellAt(x: number, y: number): number | null;
  click(cell: number): void;
  doubleClick(cell: number): void;
  hover(cell: number | null): void;
}

export function bindCanvasPointer(canvas: HTMLElement, actions: PointerActions): void {
  let press: { x: number; y: number; moved: number; id: number } | null = null;
  let hovered: number | null = null;

  const cellOf = (event: MouseEvent): number | null => {
    const rect = canvas.getBoundingClientRect();
    return actions.cellAt(event.clientX - rect.left, event.clientY - rect.top);
  };
  const hover = (cell: number | null) => {
    if (cell === hovered) return;
    hovered = cell;
    actions.hover(cell);
  };

  canvas.addEventListener('pointerdown', (event) => {
    // Focus the grid, so Enter means "Next generation" and not the last button clicked.
    canvas.focus({ preventScroll: true });
    press = event.isPrimary && event.button === 0 ? { x: event.clientX, y: event.clientY, moved: 0, id: event.pointerId } : null;
  });
  canvas.addEventListener('pointermove', (event) => {
    if (press !== null && event.pointerId === press.id) {
      press.moved = Math.max(press.moved, Math.hypot(event.clientX - press.x, event.clientY - press.y));
    }
    if (event.pointerType !== 'touch') hover(cellOf(event));
  });
  canvas.addEventListener('pointerup', (event) => {
    const start = press;
    press = null;
    if (start === null || event.pointerId !== start.id) return;
    const moved = Math.max(start.moved, Math.hypot(event.clientX - start.x, event.clientY - start.y));
    if (moved > CLICK_SLOP) return;
    const cell = cellOf(event);
    if (cell !== null) actions.click(cell);
  });
  canvas.addEventListener('pointercancel', () => (press = null));
  canvas.addEventListener('pointerleave', () => hover(null));
  canvas.addEventListener('dblclick', (event) => {
    const cell = cellOf(event);
    if (cell !== null) actions.doubleClick(cell);
  });
}
