// The page: the breeding loop (breeding.ts) drawn in the grid (grid.ts), with the
// panel, dialogs, mouse and keys wired to it. Renders on demand: a frame is drawn
// only when the clock runs or something changed.
import './style.css';
import { ApiClient } from './data/api';
import type { Evolution, Individual } from './data/api';
import { Breeding } from './data/breeding';
import type { BreedingState, PickMemory } from './data/breeding';
import { PerspectiveCamera, Vector3 } from 'three';
import { Lineage } from './data/lineage';
import { FIELD_OF_VIEW, KEY_ORBIT_RADIANS, KEY_ZOOM_FACTOR, framingDistance } from './rendering/cameras';
import { AnimationClock, SPEED_MAX, SPEED_MIN } from './rendering/clock';
import { frameOf } from './rendering/framing';
import { Grid } from './rendering/grid';
import { OffscreenView } from './rendering/offscreen';
import type { GridInfo } from './rendering/grid';
import { CELL_COUNT } from './rendering/layout';
import type { Rect } from './rendering/layout';
import { evolutionHash, parseEvolutionHash } from './data/route';
import { lastRun, rememberRun } from './data/recent';
import { StepTimer } from './data/timing';
import type { StepTiming } from './data/timing';
import { CellOverlays } from './ui/cellOverlays';
import { Collection, DIALOG_KEYS } from './ui/collection';
import { keepFocusInDialogs } from './ui/focusTrap';
import { HelpDialog } from './ui/help';
import { HistoryStrip } from './ui/historyStrip';
import { Panel } from './ui/panel';
import { bindCanvasPointer } from './ui/pointer';
import { keyBelongsToControl, matchShortcut } from './ui/shortcuts';
import type { Command } from './ui/shortcuts';
import { StartDialog } from './ui/startDialog';
import { StatusBanner } from './ui/status';

const AMPLITUDE_MAX = 3;
const INFO_NOTICE_MS = 6000;
// The panel's time slider and readouts follow the clock this often, not every frame.
const PANEL_REFRESH_MS = 250;

/** What browser tests and bench/render.py drive; see tests/browser/. */
export interface TestHooks {
  /** True once a first nine is on show. */
  ready: boolean;
  /** Fix the time uniform and pause the clock, so a frame is reproducible. */
  setTime(t: number): void;
  renderOnce(): void;
  info(): GridInfo;
  cells(): Rect[];
  /** The clear colour of a cell, as [r, g, b] bytes. */
  background: [number, number, number];
  evolutionId: string | null;
  /** What the page shows, in plain data. */
  state(): {
    evolutionId: string | null;
    generation: number;
    latest: number | null;
    busy: string | null;
    picks: string[];
    rejects: string[];
    shown: Array<{ id: string; text: string }>;
    solo: number | null;
    playing: boolean;
  };
  /** Frames drawn since the page loaded. */
  frames: number;
  /** Timings of the latest new nines: request, compile, first frame (ms). */
  timings: StepTiming[];
  /** The shared view, and each cell camera's pose as last drawn. */
  view(): { target: number[]; position: number[]; zoom: number; moved: boolean; cameras: number[][] };
}

declare global {
  interface Window {
    __shapebreeder: TestHooks;
  }
}

const api = new ApiClient();
const status = new StatusBanner(byId('status'), () => breeding.dismissNotice());
const overlays = new CellOverlays(byId('cells'), CELL_COUNT, (cell) => breeding.toggleReject(cell));
let grid: Grid;
try {
  grid = new Grid(byId('view') as HTMLCanvasElement, overlays);
} catch (error) {
  status.error(`This browser could not start WebGL: ${error instanceof Error ? error.message : String(error)}`);
  throw error;
}

const timer = new StepTimer();
const breeding = new Breeding(api, { prepare: showModel, memory: sessionPicks(), timer });
const clock = new AnimationClock(performance.now());
let amplitude = 1;
let dirty = true;
let timingFramePending = false;
let panelRefreshed = 0;

