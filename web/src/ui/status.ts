// One line of status over the grid: progress while loading, notices, and readable
// errors (which stay until dismissed or replaced).

/** A link offered with an error, such as "Start a new evolution". */
export interface StatusAction {
  label: string;
  href: string;
}

export class StatusBanner {
  private timer: number | undefined;

  /** `onDismiss` runs when the message goes: closed by the person, or faded. */
  constructor(
    private readonly element: HTMLElement,
    private readonly onDismiss: () => void = () => undefined,
  ) {}

  info(message: string, options: { fadeAfterMs?: number } = {}): void {
    this.show(message, 'info');
    if (options.fadeAfterMs !== undefined) {
      this.timer = window.setTimeout(() => {
        this.clear();
        this.onDismiss();
      }, options.fadeAfterMs);
    }
  }

  error(message: string, action?: StatusAction): void {
    this.show(message, 'error', action);
  }

  clear(): void {
    window.clearTimeout(this.timer);
    this.element.hidden = true;
    this.element.replaceChildren();
  }

  private show(message: string, kind: 'info' | 'error', action?: StatusAction): void {
    window.clearTimeout(this.timer);
    const text = document.createElement('span');
    text.className = 'status-message';
    text.textContent = message;
    this.element.replaceChildren(text);
    if (action !== undefined) {
      const link = document.createElement('a');
      link.className = 'status-action';
      link.href = action.href;
      link.textContent = action.label;
      this.element.append(' ', link);
    }
    const close = document.createElement('button');
    close.type = 'button';
    close.className = 'status-close';
    close.textContent = '×';
    close.setAttribute('aria-label', 'Dismiss this message');
    close.addEventListener('click', () => {
      this.clear();
      this.onDismiss();
    });
    this.element.append(close);
    this.element.dataset['kind'] = kind;
    this.element.setAttribute('role', kind === 'error' ? 'alert' : 'status');
    this.element.hidden = false;
  }
}
