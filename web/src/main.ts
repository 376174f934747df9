// The page: load the model and an evolution, show its nine, animate them.
import './style.css';
import { ApiClient } from './api';
import type { Evolution } from './api';
import { Grid } from './grid';
import type { GridInfo } from './grid';
import type { Rect } from './layout';
import { geometryFromJson } from './models';
import { evolutionHash, evolutionIdFromHash } from './route';
import { StatusBanner } from './ui/status';

const DEFAULT_MODEL = 'human';

/** What browser tests drive; see tests/browser/test_grid.py. */
export interface TestHooks {
  ready: boolean;
  /** Fix the time uniform and stop the clock, so a frame is reproducible. */
  setTime(t: number): void;
  renderOnce(): void;
  info(): GridInfo;
  cells(): Rect[];
  /** The clear colour of a cell, as [r, g, b] bytes. */
  background: [number, number, number];
  evolutionId: string | null;
}

declare global {
  interface Window {
    __shapebreeder: TestHooks;
  }
}

const api = new ApiClient();
const status = new StatusBanner(byId('status'));
let grid: Grid;
try {
  grid = new Grid(byId('view') as HTMLCanvasElement, byId('cells'));
} catch (error) {
  status.error(`This browser could not start WebGL: ${error instanceof Error ? error.message : String(error)}`);
  throw error;
}

const clock = { running: true, start: performance.now() };
let dirty = true;
let loadedModelId: string | null = null;

const hooks: TestHooks = {
  ready: false,
  setTime(t) {
    clock.running = false;
    grid.uniforms.sbTime.value = t;
    dirty = true;
  },
  renderOnce() {
    grid.render();
    dirty = false;
  },
  info: () => grid.info(),
  cells: () => grid.cells(),
  background: grid.background(),
  evolutionId: null,
};
window.__shapebreeder = hooks;

grid.rig.onChange(() => (dirty = true));
window.addEventListener('resize', () => (dirty = true));
window.addEventListener('hashchange', () => {
  const id = evolutionIdFromHash(location.hash);
  if (id !== null && id !== hooks.evolutionId) void show(id);
});

function frame(now: number): void {
  if (clock.running) {
    grid.uniforms.sbTime.value = (now - clock.start) / 1000;
    dirty = true;
  }
  if (dirty && hooks.ready) hooks.renderOnce();
  requestAnimationFrame(frame);
}

/** Show evolution `id`, or a new one when `id` is null. */
async function show(id: string | null): Promise<void> {
  status.info(id === null ? 'Starting an evolution…' : 'Loading the evolution…');
  try {
    const evolution = id === null ? await api.createEvolution({}) : await api.getEvolution(id);
    await showModel(modelIdOf(evolution));
    hooks.evolutionId = evolution.id;
    history.replaceState(null, '', evolutionHash(evolution.id));
    grid.setIndividuals(evolution.shown);
    hooks.renderOnce();
    hooks.ready = true;
    status.clear();
  } catch (error) {
    const message = error instanceof Error ? error.message : String(error);
    status.error(message, id === null ? undefined : { label: 'Start a new evolution', href: '/' });
  }
}

async function showModel(id: string): Promise<void> {
  if (id === loadedModelId) return;
  status.info('Loading the model…');
  const model = await api.getModel(id);
  grid.setGeometry(geometryFromJson(model.model));
  loadedModelId = id;
}

function modelIdOf(evolution: Evolution): string {
  for (const id of [evolution.model_id, evolution.params['model_id']]) {
    if (typeof id === 'string' && id !== '') return id;
  }
  return DEFAULT_MODEL;
}

function byId(id: string): HTMLElement {
  const element = document.getElementById(id);
  if (element === null) throw new Error(`index.html has no #${id}`);
  return element;
}

void show(evolutionIdFromHash(location.hash));
requestAnimationFrame(frame);