const hooks: TestHooks = {
  ready: false,
  setTime(t) {
    clock.pause(performance.now());
    clock.setTime(t, performance.now());
    grid.uniforms.sbTime.value = clock.time(performance.now());
    refreshAnimationPanel();
    dirty = true;
  },
  renderOnce: () => renderNow(performance.now()),
  info: () => grid.info(),
  cells: () => grid.cells(),
  background: grid.background(),
  evolutionId: null,
  state() {
    const state = breeding.state;
    return {
      evolutionId: state.evolution?.id ?? null,
      generation: state.viewing,
      latest: state.evolution?.generation ?? null,
      busy: state.busy,
      picks: [...state.picks],
      rejects: [...state.rejects],
      shown: state.shown.map((individual) => ({ id: String(individual.id), text: individual.text })),
      solo: grid.soloCell,
      playing: clock.playing,
    };
  },
  frames: 0,
  timings: timer.history,
  view() {
    const pose = grid.rig.pose();
    const cameras = grid.rig.cameras.map((camera) => [...camera.position.toArray(), ...camera.quaternion.toArray(), camera.zoom]);
    return { ...pose, moved: grid.rig.moved, cameras };
  },
};
window.__shapebreeder = hooks;

const panel = new Panel({
  next: () => void breeding.next(),
  step: (count) => void breeding.step(count),
  cancel: () => breeding.cancel(),
  back: () => void breeding.back(),
  forward: () => void breeding.forward(),
  start: () => openStartDialog(),
  playPause: () => run('playPause'),
  setSpeed: (speed) => setSpeed(speed),
  setTime: (time) => {
    clock.setTime(time, performance.now());
    dirty = true;
    refreshAnimationPanel();
  },
  setAmplitude: (value) => setAmplitude(value),
  resetView: () => run('resetView'),
  frameView: () => run('frameView'),
  help: () => help.toggle(),
});
const startDialog = new StartDialog(async (params) => {
  // A new evolution runs on the model on show when the server has it.
  if (await breeding.start({ ...collection.evolutionParams(), ...params })) return null;
  const problem = breeding.state.notice?.text ?? 'The evolution could not be started.';
  breeding.dismissNotice();
  return problem;
});
startDialog.bindEscape();
const help = new HelpDialog(DIALOG_KEYS);
// Save, Gallery, Export, Models: their buttons go in the panel's slots.
const collection = new Collection({
  api,
  grid,
  breeding,
  status,
  time: () => clock.time(performance.now()),
  amplitude: () => amplitude,
  redraw: () => (dirty = true),
});
const thumbnails = new OffscreenView(grid.renderer, grid.uniforms, grid.quality.shading);
const historyStrip = new HistoryStrip(byId('history'), {
  lineage: new Lineage(api),
  draw: drawThumbnail,
  go: (id, number) => void breeding.open(id, number),
});
const gridButton = byId('grid-button');
gridButton.addEventListener('click', () => setSolo(null));

breeding.store.subscribe(onBreedingChange);
panel.showBreeding(breeding.state);
refreshAnimationPanel();

grid.rig.onChange(() => (dirty = true));
grid.onGeometry(() => frameUnlessMoved());
new ResizeObserver(() => (dirty = true)).observe(grid.canvas);
bindCanvasPointer(grid.canvas, {
  cellAt: (x, y) => grid.cellAt(x, y),
  click: (cell) => breeding.togglePick(cell),
  doubleClick: (cell) => setSolo(grid.soloCell === cell ? null : cell),
  hover: (cell) => overlays.setHover(cell),
});
window.addEventListener('keydown', onKey);
keepFocusInDialogs(document);
window.addEventListener('hashchange', () => {
  const route = parseEvolutionHash(location.hash);
  const state = breeding.state;
  if (route === null) return;
  const viewing = state.evolution !== null && state.viewing < state.evolution.generation ? state.viewing : null;
  if (route.id !== state.evolution?.id || route.generation !== viewing) void breeding.open(route.id, route.generation);
});

