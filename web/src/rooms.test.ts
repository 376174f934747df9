/// <reference types="vite/client" />
// The source is grouped by role, as three.js groups its src: data/ (the API client,
// the store, breeding state), rendering/ (WebGL, geometry, cameras), ui/ (the DOM).
// Imports point down: ui may use rendering and data, rendering may use data, and
// data uses neither.
import { describe, expect, it } from 'vitest';

const sources = import.meta.glob('./**/*.ts', { query: '?raw', import: 'default', eager: true }) as Record<string, string>;

const BELOW: Record<string, string[]> = {
  data: [],
  rendering: ['data'],
  ui: ['rendering', 'data'],
};

function roomOf(path: string): string | null {
  const match = /^\.\/([^/]+)\//.exec(path);
  return match?.[1] ?? null;
}

function importsOf(text: string): string[] {
  return [...text.matchAll(/(?:from|import)\s*\(?\s*['"](\.{1,2}\/[^'"]+)['"]/g)].map((m) => m[1] ?? '');
}

function resolve(from: string, spec: string): string {
  const parts = from.split('/').slice(0, -1);
  for (const part of spec.split('/')) {
    if (part === '..') parts.pop();
    else if (part !== '.') parts.push(part);
  }
  return parts.join('/');
}

describe('rooms', () => {
  it('has modules in each room', () => {
    for (const room of Object.keys(BELOW)) {
      expect(Object.keys(sources).some((path) => roomOf(path) === room), room).toBe(true);
    }
  });

  it('imports only from its own room or a lower one', () => {
    const wrong: string[] = [];
    for (const [path, text] of Object.entries(sources)) {
      const room = roomOf(path);
      if (room === null || !(room in BELOW)) continue;
      for (const spec of importsOf(text)) {
        const target = roomOf(resolve(path, spec));
        if (target !== null && target !== room && !(BELOW[room] ?? []).includes(target)) wrong.push(`${path} -> ${spec}`);
      }
    }
    expect(wrong).toEqual([]);
  });

  it('would catch a wrong import', () => {
    expect(roomOf(resolve('./rendering/grid.ts', '../ui/cellOverlays'))).toBe('ui');
    expect(importsOf("import { A } from '../ui/x';\nimport type { B } from './y';")).toEqual(['../ui/x', './y']);
  });
});
