// The keyboard shortcuts: one table that both the key handler and the help overlay
// read, so what the help says is what the keys do.

import type { CollectionCommand } from './collection';

export type Command =
  | 'pick'
  | 'reject'
  | 'solo'
  | 'next'
  | 'step'
  | 'back'
  | 'forward'
  | 'start'
  | 'playPause'
  | 'timeBack'
  | 'timeForward'
  | 'slower'
  | 'faster'
  | 'amplitudeDown'
  | 'amplitudeUp'
  | 'orbitLeft'
  | 'orbitRight'
  | 'orbitUp'
  | 'orbitDown'
  | 'zoomIn'
  | 'zoomOut'
  | 'resetView'
  | 'frameView'
  | 'grid'
  | 'help'
  // The gallery and models: ui/collection.ts runs them.
  | CollectionCommand;

export interface Shortcut {
  /** The commands this row of the help is about. */
  commands: Command[];
  /**
   * The keys as the help shows them, one chip each; ' + ', ' or ', ' / ' and ' – '
   * (with their spaces) are the words between chips.
   */
  keys: string[];
  does: string;
  group: 'Breeding' | 'Animation' | 'View' | 'Gallery and models';
}

/** What the help overlay lists; matchShortcut below is what the keys do (a test ties them). */
export const SHORTCUTS: Shortcut[] = [
  { commands: ['pick'], keys: ['1', ' – ', '9'], does: 'Pick or unpick that cell', group: 'Breeding' },
  {
    commands: ['reject'],
    keys: ['V'],
    does: 'Then a cell’s number: mark it “not like this” (again: unmark); the next nine steer away from it',
    group: 'Breeding',
  },
  { commands: ['next'], keys: ['Enter'], does: 'Next generation, bred from the picks', group: 'Breeding' },
  { commands: ['step'], keys: ['Shift', ' + ', 'Enter'], does: 'Step the generations in the box', group: 'Breeding' },
  { commands: ['back'], keys: ['Backspace', ' or ', 'B'], does: 'Back to the previous generation', group: 'Breeding' },
  { commands: ['forward'], keys: ['F'], does: 'Forward again, after Back', group: 'Breeding' },
  { commands: ['start'], keys: ['N'], does: 'Start a new evolution', group: 'Breeding' },
  { commands: ['playPause'], keys: ['Space'], does: 'Play or pause the animation', group: 'Animation' },
  { commands: ['timeBack', 'timeForward'], keys: [',', ' / ', '.'], does: 'Pause, and step time back / on 0.1 s', group: 'Animation' },
  { commands: ['slower', 'faster'], keys: ['<', ' / ', '>'], does: 'Slower / faster', group: 'Animation' },
  { commands: ['amplitudeDown', 'amplitudeUp'], keys: ['[', ' / ', ']'], does: 'Less / more amplitude', group: 'Animation' },
  {
    commands: ['orbitLeft', 'orbitUp', 'orbitRight', 'orbitDown'],
    keys: ['←', '↑', '→', '↓', ' or ', 'A', 'W', 'D', 'S'],
    does: 'Orbit all nine',
    group: 'View',
  },
  { commands: ['zoomIn', 'zoomOut'], keys: ['+', ' / ', '−'], does: 'Zoom in / out', group: 'View' },
  { commands: ['frameView'], keys: ['Z'], does: 'Frame the nine: fit the view to where all nine reach', group: 'View' },
  { commands: ['resetView'], keys: ['R'], does: 'Reset the view (the first direction, framed)', group: 'View' },
  { commands: ['solo'], keys: ['Shift', ' + ', '1', ' – ', '9'], does: 'See that cell alone, large', group: 'View' },
  { commands: ['grid'], keys: ['Esc'], does: 'Back to all nine', group: 'View' },
  { commands: ['help'], keys: ['?'], does: 'This help', group: 'View' },
  { commands: ['save'], keys: ['K'], does: 'Save the picked shape to the gallery', group: 'Gallery and models' },
  { commands: ['exportShader'], keys: ['E'], does: 'Export its shader (three.js, GLSL, Godot) or mesh', group: 'Gallery and models' },
  { commands: ['downloadMesh'], keys: ['X'], does: 'Download its mesh, baked now, as GLB', group: 'Gallery and models' },
  { commands: ['gallery'], keys: ['G'], does: 'The gallery: search, preview, seed, delete yours', group: 'Gallery and models' },
  { commands: ['loadPerturbation'], keys: ['L'], does: 'Load a perturbation .json into the evolution', group: 'Gallery and models' },
  { commands: ['models'], keys: ['M'], does: 'Pick a model: samples, shared, built in', group: 'Gallery and models' },
  { commands: ['loadModel'], keys: ['O'], does: 'Load a model file (GLB, glTF, OBJ, STL, PLY, JSON)', group: 'Gallery and models' },
  { commands: ['shareModel'], keys: ['U'], does: 'Share the model on show', group: 'Gallery and models' },
];

