// Small DOM helpers for the dialogs built in code. Text goes in as text nodes only
// (never HTML), so a name like `<img src=x onerror=alert(1)>` shows literally.

type Child = Node | string | null | undefined | false;

export interface Props {
  className?: string;
  text?: string;
  /** Attributes, set with setAttribute (false or null leaves one out). */
  attrs?: Record<string, string | number | boolean | null | undefined>;
  on?: { [K in keyof HTMLElementEventMap]?: (event: HTMLElementEventMap[K]) => void };
}

/** `<tag>` with `props` and `children` (strings become text nodes). */
export function el<K extends keyof HTMLElementTagNameMap>(tag: K, props: Props = {}, ...children: Child[]): HTMLElementTagNameMap[K] {
  const node = document.createElement(tag);
  if (props.className !== undefined) node.className = props.className;
  if (props.text !== undefined) node.textContent = props.text;
  for (const [name, value] of Object.entries(props.attrs ?? {})) {
    if (value === false || value === null || value === undefined) continue;
    node.setAttribute(name, value === true ? '' : String(value));
  }
  for (const [type, listener] of Object.entries(props.on ?? {})) {
    node.addEventListener(type, listener as EventListener);
  }
  for (const child of children) {
    if (child === null || child === undefined || child === false) continue;
    node.append(child);
  }
  return node;
}

/** A `<button type="button">` with a label, an optional shortcut hint and a click action. */
export function button(label: string, action: () => void, props: Props = {}): HTMLButtonElement {
  const node = el('button', { ...props, attrs: { type: 'button', ...props.attrs } }, label);
  node.addEventListener('click', () => action());
  return node;
}

/**
 * A modal `<dialog>` with a heading and a close button, appended to the body. The
 * heading labels it; Escape and the close button close it.
 */
export function modal(id: string, title: string, className = ''): { dialog: HTMLDialogElement; heading: HTMLElement; body: HTMLElement; header: HTMLElement } {
  const heading = el('h2', { attrs: { id: `${id}-title` } }, title);
  const close = el('button', { className: 'quiet dialog-close', attrs: { type: 'button', 'aria-label': `Close ${title.toLowerCase()}` } }, '×');
  const header = el('header', { className: 'dialog-header' }, heading, close);
  const body = el('div', { className: 'dialog-body' });
  const dialog = el('dialog', { className: `sb-dialog ${className}`.trim(), attrs: { id, 'aria-labelledby': `${id}-title` } }, header, body);
  close.addEventListener('click', () => dialog.close());
  // With nothing to give the focus back to, it would stay on a control of the closed
  // dialog until the next frame, and the page's shortcuts would take it for typing.
  dialog.addEventListener('close', () => {
    const focused = document.activeElement;
    if (focused instanceof HTMLElement && dialog.contains(focused)) focused.blur();
  });
  // A click on the backdrop (the dialog itself, outside its content) closes it.
  dialog.addEventListener('click', (event) => {
    if (event.target === dialog) dialog.close();
  });
  document.body.append(dialog);
  return { dialog, heading, body, header };
}

/** Offer `blob` as a file download named `filename`. */
export function download(blob: Blob, filename: string): void {
  const url = URL.createObjectURL(blob);
  const link = el('a', { attrs: { href: url, download: filename } });
  link.hidden = true;
  document.body.append(link);
  link.click();
  link.remove();
  // Long enough for the browser to start the download.
  window.setTimeout(() => URL.revokeObjectURL(url), 10_000);
}

/** A file name made of `name`'s letters and digits (never empty). */
export function fileStem(name: string): string {
  const stem = name
    .normalize('NFKD')
    .replace(/\p{M}/gu, '')
    .replace(/[^\w.-]+/g, '-')
    .replace(/^[-.]+|[-.]+$/g, '')
    .slice(0, 60);
  return stem === '' ? 'perturbation' : stem;
}

/** Ask for one file with the browser's file dialog (an input made for the purpose). */
export function fileInput(accept: string, label: string, onFile: (file: File) => void): HTMLInputElement {
  const input = el('input', { className: 'visually-hidden', attrs: { type: 'file', accept, 'aria-label': label, tabindex: -1 } });
  input.addEventListener('change', () => {
    const file = input.files?.[0];
    input.value = '';
    if (file !== undefined) onFile(file);
  });
  return input;
}
