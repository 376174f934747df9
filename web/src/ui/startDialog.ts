// "Start evolution": the GA's parameters in a modal dialog (index.html's
// #start-dialog), with the server's names, ranges and defaults
// (shapebreeder/evolution/params.py). The server checks them again and its
// message is shown here when it refuses.

type Start = (params: Record<string, unknown>) => Promise<string | null>;

const INTEGER_FIELDS = ['population', 'height_limit', 'tournament'] as const;
const NUMBER_FIELDS = ['crossover', 'mutation', 'max_displacement'] as const;
const CHOICE_FIELDS = ['mode', 'fitness'] as const;

export class StartDialog {
  private readonly dialog: HTMLDialogElement;
  private readonly form: HTMLFormElement;
  private readonly error: HTMLElement;
  private readonly submit: HTMLButtonElement;
  private readonly cancel: HTMLButtonElement;

  /** `start` resolves to null when the evolution is on show, else the reason it is not. */
  constructor(private readonly start: Start) {
    this.dialog = byId('start-dialog') as HTMLDialogElement;
    this.form = byId('start-form') as HTMLFormElement;
    this.error = byId('start-error');
    this.submit = byId('start-submit') as HTMLButtonElement;
    this.cancel = byId('start-cancel') as HTMLButtonElement;
    this.form.addEventListener('submit', (event) => {
      event.preventDefault();
      void this.send();
    });
    this.cancel.addEventListener('click', () => this.close());
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  /**
   * Offer to go on with the run this browser last had on show (`about` says which),
   * or stop offering (null). Choosing it closes the dialog, cancellable or not.
   */
  offerResume(about: string | null, resume: () => void = () => undefined): void {
    const line = byId('start-resume');
    line.hidden = about === null;
    byId('start-resume-about').textContent = about ?? '';
    (byId('start-resume-button') as HTMLButtonElement).onclick = () => {
      this.dialog.close();
      resume();
    };
  }

  /**
   * Open with the fields set from `params` (the current evolution's, so a new run
   * starts like the last; the seed is left blank for a fresh one). `cancellable`
   * is false when there is nothing behind the dialog to go back to.
   */
  open(params: Record<string, unknown> | null, cancellable: boolean): void {
    if (params !== null) this.fill(params);
    this.field('seed').value = '';
    this.error.hidden = true;
    this.cancel.hidden = !cancellable;
    this.dialog.dataset['cancellable'] = String(cancellable);
    if (!this.dialog.open) this.dialog.showModal();
    this.submit.focus();
  }

  close(): void {
    if (this.dialog.dataset['cancellable'] === 'true') this.dialog.close();
  }

  /** Escape closes the dialog only when there is an evolution behind it. */
  bindEscape(): void {
    this.dialog.addEventListener('cancel', (event) => {
      if (this.dialog.dataset['cancellable'] !== 'true') event.preventDefault();
    });
  }

  /** The parameters as the server takes them (omitting a blank seed). */
  params(): Record<string, unknown> {
    const params: Record<string, unknown> = {};
    for (const name of INTEGER_FIELDS) params[name] = Math.round(Number(this.field(name).value));
    for (const name of NUMBER_FIELDS) params[name] = Number(this.field(name).value);
    for (const name of CHOICE_FIELDS) params[name] = this.field(name).value;
    params['init_depth'] = [Number(this.field('depth_min').value), Number(this.field('depth_max').value)];
    const seed = this.field('seed').value.trim();
    if (seed !== '') params['seed'] = Number(seed);
    return params;
  }

  private async send(): Promise<void> {
    if (!this.form.reportValidity()) return;
    const min = Number(this.field('depth_min').value);
    const max = Number(this.field('depth_max').value);
    if (min > max) return this.showError(`The initial depth's minimum (${min}) is more than its maximum (${max}).`);
    this.submit.disabled = true;
    this.submit.textContent = 'Starting…';
    this.error.hidden = true;
    try {
      const problem = await this.start(this.params());
      if (problem === null) this.dialog.close();
      else this.showError(problem);
    } finally {
      this.submit.disabled = false;
      this.submit.textContent = 'Start evolution';
    }
  }

  private showError(message: string): void {
    this.error.textContent = message;
    this.error.hidden = false;
  }

  private fill(params: Record<string, unknown>): void {
    for (const name of [...INTEGER_FIELDS, ...NUMBER_FIELDS, ...CHOICE_FIELDS]) {
      const value = params[name];
      if (typeof value === 'number' || typeof value === 'string') this.field(name).value = String(value);
    }
    const depth = params['init_depth'];
    if (Array.isArray(depth) && depth.length === 2) {
      this.field('depth_min').value = String(depth[0]);
      this.field('depth_max').value = String(depth[1]);
    }
  }

  private field(name: string): HTMLInputElement | HTMLSelectElement {
    const field = this.form.elements.namedItem(name);
    if (!(field instanceof HTMLInputElement || field instanceof HTMLSelectElement)) {
      throw new Error(`#start-form has no field ${name}`);
    }
    return field;
  }
}

function byId(id: string): HTMLElement {
  const element = document.getElementById(id);
  if (element === null) throw new Error(`index.html has no #${id}`);
  return element;
}
