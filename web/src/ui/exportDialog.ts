// "Export": everything a person can take away, saved or not. The shader for five
// targets (three.js, GLSL ES 3.00, Godot 4, Unity Shader Graph, Unreal), to copy or
// download; and files, each with a line on what it is for and which program opens it:
// the shape at the current time (GLB, OBJ), one loop of the animation (animated GLB,
// WebM, GIF) and a frame to 3D print (STL, 3MF). A file is made first and saved after,
// so the dialog states its size, and for print any faces that fold through, before the
// download.
import type { Genome, ShaderCode, ShaderTarget } from '../data/api';
import { button, download, el, modal } from './dom';

const TARGETS: Array<{ target: ShaderTarget; label: string; line: string }> = [
  { target: 'three', label: 'three.js', line: 'A module for a three.js material (onBeforeCompile): any three.js page.' },
  { target: 'glsl', label: 'GLSL ES 3.00', line: 'A standalone vertex shader for WebGL 2 or OpenGL ES 3.' },
  { target: 'godot', label: 'Godot 4', line: 'A spatial .gdshader for a Godot 4 material.' },
  { target: 'unity', label: 'Unity', line: 'A Shader Graph Custom Function file (URP, HDRP), normals rebuilt; for the model on show.' },
  { target: 'unreal', label: 'Unreal', line: 'The code of a material Custom node for World Position Offset; for the model on show.' },
];
const COPIED_MS = 1500;

export type FileFormat = 'glb' | 'obj' | 'glb-animation' | 'stl' | '3mf' | 'webm' | 'gif';

/** Every file the dialog makes, with what it is for and which programs open it. */
export const FILES: Array<{ format: FileFormat; label: string; line: string }> = [
  { format: 'glb', label: 'GLB', line: 'The shape at the current time, as glTF: Blender, three.js, any glTF viewer.' },
  { format: 'obj', label: 'OBJ', line: 'The shape at the current time: Blender, Maya, MeshLab, almost any 3D program.' },
  { format: 'glb-animation', label: 'Animated GLB', line: 'One 20-second loop as morph targets: Blender (shape keys), three.js, Unity and Unreal glTF importers.' },
  { format: 'stl', label: 'STL', line: 'To 3D print the shape at the current time, welded closed, in millimetres: PrusaSlicer, Cura, any slicer.' },
  { format: '3mf', label: '3MF', line: 'To 3D print, one object in millimetres: PrusaSlicer, Cura, Bambu Studio, 3D Builder.' },
  { format: 'webm', label: 'WebM video', line: 'One loop of the view on screen (grid or solo), 30 frames a second: browsers, VLC, video editors.' },
  { format: 'gif', label: 'GIF', line: 'One loop as an animated picture, 10 frames a second: chats, web pages, any image viewer.' },
];

/** The keys inside Export, for the help overlay. */
export const EXPORT_KEYS: Array<[string[], string]> = [
  [['1', '–', '5'], 'three.js / GLSL ES 3.00 / Godot 4 / Unity / Unreal'],
  [['C'], 'Copy the code'],
  [['D'], 'Download the shader file'],
];

export interface ExportSubject {
  /** The saved perturbation, or null for a shape not saved yet (exported all the same). */
  id: number | null;
  genome: Genome;
  name: string;
  text: string;
}

/** A file made and not yet saved: its bytes, name, and what to say about it. */
export interface PreparedFile {
  blob: Blob;
  filename: string;
  notes: string[];
  /** Said as a warning, e.g. faces that fold through themselves (a print would fail). */
  warning: string | null;
}

export interface ExportActions {
  shader(subject: ExportSubject, target: ShaderTarget): Promise<ShaderCode>;
  makeFile(subject: ExportSubject, format: FileFormat, progress: (text: string) => void): Promise<PreparedFile>;
  /** Why this file cannot be made now (no server model, no video encoder), or null. */
  whyNoFile(format: FileFormat): string | null;
}

interface FileRow {
  format: FileFormat;
  make: HTMLButtonElement;
  save: HTMLButtonElement;
  state: HTMLElement;
  warning: HTMLElement;
  prepared: PreparedFile | null;
}

