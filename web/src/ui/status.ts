// One line of status over the grid: progress while loading, and readable errors.

/** A link offered with an error, such as "Start a new evolution". */
export interface StatusAction {
  label: string;
  href: string;
}

export class StatusBanner {
  constructor(private readonly element: HTMLElement) {}

  info(message: string): void {
    this.show(message, 'info');
  }

  error(message: string, action?: StatusAction): void {
    this.show(message, 'error', action);
  }

  clear(): void {
    this.element.hidden = true;
    this.element.replaceChildren();
  }

  private show(message: string, kind: 'info' | 'error', action?: StatusAction): void {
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
    this.element.dataset['kind'] = kind;
    this.element.setAttribute('role', kind === 'error' ? 'alert' : 'status');
    this.element.hidden = false;
  }
}
