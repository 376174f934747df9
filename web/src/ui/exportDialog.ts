// "Export": a saved perturbation's shader as a three.js snippet, standalone GLSL ES
// 3.00 or a Godot 4 .gdshader (from the server), to copy or download; and its mesh
// baked at the current time onto the model on show, as GLB or OBJ. A shape not yet
// saved has no server export: the dialog says so and offers Save.
import type { ShaderCode, ShaderTarget } from '../data/api';
import { button, download, el, modal } from './dom';

const TARGETS: Array<{ target: ShaderTarget; label: string }> = [
  { target: 'three', label: 'three.js' },
  { target: 'glsl', label: 'GLSL ES 3.00' },
  { target: 'godot', label: 'Godot 4' },
];
const COPIED_MS = 1500;

/** The keys inside Export, for the help overlay. */
export const EXPORT_KEYS: Array<[string[], string]> = [
  [['1', ' / ', '2', ' / ', '3'], 'three.js / GLSL ES 3.00 / Godot 4'],
  [['C'], 'Copy the code'],
  [['D'], 'Download the shader file'],
];

export interface ExportSubject {
  /** The saved perturbation, or null for a shape not saved yet. */
  id: number | null;
  name: string;
  text: string;
}

export interface ExportActions {
  shader(id: number, target: ShaderTarget): Promise<ShaderCode>;
  downloadMesh(id: number, format: 'glb' | 'obj'): Promise<string | null>;
  whyNoMesh(): string | null;
  /** Open Save for the unsaved shape; resolves to its saved id, or null when not saved. */
  saveFirst(): void;
}

export class ExportDialog {
  private readonly dialog: HTMLDialogElement;
  private readonly subject: HTMLElement;
  private readonly tabs: HTMLButtonElement[];
  private readonly code: HTMLElement;
  private readonly copy: HTMLButtonElement;
  private readonly save: HTMLButtonElement;
  private readonly shaderPart: HTMLElement;
  private readonly unsaved: HTMLElement;
  private readonly meshButtons: HTMLButtonElement[];
  private readonly meshNote: HTMLElement;
  private readonly message: HTMLElement;
  private current: ExportSubject | null = null;
  private shown: ShaderCode | null = null;
  private target: ShaderTarget = 'three';
  private readonly cache = new Map<string, ShaderCode>();