export class ExportDialog {
  private readonly dialog: HTMLDialogElement;
  private readonly subject: HTMLElement;
  private readonly tabs: HTMLButtonElement[];
  private readonly targetLine: HTMLElement;
  private readonly code: HTMLElement;
  private readonly copy: HTMLButtonElement;
  private readonly save: HTMLButtonElement;
  private readonly rows: FileRow[];
  private readonly message: HTMLElement;
  private current: ExportSubject | null = null;
  private shown: ShaderCode | null = null;
  private target: ShaderTarget = 'three';
  private readonly cache = new Map<string, ShaderCode>();
  /** Bumped on every open, so a file made for an earlier subject is not offered for this one. */
  private generation = 0;

  constructor(private readonly actions: ExportActions) {
    const { dialog, body } = modal('export-dialog', 'Export', 'export-dialog');
    this.dialog = dialog;
    this.subject = el('p', { className: 'export-subject' });
    this.tabs = TARGETS.map(({ target, label }, index) => {
      const key = String(index + 1);
      return button(label, () => void this.show(target), { attrs: { role: 'tab', 'aria-selected': 'false', 'data-target': target, 'aria-keyshortcuts': key, title: `${label} (${key})` } });
    });
    this.targetLine = el('p', { className: 'hint export-target-line' });
    this.code = el('code', {});
    // Visible text only (no aria-label): the accessible name is what is on the button.
    this.copy = button('Copy', () => void this.copyCode(), { attrs: { 'aria-keyshortcuts': 'C', title: 'Copy the shader code (C)' } });
    this.save = button('Download', () => this.downloadCode(), { attrs: { 'aria-keyshortcuts': 'D', title: 'Download the shader file (D)' } });
    this.rows = FILES.map(({ format }) => this.fileRow(format));
    this.message = el('p', { className: 'form-error', attrs: { role: 'alert' } });
    this.message.hidden = true;
    body.append(
      this.subject,
      el('section', { className: 'export-shader', attrs: { 'aria-label': 'Shader' } },
        el('div', { className: 'export-tabs', attrs: { role: 'tablist', 'aria-label': 'Shader language' } }, ...this.tabs),
        this.targetLine,
        el('pre', { className: 'export-code', attrs: { tabindex: 0, 'aria-label': 'Shader code' } }, this.code),
        el('div', { className: 'row export-code-buttons' }, this.copy, this.save),
      ),
      el('section', { className: 'export-files', attrs: { 'aria-labelledby': 'export-files-heading' } },
        el('h3', { attrs: { id: 'export-files-heading' } }, 'Files'),
        el('p', { className: 'hint' }, 'Made at the current time and amplitude, on the model on show; the size is stated before you save.'),
        el('ul', { className: 'export-file-list' }, ...FILES.map((file, i) => this.fileItem(file, this.rows[i] as FileRow))),
      ),
      this.message,
    ); // prettier-ignore
    this.dialog.addEventListener('keydown', (event) => {
      if (event.target instanceof HTMLInputElement || event.ctrlKey || event.metaKey || event.altKey) return;
      if (this.current === null) return;
      const choice = TARGETS[['1', '2', '3', '4', '5'].indexOf(event.key)];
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
    if (this.current?.id !== subject.id || this.current?.text !== subject.text) this.cache.clear();
    this.current = subject;
    this.generation++;
    this.subject.textContent = '';
    const saved = subject.id === null ? ' (not saved: exported from its equation)' : '';
    this.subject.append(el('strong', {}, subject.name), saved, ' ', el('code', { className: 'equation' }, subject.text));
    this.message.hidden = true;
    for (const row of this.rows) this.resetRow(row);
    if (!this.dialog.open) this.dialog.showModal();
    void this.show(this.target);
    this.tabs.find((tab) => tab.dataset['target'] === this.target)?.focus();
  }

  close(): void {
    this.dialog.close();
  }

  // --- files ------------------------------------------------------------------------

  private fileRow(format: FileFormat): FileRow {
    const extension = format === 'glb-animation' ? 'glb' : format;
    const row: FileRow = {
      format,
      make: button(`Make .${extension}`, () => void this.make(row), { attrs: { 'data-format': format } }),
      save: button('Save', () => this.saveFile(row), { className: 'primary', attrs: { 'data-format': format } }),
      state: el('span', { className: 'export-file-state', attrs: { 'aria-live': 'polite' } }),
      warning: el('p', { className: 'export-file-warning', attrs: { role: 'alert' } }),
      prepared: null,
    };
    return row;
  }

  private fileItem(file: (typeof FILES)[number], row: FileRow): HTMLElement {
    const lineId = `export-file-${file.format}`;
    row.make.setAttribute('aria-describedby', lineId);
    return el('li', { className: 'export-file', attrs: { 'data-format': file.format } },
      el('div', { className: 'export-file-text' }, el('strong', {}, file.label), ' ', el('span', { attrs: { id: lineId } }, file.line)),
      el('div', { className: 'row export-file-buttons' }, row.make, row.save, row.state),
      row.warning,
    ); // prettier-ignore
  }

  private resetRow(row: FileRow): void {
    row.prepared = null;
    row.save.hidden = true;
    row.warning.hidden = true;
    const why = this.actions.whyNoFile(row.format);
    row.make.disabled = why !== null;
    row.state.textContent = why ?? '';
  }

  private async make(row: FileRow): Promise<void> {
    const subject = this.current;
    if (subject === null) return;
    const generation = this.generation;
    this.resetRow(row);
    row.make.disabled = true;
    row.state.textContent = 'Making…';
    try {
      const prepared = await this.actions.makeFile(subject, row.format, (text) => {
        if (generation === this.generation) row.state.textContent = text;
      });
      if (generation !== this.generation) return;
      row.prepared = prepared;
      row.state.textContent = [formatBytes(prepared.blob.size), ...prepared.notes].join(' · ');
      row.save.textContent = `Save ${prepared.filename} (${formatBytes(prepared.blob.size)})`;
      row.save.hidden = false;
      row.warning.textContent = prepared.warning ?? '';
      row.warning.hidden = prepared.warning === null;
    } catch (error) {
      if (generation === this.generation) row.state.textContent = `Could not make it: ${messageOf(error)}`;
    } finally {
      if (generation === this.generation) row.make.disabled = this.actions.whyNoFile(row.format) !== null;
    }
  }

  private saveFile(row: FileRow): void {
    if (row.prepared !== null) download(row.prepared.blob, row.prepared.filename);
  }

  // --- shader -----------------------------------------------------------------------

  private async show(target: ShaderTarget): Promise<void> {
    const subject = this.current;
    if (subject === null) return;
    this.target = target;
    for (const tab of this.tabs) tab.setAttribute('aria-selected', String(tab.dataset['target'] === target));
    this.targetLine.textContent = TARGETS.find((t) => t.target === target)?.line ?? '';
    let code = this.cache.get(target);
    if (code === undefined) {
      this.code.textContent = 'Loading…';
      this.shown = null;
      try {
        code = await this.actions.shader(subject, target);
        if (this.current === subject) this.cache.set(target, code);
      } catch (error) {
        this.code.textContent = '';
        this.fail(`The shader could not be exported: ${messageOf(error)}`);
        return;
      }
    }
    if (this.current !== subject || this.target !== target) return;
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
      flash(this.copy, 'Copy: press Ctrl+C');
    }
  }

  private downloadCode(): void {
    if (this.shown === null) return;
    download(new Blob([this.shown.code], { type: 'text/plain' }), this.shown.filename);
  }

  private fail(text: string): void {
    this.message.textContent = text;
    this.message.hidden = false;
  }
}

/** A file size for people: 812 bytes, 45.2 KB, 3.91 MB. */
export function formatBytes(bytes: number): string {
  if (bytes < 1000) return `${bytes} bytes`;
  if (bytes < 1e6) return `${(bytes / 1e3).toFixed(1)} KB`;
  return `${(bytes / 1e6).toFixed(2)} MB`;
}

function flash(b: HTMLButtonElement, text: string): void {
  const label = b.textContent;
  b.textContent = text;
  window.setTimeout(() => (b.textContent = label), COPIED_MS);
}

function messageOf(error: unknown): string {
  return error instanceof Error ? error.message : String(error);
}