function onBreedingChange(state: BreedingState, previous: BreedingState): void {
  if (state.shown !== previous.shown) {
    grid.setIndividuals(state.shown);
    frameUnlessMoved();
    timer.compileDone();
    timingFramePending = true;
    hooks.ready = true;
    dirty = true;
  }
  if (state.shown !== previous.shown || state.picks !== previous.picks) {
    state.shown.forEach((individual, i) => overlays.setPicked(i, state.picks.includes(String(individual.id))));
  }
  if (state.shown !== previous.shown || state.rejects !== previous.rejects) {
    state.shown.forEach((individual, i) => overlays.setRejected(i, state.rejects.includes(String(individual.id))));
  }
  if (state.evolution !== previous.evolution && state.evolution !== null) {
    const limit = Number(state.evolution.params['max_displacement']);
    if (Number.isFinite(limit) && limit > 0) grid.uniforms.sbMaxDisplacement.value = limit;
  }
  if (state.evolution !== previous.evolution || state.viewing !== previous.viewing) void historyStrip.show(state.evolution, state.viewing);
  hooks.evolutionId = state.evolution?.id ?? null;
  if (state.evolution !== null && state.evolution !== previous.evolution) {
    rememberRun({ id: state.evolution.id, generation: state.evolution.generation });
    startDialog.offerResume(null); // this run is on show now
  }
  updateHash(state, previous);
  if (state.notice !== previous.notice || state.busy !== previous.busy) showNotice(state);
  panel.showBreeding(state);
}

/** Keep the URL naming what is on show; a new evolution is a new history entry. */
function updateHash(state: BreedingState, previous: BreedingState): void {
  const evolution = state.evolution;
  // Only when what is on show changed: while Back's hashchange loads the run the URL
  // now names, other changes (busy) would write the old run's hash back.
  if (evolution === null || (evolution === previous.evolution && state.viewing === previous.viewing)) return;
  const hash = evolutionHash(evolution.id, state.viewing < evolution.generation ? state.viewing : null);
  if (location.hash === hash) return;
  // A new entry only when the page moved to an evolution the URL does not name yet
  // (a branch, a new start): after Back or Forward the URL names it already, and a
  // push there wiped the forward entries and kept Back alternating between two runs.
  const newEvolution = previous.evolution !== null && previous.evolution.id !== evolution.id
    && parseEvolutionHash(location.hash)?.id !== evolution.id;
  if (newEvolution) history.pushState(null, '', hash);
  else history.replaceState(null, '', hash);
}

function showNotice(state: BreedingState): void {
  const notice = state.notice;
  if (notice?.kind === 'error') {
    const lost = state.evolution === null && !startDialog.isOpen;
    status.error(notice.text, lost ? { label: 'Start a new evolution', href: '/' } : undefined);
  } else if (notice?.kind === 'info') {
    status.info(notice.text, { fadeAfterMs: INFO_NOTICE_MS });
  } else if (state.busy === 'load') {
    status.info('Loading the evolution…');
  } else {
    status.clear();
  }
}

/** True after V: the next cell number marks that cell "not like this" instead of picking it. */
let markingArmed = false;

function onKey(event: KeyboardEvent): void {
  if (startDialog.isOpen || collection.isOpen) return;
  if (help.isOpen) {
    if (event.key === '?') {
      event.preventDefault();
      help.toggle();
    }
    return;
  }
  if (keyBelongsToControl(event.target, event.key)) return;
  const match = matchShortcut(event);
  if (match === null) return;
  if (event.repeat && !REPEATABLE.has(match.command)) return;
  event.preventDefault();
  // V arms the next cell number to mark "not like this" instead of picking.
  const marking = markingArmed;
  markingArmed = false;
  if (marking && match.command === 'pick') return breeding.toggleReject(match.cell ?? 0);
  if (match.command === 'reject') {
    markingArmed = !marking;
    if (markingArmed) status.info('Not like this: press the cell’s number (1–9).', { fadeAfterMs: INFO_NOTICE_MS });
    else status.clear();
    return;
  }
  run(match.command, match.cell);
}