const BY_KEY: Record<string, Command> = {
  Enter: 'next',
  Backspace: 'back',
  b: 'back',
  f: 'forward',
  n: 'start',
  ' ': 'playPause',
  ',': 'timeBack',
  '.': 'timeForward',
  '<': 'slower',
  '>': 'faster',
  '[': 'amplitudeDown',
  ']': 'amplitudeUp',
  ArrowLeft: 'orbitLeft',
  a: 'orbitLeft',
  ArrowRight: 'orbitRight',
  d: 'orbitRight',
  ArrowUp: 'orbitUp',
  w: 'orbitUp',
  ArrowDown: 'orbitDown',
  s: 'orbitDown',
  '+': 'zoomIn',
  '=': 'zoomIn',
  '-': 'zoomOut',
  '_': 'zoomOut',
  r: 'resetView',
  z: 'frameView',
  Escape: 'grid',
  '?': 'help',
  k: 'save',
  e: 'exportShader',
  x: 'downloadMesh',
  g: 'gallery',
  l: 'loadPerturbation',
  m: 'models',
  o: 'loadModel',
  u: 'shareModel',
  v: 'reject',
};

/** The parts of a KeyboardEvent that choose a command. */
export interface KeyPress {
  key: string;
  code: string;
  shiftKey: boolean;
  ctrlKey: boolean;
  altKey: boolean;
  metaKey: boolean;
}

export interface Match {
  command: Command;
  /** The cell, for pick and solo (0–8). */
  cell?: number;
}

/** The command `press` asks for, or null; browser shortcuts (Ctrl, Alt, ⌘) are left alone. */
export function matchShortcut(press: KeyPress): Match | null {
  if (press.ctrlKey || press.altKey || press.metaKey) return null;
  const digit = /^(?:Digit|Numpad)([1-9])$/.exec(press.code)?.[1] ?? (/^[1-9]$/.test(press.key) ? press.key : null);
  if (digit !== null) return { command: press.shiftKey ? 'solo' : 'pick', cell: Number(digit) - 1 };
  if (press.key === 'Enter') return { command: press.shiftKey ? 'step' : 'next' };
  const key = press.key.length === 1 ? press.key.toLowerCase() : press.key;
  const command = BY_KEY[key];
  return command === undefined ? null : { command };
}

/** Keys a focused control needs for itself, so they are not shortcuts there. */
export function keyBelongsToControl(target: EventTarget | null, key: string): boolean {
  if (!(target instanceof HTMLElement)) return false;
  // A control in a dialog just closed keeps the focus until the next frame; it is gone.
  if (target.closest('dialog:not([open])') !== null) return false;
  if (target instanceof HTMLTextAreaElement || target instanceof HTMLSelectElement) return key !== 'Escape';
  if (target instanceof HTMLInputElement) {
    if (target.type === 'range' || target.type === 'checkbox') {
      return /^(Arrow|Page|Home|End)/.test(key) || (target.type === 'checkbox' && key === ' ');
    }
    return key !== 'Escape';
  }
  if (target instanceof HTMLButtonElement || target instanceof HTMLAnchorElement) return key === 'Enter' || key === ' ';
  return target.isContentEditable;
}
