// Whether each cell drew anything at all, from WebGL2 occlusion queries around the
// cell's draw: the answer comes a frame or two later and is read without waiting,
// so unlike reading pixels back it never stalls the GPU. Checked at most every
// MIN_INTERVAL_MS, and again whenever the nine change.
//
//   if (check.begin(now)) { check.beginCell(i); draw(i); check.endCell(); check.end(); }
//   const visible = check.poll(now);   // later: [true, false, null, …] or null

const MIN_INTERVAL_MS = 500;
// An answer this late is given up on (a lost context, a driver that never answers),
// so one lost check cannot stop all later ones.
const GIVE_UP_MS = 5000;

export class VisibilityCheck {
  private readonly queries: Array<WebGLQuery | null>;
  private readonly issued: boolean[];
  private active = false;
  private pending = false;
  private epoch = 0;
  private pendingEpoch = 0;
  private lastCheck = -Infinity;
  /** A frame was drawn without a check since the last one. */
  private unchecked = true;

  constructor(
    private readonly gl: WebGL2RenderingContext,
    count: number,
  ) {
    this.queries = Array.from({ length: count }, () => gl.createQuery());
    this.issued = Array.from({ length: count }, () => false);
  }

  /** Forget any answer on the way (the cells changed) and check on the next frame. */
  reset(): void {
    this.epoch++;
    this.lastCheck = -Infinity;
    this.unchecked = true;
  }

  /** Whether this frame is checked; call once before drawing the cells. */
  begin(now: number): boolean {
    if (this.pending || now - this.lastCheck < MIN_INTERVAL_MS) {
      this.unchecked = true;
      return false;
    }
    this.issued.fill(false);
    this.active = true;
    this.lastCheck = now;
    return true;
  }

  beginCell(index: number): void {
    const query = this.queries[index];
    if (!this.active || query === null || query === undefined) return;
    this.gl.beginQuery(this.gl.ANY_SAMPLES_PASSED, query);
    this.issued[index] = true;
  }

  endCell(): void {
    if (this.active) this.gl.endQuery(this.gl.ANY_SAMPLES_PASSED);
  }

  end(): void {
    if (!this.active) return;
    this.active = false;
    this.pending = this.issued.some(Boolean);
    this.pendingEpoch = this.epoch;
    this.unchecked = false;
  }

  /** Per cell: drew something, drew nothing, or null (not checked); null until answered. */
  poll(now: number): Array<boolean | null> | null {
    if (!this.pending) return null;
    if (now - this.lastCheck > GIVE_UP_MS) {
      this.pending = false;
      this.unchecked = true;
      return null;
    }
    const gl = this.gl;
    for (let i = 0; i < this.queries.length; i++) {
      if (this.issued[i] && gl.getQueryParameter(this.queries[i]!, gl.QUERY_RESULT_AVAILABLE) !== true) return null;
    }
    this.pending = false;
    const results = this.queries.map((query, i) =>
      this.issued[i] ? Boolean(gl.getQueryParameter(query!, gl.QUERY_RESULT)) : null,
    );
    return this.pendingEpoch === this.epoch ? results : null;
  }

  /** True when a frame should be drawn to check again (something changed since). */
  wantsFrame(now: number): boolean {
    return !this.pending && this.unchecked && now - this.lastCheck >= MIN_INTERVAL_MS;
  }
}
