// How long a new nine takes to reach the screen, in phases: the request (from the
// person's "Next generation" to the parsed response), the shader compile, and the
// first frame. Marks are also left in the Performance timeline, named `sb:*`.

export interface StepTiming {
  /** Milliseconds from the action to the server's parsed answer (all requests). */
  request: number;
  /** Milliseconds compiling the nine programs. */
  compile: number;
  /** Milliseconds from compiled to the first frame drawn and presented. */
  frame: number;
  total: number;
}

const HISTORY = 50;

export class StepTimer {
  /** The most recent timings, oldest first. */
  readonly history: StepTiming[] = [];
  private started: number | null = null;
  private responded: number | null = null;
  private compiled: number | null = null;

  constructor(private readonly now: () => number = () => performance.now()) {}

  start(): void {
    this.started = this.mark('sb:step-start');
    this.responded = this.compiled = null;
  }

  response(): void {
    if (this.started !== null) this.responded = this.mark('sb:step-response');
  }

  compileDone(): void {
    if (this.responded !== null) this.compiled = this.mark('sb:step-compiled');
  }

  /** The first frame of the new nine is on screen; returns the finished timing. */
  frameDone(): StepTiming | null {
    if (this.started === null || this.responded === null || this.compiled === null) return null;
    const end = this.mark('sb:step-frame');
    const timing = {
      request: this.responded - this.started,
      compile: this.compiled - this.responded,
      frame: end - this.compiled,
      total: end - this.started,
    };
    this.history.push(timing);
    if (this.history.length > HISTORY) this.history.shift();
    this.started = this.responded = this.compiled = null;
    return timing;
  }

  /** Forget a measurement that will not end in a new nine (an error, a cancel). */
  abandon(): void {
    this.started = this.responded = this.compiled = null;
  }

  private mark(name: string): number {
    const time = this.now();
    if (typeof performance !== 'undefined' && typeof performance.mark === 'function') {
      performance.mark(name, { startTime: time });
    }
    return time;
  }
}