const REPEATABLE = new Set<Command>([
  'orbitLeft', 'orbitRight', 'orbitUp', 'orbitDown', 'zoomIn', 'zoomOut',
  'timeBack', 'timeForward', 'slower', 'faster', 'amplitudeDown', 'amplitudeUp',
]); // prettier-ignore

function run(command: Command, cell = 0): void {
  const now = performance.now();
  const rig = grid.rig;
  switch (command) {
    case 'pick':
      return breeding.togglePick(cell);
    case 'solo':
      return setSolo(grid.soloCell === cell ? null : cell);
    case 'grid':
      return setSolo(null);
    case 'next':
      return void breeding.next();
    case 'step': {
      const count = panel.stepCountValue();
      if (count !== null) void breeding.step(count);
      return;
    }
    case 'back':
      return void breeding.back();
    case 'forward':
      return void breeding.forward();
    case 'start':
      return openStartDialog();
    case 'help':
      return help.toggle();
    case 'playPause':
      if (clock.playing) clock.pause(now);
      else clock.play(now);
      dirty = true;
      return refreshAnimationPanel();
    case 'timeBack':
    case 'timeForward':
      clock.pause(now);
      clock.setTime(clock.time(now) + (command === 'timeBack' ? -0.1 : 0.1), now);
      dirty = true;
      return refreshAnimationPanel();
    case 'slower':
      return setSpeed(clock.speed / 1.25);
    case 'faster':
      return setSpeed(clock.speed * 1.25);
    case 'amplitudeDown':
      return setAmplitude(amplitude - 0.1);
    case 'amplitudeUp':
      return setAmplitude(amplitude + 0.1);
    case 'orbitLeft':
      return rig.orbit(KEY_ORBIT_RADIANS, 0);
    case 'orbitRight':
      return rig.orbit(-KEY_ORBIT_RADIANS, 0);
    case 'orbitUp':
      return rig.orbit(0, KEY_ORBIT_RADIANS);
    case 'orbitDown':
      return rig.orbit(0, -KEY_ORBIT_RADIANS);
    case 'zoomIn':
      return rig.zoom(KEY_ZOOM_FACTOR);
    case 'zoomOut':
      return rig.zoom(1 / KEY_ZOOM_FACTOR);
    case 'resetView':
      rig.reset();
      return frameNine();
    case 'frameView':
      return frameNine();
    case 'save':
    case 'exportShader':
    case 'downloadMesh':
    case 'gallery':
    case 'loadPerturbation':
    case 'models':
    case 'loadModel':
    case 'shareModel':
      return collection.run(command);
  }
}

/** Fit the shared view to where all nine reach over the loop (rendering/framing.ts). */
function frameNine(): void {
  const { low, high } = frameOf(breeding.state.shown.map((individual) => individual.extent), grid.modelBox(), amplitude);
  grid.rig.frame(low, high);
  dirty = true;
}

// The history's pictures are all taken at one moment of the loop, from the first view's side.
const THUMBNAIL_TIME = 1;
const THUMBNAIL_SIDE = new Vector3(0.25, 0.2, 1).normalize();

/** One individual alone, framed to where it reaches, into a history tile (ui/historyStrip.ts). */
function drawThumbnail(canvas: HTMLCanvasElement, individual: Individual): void {
  const model = collection.models.current;
  if (model === null) return;
  const { centre, radius } = frameOf([individual.extent], grid.modelBox(), 1);
  const camera = new PerspectiveCamera(FIELD_OF_VIEW, 1, 0.1, 1000);
  const target = new Vector3(...centre);
  camera.position.copy(target).addScaledVector(THUMBNAIL_SIDE, framingDistance(radius, FIELD_OF_VIEW));
  camera.lookAt(target);
  const time = grid.uniforms.sbTime.value;
  const amplitudeNow = grid.uniforms.sbAmplitude.value;
  grid.uniforms.sbTime.value = THUMBNAIL_TIME;
  grid.uniforms.sbAmplitude.value = 1;
  thumbnails.draw(canvas, model.geometry, individual.glsl, camera);
  grid.uniforms.sbTime.value = time;
  grid.uniforms.sbAmplitude.value = amplitudeNow;
}

