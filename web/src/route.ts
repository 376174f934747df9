// The URL hash names what the page shows: `#/evolution/<id>`.

const EVOLUTION_HASH = /^#\/evolution\/([A-Za-z0-9_-]+)$/;

/** The evolution id in `hash`, or null when the hash names none. */
export function evolutionIdFromHash(hash: string): string | null {
  const match = EVOLUTION_HASH.exec(hash);
  return match?.[1] ?? null;
}

/** The hash that names evolution `id`. */
export function evolutionHash(id: string): string {
  return `#/evolution/${encodeURIComponent(id)}`;
}