  constructor(private readonly actions: ExportActions) {
    const { dialog, body } = modal('export-dialog', 'Export', 'export-dialog');
    this.dialog = dialog;
    this.subject = el('p', { className: 'export-subject' });
    this.tabs = TARGETS.map(({ target, label }) => {
      const key = String(TARGETS.findIndex((t) => t.target === target) + 1);
      return button(label, () => void this.show(target), { attrs: { role: 'tab', 'aria-selected': 'false', 'data-target': target, 'aria-keyshortcuts': key, title: `${label} (${key})` } });
    });
    this.code = el('code', {});
    this.copy = button('Copy', () => void this.copyCode(), { attrs: { 'aria-label': 'Copy the shader code', 'aria-keyshortcuts': 'C' } });
    this.save = button('Download', () => this.downloadCode(), { attrs: { 'aria-label': 'Download the shader file', 'aria-keyshortcuts': 'D' } });
    this.shaderPart = el('section', { className: 'export-shader', attrs: { 'aria-label': 'Shader' } },
      el('div', { className: 'export-tabs', attrs: { role: 'tablist', 'aria-label': 'Shader language' } }, ...this.tabs),
      el('pre', { className: 'export-code', attrs: { tabindex: 0, 'aria-label': 'Shader code' } }, this.code),
      el('div', { className: 'row export-code-buttons' }, this.copy, this.save),
    ); // prettier-ignore
    this.unsaved = el('div', { className: 'export-unsaved' },
      el('p', {}, 'The server exports saved perturbations: save this shape to the gallery first.'),
      button('Save first…', () => actions.saveFirst(), { className: 'primary', attrs: { 'aria-keyshortcuts': 'K' } }),
    ); // prettier-ignore
    this.meshButtons = (['glb', 'obj'] as const).map((format) =>
      button(`Download .${format}`, () => void this.mesh(format), { attrs: { 'aria-label': `Download the mesh as ${format.toUpperCase()}` } }),
    );
    this.meshNote = el('p', { className: 'hint' });
    this.message = el('p', { className: 'form-error', attrs: { role: 'alert' } });
    this.message.hidden = true;
    body.append(
      this.subject,
      this.shaderPart,
      this.unsaved,
      el('section', { className: 'export-mesh', attrs: { 'aria-label': 'Mesh' } },
        el('h3', {}, 'Mesh'),
        this.meshNote,
        el('div', { className: 'row' }, ...this.meshButtons),
      ),
      this.message,
    ); // prettier-ignore
    this.dialog.addEventListener('keydown', (event) => {
      if (event.target instanceof HTMLInputElement || event.ctrlKey || event.metaKey || event.altKey) return;
      if (this.current?.id === null || this.current === null) return;
      const choice = TARGETS[['1', '2', '3'].indexOf(event.key)];
      const key = event.key.toLowerCase();
      if (choice !== undefined) void this.show(choice.target);
      else if (key === 'c') void this.copyCode();
      else if (key === 'd') this.downloadCode();
      else return;
      event.preventDefault();
    });
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  open(subject: ExportSubject): void {
    this.current = subject;
    this.subject.textContent = '';
    this.subject.append(el('strong', {}, subject.name), ' ', el('code', { className: 'equation' }, subject.text));
    const saved = subject.id !== null;
    this.shaderPart.hidden = !saved;
    this.unsaved.hidden = saved;
    this.message.hidden = true;
    const why = saved ? this.actions.whyNoMesh() : 'Save it first: the server bakes saved perturbations.';
    for (const b of this.meshButtons) b.disabled = why !== null;
    this.meshNote.textContent = why ?? 'Baked by the server at the current time and amplitude, onto the model on show.';
    if (!this.dialog.open) this.dialog.showModal();
    if (saved) void this.show(this.target);
    const focus = saved ? this.tabs.find((tab) => tab.dataset['target'] === this.target) : this.unsaved.querySelector('button');
    focus?.focus();
  }

  close(): void {
    this.dialog.close();
  }

  private async show(target: ShaderTarget): Promise<void> {
    const id = this.current?.id;
    if (id === null || id === undefined) return;
    this.target = target;
    for (const tab of this.tabs) tab.setAttribute('aria-selected', String(tab.dataset['target'] === target));
    const key = `${id}/${target}`;
    let code = this.cache.get(key);
    if (code === undefined) {
      this.code.textContent = 'Loading…';
      this.shown = null;
      try {
        code = await this.actions.shader(id, target);
        this.cache.set(key, code);
      } catch (error) {
        this.code.textContent = '';
        this.fail(`The shader could not be exported: ${messageOf(error)}`);
        return;
      }
    }
    if (this.current?.id !== id || this.target !== target) return;
    this.shown = code;
    this.code.textContent = code.code;
    this.save.textContent = `Download ${code.filename}`;
  }

  private async copyCode(): Promise<void> {
    if (this.shown === null) return;
    try {
      await navigator.clipboard.writeText(this.shown.code);
      flash(this.copy, 'Copied');
    } catch {
      // Clipboard refused: select the code so Ctrl+C copies it.
      const range = document.createRange();
      range.selectNodeContents(this.code);
      const selection = window.getSelection();
      selection?.removeAllRanges();
      selection?.addRange(range);
      flash(this.copy, 'Press Ctrl+C');
    }
  }

  private downloadCode(): void {
    if (this.shown === null) return;
    download(new Blob([this.shown.code], { type: 'text/plain' }), this.shown.filename);
  }

  private async mesh(format: 'glb' | 'obj'): Promise<void> {
    const id = this.current?.id;
    if (id === null || id === undefined) return;
    const b = this.meshButtons[format === 'glb' ? 0 : 1] as HTMLButtonElement;
    b.disabled = true;
    this.message.hidden = true;
    try {
      const problem = await this.actions.downloadMesh(id, format);
      if (problem !== null) this.fail(problem);
    } finally {
      b.disabled = false;
    }
  }

  private fail(text: string): void {
    this.message.textContent = text;
    this.message.hidden = false;
  }
}

function flash(b: HTMLButtonElement, text: string): void {
  const label = b.textContent;
  b.textContent = text;
  window.setTimeout(() => (b.textContent = label), COPIED_MS);
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
