// The URL hash names what the page shows: `#/evolution/<id>` at its latest
// generation, `#/evolution/<id>/generation/<n>` at an earlier one (after Back).

const EVOLUTION_HASH = /^#\/evolution\/([A-Za-z0-9_-]+)(?:\/generation\/(0|[1-9][0-9]{0,8}))?$/;

export interface EvolutionRoute {
  id: string;
  /** The generation on show, or null for the latest. */
  generation: number | null;
}

/** The evolution (and generation) in `hash`, or null when the hash names none. */
export function parseEvolutionHash(hash: string): EvolutionRoute | null {
  const match = EVOLUTION_HASH.exec(hash);
  if (match === null || match[1] === undefined) return null;
  return { id: match[1], generation: match[2] === undefined ? null : Number(match[2]) };
}

/** The evolution id in `hash`, or null when the hash names none. */
export function evolutionIdFromHash(hash: string): string | null {
  return parseEvolutionHash(hash)?.id ?? null;
}

/** The hash that names evolution `id`, at `generation` when it is not the latest. */
export function evolutionHash(id: string, generation: number | null = null): string {
  const base = `#/evolution/${encodeURIComponent(id)}`;
  return generation === null ? base : `${base}/generation/${generation}`;
}
