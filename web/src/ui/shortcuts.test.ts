import { describe, expect, it } from 'vitest';
import { SHORTCUTS, matchShortcut } from './shortcuts';
import type { Command, KeyPress } from './shortcuts';

const WORDS = new Set([' + ', ' or ', ' / ', ' – ']);
// What the help's chips are called as KeyboardEvent.key.
const KEY_OF: Record<string, string> = { Space: ' ', Esc: 'Escape', '←': 'ArrowLeft', '→': 'ArrowRight', '↑': 'ArrowUp', '↓': 'ArrowDown', '−': '-' };

function press(key: string, extra: Partial<KeyPress> = {}): KeyPress {
  const code = /^[1-9]$/.test(key) ? `Digit${key}` : '';
  return { key, code, shiftKey: false, ctrlKey: false, altKey: false, metaKey: false, ...extra };
}

describe('matchShortcut', () => {
  it('picks cells by digit, on the number row or the keypad', () => {
    expect(matchShortcut(press('1'))).toEqual({ command: 'pick', cell: 0 });
    expect(matchShortcut(press('9'))).toEqual({ command: 'pick', cell: 8 });
    expect(matchShortcut({ ...press('7'), code: 'Numpad7' })).toEqual({ command: 'pick', cell: 6 });
    expect(matchShortcut(press('0'))).toBeNull();
  });

  it('shows a cell alone with Shift and its digit, whatever the layout prints', () => {
    expect(matchShortcut({ ...press('!'), code: 'Digit1', shiftKey: true })).toEqual({ command: 'solo', cell: 0 });
  });

  it('tells Enter from Shift+Enter', () => {
    expect(matchShortcut(press('Enter'))?.command).toBe('next');
    expect(matchShortcut(press('Enter', { shiftKey: true }))?.command).toBe('step');
  });

  it('takes letters in either case', () => {
    expect(matchShortcut(press('R'))?.command).toBe('resetView');
    expect(matchShortcut(press('b'))?.command).toBe('back');
  });

  it('leaves the browser’s own shortcuts alone', () => {
    expect(matchShortcut(press('r', { ctrlKey: true }))).toBeNull();
    expect(matchShortcut(press('c', { metaKey: true }))).toBeNull();
    expect(matchShortcut(press('1', { altKey: true }))).toBeNull();
  });
});

describe('SHORTCUTS', () => {
  it('lists every key the help shows as doing what the help says', () => {
    for (const shortcut of SHORTCUTS) {
      const chips = shortcut.keys.filter((k) => !WORDS.has(k));
      const shifted = chips[0] === 'Shift';
      const matched = new Set<Command>();
      for (const chip of shifted ? chips.slice(1) : chips) {
        const key = KEY_OF[chip] ?? chip;
        const match = matchShortcut(shifted ? { ...press(key), shiftKey: true } : press(key));
        expect(match, `${chip} in “${shortcut.does}”`).not.toBeNull();
        matched.add(match!.command);
      }
      expect([...matched].sort()).toEqual([...shortcut.commands].sort());
    }
  });

  it('has a help row for every command', () => {
    const listed = new Set(SHORTCUTS.flatMap((s) => s.commands));
    const all: Command[] = ['pick', 'reject', 'solo', 'next', 'step', 'back', 'forward', 'start', 'playPause', 'timeBack',
      'timeForward', 'slower', 'faster', 'amplitudeDown', 'amplitudeUp', 'orbitLeft', 'orbitRight', 'orbitUp',
      'orbitDown', 'zoomIn', 'zoomOut', 'resetView', 'grid', 'help', 'save', 'exportShader', 'downloadMesh', 'gallery',
      'loadPerturbation', 'models', 'loadModel', 'shareModel'];
    expect(all.filter((c) => !listed.has(c))).toEqual([]);
  });
});
