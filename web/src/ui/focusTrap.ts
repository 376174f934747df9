// Keep the keyboard's focus inside an open modal dialog. A modal <dialog> makes the
// page behind it inert, but Tab past its last control still leaves for the browser's
// own UI; here it wraps to the first (and Shift+Tab from the first to the last).
//
//   keepFocusInDialogs(document);

const TABBABLE = 'a[href], button:not([disabled]), input:not([disabled]), select:not([disabled]), textarea:not([disabled]), [tabindex]';

/** The controls Tab stops at inside `root`, in order. */
export function tabbables(root: Element): HTMLElement[] {
  return [...root.querySelectorAll<HTMLElement>(TABBABLE)].filter(
    (element) => element.tabIndex >= 0 && element.getClientRects().length > 0 && element.closest('[inert]') === null,
  );
}

export function keepFocusInDialogs(doc: Document): void {
  doc.addEventListener('keydown', (event) => {
    if (event.key !== 'Tab' || event.defaultPrevented) return;
    const dialogs = [...doc.querySelectorAll<HTMLDialogElement>('dialog[open]')];
    const dialog = dialogs[dialogs.length - 1];
    if (dialog === undefined) return;
    const stops = tabbables(dialog);
    const first = stops[0];
    const last = stops[stops.length - 1];
    if (first === undefined || last === undefined) return;
    const active = doc.activeElement;
    const inside = active instanceof HTMLElement && dialog.contains(active);
    if (event.shiftKey && (!inside || active === first)) {
      event.preventDefault();
      last.focus();
    } else if (!event.shiftKey && (!inside || active === last)) {
      event.preventDefault();
      first.focus();
    }
  });
}