/** A new nine or model is framed, unless the person has turned or zoomed since the last fit. */
function frameUnlessMoved(): void {
  if (!grid.rig.moved) frameNine();
}

function setSolo(cell: number | null): void {
  grid.setSolo(cell);
  gridButton.hidden = cell === null;
  document.body.classList.toggle('solo', cell !== null);
  dirty = true;
}

function setSpeed(speed: number): void {
  clock.setSpeed(Math.min(SPEED_MAX, Math.max(SPEED_MIN, speed)), performance.now());
  refreshAnimationPanel();
}

function setAmplitude(value: number): void {
  amplitude = Math.round(Math.min(AMPLITUDE_MAX, Math.max(0, value)) * 100) / 100;
  grid.uniforms.sbAmplitude.value = amplitude;
  dirty = true;
  refreshAnimationPanel();
}

function refreshAnimationPanel(now = performance.now()): void {
  panelRefreshed = now;
  panel.showAnimation({ playing: clock.playing, speed: clock.speed, time: clock.time(now), amplitude });
}

function openStartDialog(): void {
  const state = breeding.state;
  if (state.busy !== null) return;
  startDialog.open(state.evolution?.params ?? null, state.evolution !== null);
}

function renderNow(now: number): void {
  grid.uniforms.sbTime.value = clock.time(now);
  grid.render(now);
  dirty = false;
  hooks.frames++;
  if (timingFramePending) {
    timingFramePending = false;
    // The next animation frame comes once this one is presented.
    requestAnimationFrame(() => timer.frameDone());
  }
}

function frame(now: number): void {
  if (grid.poll(now)) dirty = true;
  // A frame that keeps a slow (software) GPU busy holds up the page's main thread for
  // about a frame, and a response needs several tasks there; so while a request runs
  // the clock alone draws no frames (the camera still does).
  if (clock.playing && breeding.state.busy === null) dirty = true;
  if (dirty && hooks.ready) renderNow(now);
  if (clock.playing && now - panelRefreshed > PANEL_REFRESH_MS) refreshAnimationPanel(now);
  requestAnimationFrame(frame);
}

/** The evolution's model, unless the person chose another (ui/collection.ts, modelStage.ts). */
function showModel(evolution: Evolution): Promise<void> {
  return collection.models.prepare(evolution);
}

/** Picks kept per tab in sessionStorage, so a reload keeps them. */
function sessionPicks(): PickMemory {
  const key = (id: string, generation: number) => `shapebreeder:picks:${id}:${generation}`;
  return {
    get(id, generation) {
      try {
        const value = JSON.parse(sessionStorage.getItem(key(id, generation)) ?? 'null') as unknown;
        return Array.isArray(value) ? value.map(String) : null;
      } catch {
        return null;
      }
    },
    set(id, generation, picks) {
      try {
        sessionStorage.setItem(key(id, generation), JSON.stringify(picks));
      } catch {
        // Storage full or refused: picks then last as long as the page.
      }
    },
  };
}

function byId(id: string): HTMLElement {
  const element = document.getElementById(id);
  if (element === null) throw new Error(`index.html has no #${id}`);
  return element;
}

const route = parseEvolutionHash(location.hash);
if (route === null) {
  startDialog.open(null, false);
  const last = lastRun();
  if (last !== null) startDialog.offerResume(`(generation ${last.generation})`, () => void breeding.open(last.id, null));
} else {
  void breeding.open(route.id, route.generation);
}
requestAnimationFrame(frame);
