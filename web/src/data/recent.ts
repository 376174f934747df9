// The run this browser last had on show, so that opening the bare address again
// offers to go on with it (a person who closed the tab had no way back but a link
// they may not have kept; found from outside). In localStorage, per browser: the
// server keeps no state for it.

import { safeLocalStorage } from './localStore';

const KEY = 'shapebreeder.lastEvolution';

export interface RecentRun {
  id: string;
  generation: number;
}

export function lastRun(storage: Storage | null = safeLocalStorage()): RecentRun | null {
  try {
    const value = JSON.parse(storage?.getItem(KEY) ?? 'null') as unknown;
    if (typeof value !== 'object' || value === null) return null;
    const { id, generation } = value as Record<string, unknown>;
    if (typeof id !== 'string' || !/^[A-Za-z0-9_-]{1,64}$/.test(id)) return null;
    if (typeof generation !== 'number' || !Number.isInteger(generation) || generation < 0) return null;
    return { id, generation };
  } catch {
    return null;
  }
}

export function rememberRun(run: RecentRun, storage: Storage | null = safeLocalStorage()): void {
  try {
    storage?.setItem(KEY, JSON.stringify(run));
  } catch {
    // Storage full or refused: only the offer to resume is lost.
  }
}
