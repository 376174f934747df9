// "Save": the picked shape to the public gallery, with a name and an optional note.
// Shows the thumbnail that will be sent and what the shape is; the server's message
// is shown here when it refuses.
import type { Individual } from '../data/api';
import { button, el, modal } from './dom';

/**
 * Control, format and private-use characters but tab, newline, the joiners and the
 * direction marks, line and paragraph separators, and noncharacters (the server's
 * rule, api/schemas.py).
 */
const INVISIBLE = /(?![\t\n\u200c\u200d\u200e\u200f\u061c])[\p{Cc}\p{Cf}\p{Co}\p{Zl}\p{Zp}\p{Noncharacter_Code_Point}]/u;

export interface SaveRequest {
  individual: Individual;
  /** The thumbnail PNG that will be sent, as a data: URL. */
  thumbnail: string;
  modelName: string;
  /** The saved perturbation it was seeded from, if any. */
  parent: { id: number; name: string | null } | null;
}

/** Resolves to null when saved, else the reason it was not. */
type Save = (name: string, note: string) => Promise<string | null>;

export const NAME_MAX = 100;
export const NOTE_MAX = 1000;

export class SaveDialog {
  private readonly dialog: HTMLDialogElement;
  private readonly form: HTMLFormElement;
  private readonly image: HTMLImageElement;
  private readonly equation: HTMLElement;
  private readonly about: HTMLElement;
  private readonly name: HTMLInputElement;
  private readonly note: HTMLTextAreaElement;
  private readonly error: HTMLElement;
  private readonly submit: HTMLButtonElement;
  private save: Save = async () => 'nothing to save';

  constructor() {
    const { dialog, body } = modal('save-dialog', 'Save to the gallery', 'save-dialog');
    this.dialog = dialog;
    this.image = el('img', { className: 'save-thumbnail', attrs: { alt: 'Thumbnail of the picked shape', width: 160, height: 160 } });
    this.equation = el('code', { className: 'equation' });
    this.about = el('p', { className: 'hint' });
    this.name = el('input', {
      attrs: { id: 'save-name', name: 'name', type: 'text', required: true, maxlength: NAME_MAX, autocomplete: 'off', placeholder: 'e.g. Melting in the wind' },
    });
    this.note = el('textarea', { attrs: { id: 'save-note', name: 'note', rows: 3, maxlength: NOTE_MAX, placeholder: 'Optional' } });
    this.error = el('p', { className: 'form-error', attrs: { role: 'alert' } });
    this.error.hidden = true;
    this.submit = el('button', { className: 'primary', attrs: { type: 'submit' } }, 'Save');
    this.form = el(
      'form',
      { className: 'save-form' },
      el('div', { className: 'save-layout' },
        this.image,
        el('div', { className: 'save-fields' },
          el('label', { attrs: { for: 'save-name' } }, 'Name'),
          this.name,
          el('label', { attrs: { for: 'save-note' } }, 'Note'),
          this.note,
          this.equation,
          this.about,
        ),
      ),
      this.error,
      el('div', { className: 'dialog-buttons' }, button('Cancel', () => this.dialog.close()), this.submit),
    ); // prettier-ignore
    this.form.addEventListener('submit', (event) => {
      event.preventDefault();
      void this.send();
    });
    body.append(this.form);
  }

  get isOpen(): boolean {
    return this.dialog.open;
  }

  open(request: SaveRequest, save: Save): void {
    this.save = save;
    this.image.src = request.thumbnail;
    this.equation.textContent = request.individual.text;
    this.equation.title = request.individual.text;
    const lineage = request.parent === null ? '' : ` Seeded from #${request.parent.id}${request.parent.name ? ` “${request.parent.name}”` : ''}.`;
    this.about.textContent = `On ${request.modelName}. Anyone can see what is in the gallery; only this browser can delete it.${lineage}`;
    this.error.hidden = true;
    this.submit.disabled = false;
    this.dialog.showModal();
    this.name.select();
    this.name.focus();
  }

  close(): void {
    this.dialog.close();
  }

  private async send(): Promise<void> {
    if (!this.form.reportValidity()) return;
    const name = this.name.value.trim();
    if (name === '') {
      this.showError('Give it a name.');
      return;
    }
    // The server's rule (schemas.clean_label), said in words before it says it in a 422.
    for (const [label, text] of [['name', name], ['note', this.note.value.trim()]] as const) {
      if (INVISIBLE.test(text)) {
        this.showError(`The ${label} holds an invisible character (such as a zero-width space or a direction override): take it out.`);
        return;
      }
    }
    this.submit.disabled = true;
    this.submit.textContent = 'Saving…';
    this.error.hidden = true;
    try {
      const problem = await this.save(name, this.note.value.trim());
      if (problem === null) {
        this.name.value = '';
        this.note.value = '';
        this.dialog.close();
      } else {
        this.showError(problem);
      }
    } finally {
      this.submit.disabled = false;
      this.submit.textContent = 'Save';
    }
  }

  private showError(message: string): void {
    this.error.textContent = message;
    this.error.hidden = false;
  }
}
