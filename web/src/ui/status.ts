// One line of status over the grid: progress while loading, and readable errors.

export class StatusBanner {
  constructor(private readonly element: HTMLElement) {}

  info(message: string): void {
    this.show(message, 'info');
  }

  error(message: string): void {
    this.show(message, 'error');
  }

  clear(): void {
    this.element.hidden = true;
    this.element.textContent = '';
  }

  private show(message: string, kind: 'info' | 'error'): void {
    this.element.textContent = message;
    this.element.dataset['kind'] = kind;
    this.element.setAttribute('role', kind === 'error' ? 'alert' : 'status');
    this.element.hidden = false;
  }
}
