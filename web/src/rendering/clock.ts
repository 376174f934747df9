// The animation clock: the time uniform that all nine cells share. It loops over the
// interval the GA samples t on ([-10, 10], see shapebreeder/evolution/samples.py),
// so what moves on screen is what the fitness measured.

export const TIME_MIN = -10;
export const TIME_MAX = 10;
export const SPEED_MIN = 0.1;
export const SPEED_MAX = 4;

export class AnimationClock {
  playing = true;
  speed = 1;
  /** The time at `since`, in seconds of animation. */
  private base: number;
  private since: number;

  constructor(now: number, time = 0) {
    this.base = time;
    this.since = now;
  }

  /** The animation time at `now` (milliseconds, as performance.now()). */
  time(now: number): number {
    if (!this.playing) return this.base;
    return wrapTime(this.base + ((now - this.since) / 1000) * this.speed);
  }

  play(now: number): void {
    if (this.playing) return;
    this.since = now;
    this.playing = true;
  }

  pause(now: number): void {
    if (!this.playing) return;
    this.base = this.time(now);
    this.playing = false;
  }

  setTime(time: number, now: number): void {
    this.base = wrapTime(time);
    this.since = now;
  }

  setSpeed(speed: number, now: number): void {
    this.base = this.time(now);
    this.since = now;
    this.speed = Math.min(SPEED_MAX, Math.max(SPEED_MIN, speed));
  }
}

/** `time` folded into [TIME_MIN, TIME_MAX); TIME_MAX itself stays (a slider's end). */
export function wrapTime(time: number): number {
  if (time >= TIME_MIN && time <= TIME_MAX) return time;
  const span = TIME_MAX - TIME_MIN;
  return TIME_MIN + ((((time - TIME_MIN) % span) + span) % span);
}
