// The control panel (index.html's #panel): shows the breeding state and the
// animation settings, and turns clicks into the page's actions. It holds no state
// of its own beyond what it last drew.
import { whyNotBreed } from '../data/breeding';
import type { BreedingState } from '../data/breeding';

export interface PanelActions {
  next(): void;
  step(count: number): void;
  cancel(): void;
  back(): void;
  forward(): void;
  start(): void;
  playPause(): void;
  setSpeed(speed: number): void;
  setTime(time: number): void;
  setAmplitude(amplitude: number): void;
  resetView(): void;
  frameView(): void;
  help(): void;
}

export interface AnimationView {
  playing: boolean;
  speed: number;
  time: number;
  amplitude: number;
}

export class Panel {
  private readonly root: HTMLElement;
  private readonly generation: HTMLOutputElement;
  private readonly generationNote: HTMLElement;
  private readonly busy: HTMLElement;
  private readonly next: HTMLButtonElement;
  private readonly stepForm: HTMLFormElement;
  private readonly stepCount: HTMLInputElement;
  private readonly step: HTMLButtonElement;
  private readonly progress: HTMLElement;
  private readonly progressBar: HTMLProgressElement;
  private readonly progressText: HTMLElement;
  private readonly cancel: HTMLButtonElement;
  private readonly pickHint: HTMLElement;
  private readonly back: HTMLButtonElement;
  private readonly forward: HTMLButtonElement;
  private readonly start: HTMLButtonElement;
  private readonly play: HTMLButtonElement;
  private readonly sliders: Record<'speed' | 'time' | 'amplitude', { input: HTMLInputElement; output: HTMLOutputElement }>;

  constructor(actions: PanelActions) {
    this.root = byId('panel');
    this.generation = byId('generation') as HTMLOutputElement;
    this.generationNote = byId('generation-note');
    this.busy = byId('busy');
    this.next = byId('next') as HTMLButtonElement;
    this.stepForm = byId('step-form') as HTMLFormElement;
    this.stepCount = byId('step-count') as HTMLInputElement;
    this.step = byId('step') as HTMLButtonElement;
    this.progress = byId('progress');
    this.progressBar = byId('progress-bar') as HTMLProgressElement;
    this.progressText = byId('progress-text');
    this.cancel = byId('cancel') as HTMLButtonElement;
    this.pickHint = byId('pick-hint');
    this.back = byId('back') as HTMLButtonElement;
    this.forward = byId('forward') as HTMLButtonElement;
    this.start = byId('start') as HTMLButtonElement;
    this.play = byId('play') as HTMLButtonElement;
    const slider = (name: string) => ({
      input: byId(name) as HTMLInputElement,
      output: byId(`${name}-value`) as HTMLOutputElement,
    });
    this.sliders = { speed: slider('speed'), time: slider('time'), amplitude: slider('amplitude') };

    this.next.addEventListener('click', () => actions.next());
    this.stepForm.addEventListener('submit', (event) => {
      event.preventDefault();
      const count = this.stepCountValue();
      if (count !== null) actions.step(count);
    });
    this.cancel.addEventListener('click', () => actions.cancel());
    this.back.addEventListener('click', () => actions.back());
    this.forward.addEventListener('click', () => actions.forward());
    this.start.addEventListener('click', () => actions.start());
    this.play.addEventListener('click', () => actions.playPause());
    byId('reset-view').addEventListener('click', () => actions.resetView());
    byId('frame-view').addEventListener('click', () => actions.frameView());
    byId('help-button').addEventListener('click', () => actions.help());
    this.sliders.speed.input.addEventListener('input', () => actions.setSpeed(Number(this.sliders.speed.input.value)));
    this.sliders.time.input.addEventListener('input', () => actions.setTime(Number(this.sliders.time.input.value)));
    this.sliders.amplitude.input.addEventListener('input', () =>
      actions.setAmplitude(Number(this.sliders.amplitude.input.value)),
    );
  }

  /** The count in the box, or null (and the browser says why) when it is not 1–1,000. */
  stepCountValue(): number | null {
    if (!this.stepCount.reportValidity()) return null;
    return Number(this.stepCount.value);
  }

  showBreeding(state: BreedingState): void {
    const { evolution, viewing, busy, progress, picks } = state;
    this.generation.value = evolution === null ? '–' : String(viewing);
    const inPast = evolution !== null && viewing < evolution.generation;
    this.generationNote.hidden = !inPast;
    if (inPast) {
      this.generationNote.textContent = `Back in the history; the latest is ${evolution.generation}. Breeding from here starts a branch.`;
    }
    this.busy.hidden = busy === null;
    this.root.setAttribute('aria-busy', String(busy !== null));
    document.body.classList.toggle('busy', busy !== null);

    const reason = whyNotBreed(state);
    for (const button of [this.next, this.step]) {
      button.disabled = reason !== null;
      button.title = reason ?? '';
    }
    this.next.title ||= 'Breed the next nine from the picks (Enter)';
    this.step.title ||= 'Step that many generations from the same picks (Shift+Enter)';
    this.stepCount.disabled = busy !== null;
    this.pickHint.textContent = hintFor(state, reason);
    this.pickHint.classList.toggle('ready', reason === null);

    this.back.disabled = evolution === null || busy !== null || viewing <= 0;
    this.back.title = viewing <= 0 ? 'This is the first generation' : 'Back to the previous generation (Backspace or B)';
    this.forward.disabled = evolution === null || busy !== null || !inPast;
    this.forward.title = inPast ? 'Forward to the next generation (F)' : 'This is the latest generation';
    this.start.disabled = busy !== null;

    this.progress.hidden = progress === null;
    if (progress !== null) {
      this.progressBar.max = progress.total;
      this.progressBar.value = progress.done;
      this.progressText.textContent = `${progress.done} of ${progress.total} generations`;
      this.cancel.disabled = state.cancelling;
      this.cancel.textContent = state.cancelling ? 'Stopping…' : 'Cancel';
    }
  }

  showAnimation(view: AnimationView): void {
    this.play.textContent = view.playing ? 'Pause' : 'Play';
    this.play.title = view.playing ? 'Pause the animation (Space)' : 'Play the animation (Space)';
    this.setSlider('speed', view.speed, `${view.speed.toFixed(2)}×`);
    this.setSlider('time', view.time, `${view.time.toFixed(1)} s`);
    this.setSlider('amplitude', view.amplitude, `${view.amplitude.toFixed(2)}×`);
  }

  private setSlider(name: 'speed' | 'time' | 'amplitude', value: number, text: string): void {
    const { input, output } = this.sliders[name];
    // Leave a slider being dragged alone; it is the source of the value.
    if (document.activeElement !== input || !input.matches(':active')) input.value = String(value);
    if (output.value !== text) output.value = text;
  }
}

function hintFor(state: BreedingState, reason: string | null): string {
  if (state.busy === 'step' && state.progress !== null) return 'Stepping… Cancel stops after the current request.';
  if (state.busy !== null) return 'Working…';
  if (reason !== null) return reason;
  const n = state.picks.length;
  const marked = state.rejects.length;
  const away = marked === 0 ? '' : `, away from the ${marked === 1 ? 'one' : marked} marked not like this`;
  return `${n} picked. Enter breeds the next nine from ${n === 1 ? 'it' : 'them'}${away}; picks stay picked.`;
}

function byId(id: string): HTMLElement {
  const element = document.getElementById(id);
  if (element === null) throw new Error(`index.html has no #${id}`);
  return element;
}
