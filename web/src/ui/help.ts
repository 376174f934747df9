// The help overlay (index.html's #help-dialog), opened with `?`: every shortcut of
// ui/shortcuts.ts, by group, and what the mouse does.
import { SHORTCUTS } from './shortcuts';
import type { Shortcut } from './shortcuts';

const MOUSE: Array<[string, string]> = [
  ['Click', 'Pick or unpick a cell'],
  ['Double-click', 'That cell alone, large (again: all nine)'],
  ['Drag', 'Orbit all nine together'],
  ['Right-drag', 'Pan'],
  ['Wheel', 'Zoom'],
];

const WORDS = new Set([' + ', ' or ', ' / ', ' – ']);

/** Keys that work inside a dialog, listed after the page's own (see ui/collection.ts). */
export interface HelpSection {
  title: string;
  /** Each row: the key chips (with the words of Shortcut.keys) and what they do. */
  rows: Array<[string[], string]>;
}

export class HelpDialog {
  private readonly dialog: HTMLDialogElement;

  constructor(more: HelpSection[] = []) {
    this.dialog = byId('help-dialog') as HTMLDialogElement;
    byId('help-list').replaceChildren(...groups(more));
    byId('help-close').addEventListener('click', () => this.dialog.close());
    // A click on the backdrop (the dialog itself, outside its content) closes it.
    this.dialog.addEventListener('click', (event) => {
      if (event.target === this.dialog) this.dialog.close();
    });
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  toggle(): void {
    if (this.dialog.open) this.dialog.close();
    else this.dialog.showModal();
  }
}

function groups(more: HelpSection[]): HTMLElement[] {
  const byGroup = new Map<string, Shortcut[]>();
  for (const shortcut of SHORTCUTS) byGroup.set(shortcut.group, [...(byGroup.get(shortcut.group) ?? []), shortcut]);
  const sections = [...byGroup].map(([group, shortcuts]) =>
    section(group, shortcuts.map((s) => [keys(s.keys), s.does])),
  );
  for (const extra of more) sections.push(section(extra.title, extra.rows.map(([names, does]) => [keys(names), does])));
  sections.push(section('Mouse', MOUSE.map(([what, does]) => [text(what), does])));
  return sections;
}

function section(title: string, rows: Array<[HTMLElement, string]>): HTMLElement {
  const root = document.createElement('section');
  root.className = 'help-group';
  const heading = document.createElement('h3');
  heading.textContent = title;
  const list = document.createElement('dl');
  for (const [key, does] of rows) {
    const term = document.createElement('dt');
    term.append(key);
    const description = document.createElement('dd');
    description.textContent = does;
    list.append(term, description);
  }
  root.append(heading, list);
  return root;
}

/** Each key a chip, with the words between them as text. */
function keys(names: string[]): HTMLElement {
  const span = document.createElement('span');
  for (const name of names) {
    if (WORDS.has(name)) {
      span.append(name);
      continue;
    }
    const kbd = document.createElement('kbd');
    kbd.textContent = name;
    span.append(kbd);
  }
  return span;
}

function text(value: string): HTMLElement {
  const span = document.createElement('span');
  span.textContent = value;
  return span;
}

function byId(id: string): HTMLElement {
  const element = document.getElementById(id);
  if (element === null) throw new Error(`index.html has no #${id}`);
  return element;
}
