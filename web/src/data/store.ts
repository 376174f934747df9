// A whole state store in a few lines (after zustand's vanilla store): one object,
// replaced on every change, and listeners told the new state and the one before.

export type Listener<S> = (state: S, previous: S) => void;

export interface Store<S> {
  getState(): S;
  /** Merge `partial` (or what `update` returns) into a new state; tell the listeners. */
  setState(partial: Partial<S> | ((state: S) => Partial<S>)): void;
  /** Call `listener` after every change; returns the function that stops it. */
  subscribe(listener: Listener<S>): () => void;
}

export function createStore<S extends object>(initial: S): Store<S> {
  let state = initial;
  const listeners = new Set<Listener<S>>();
  return {
    getState: () => state,
    setState(partial) {
      const previous = state;
      const change = typeof partial === 'function' ? partial(state) : partial;
      state = { ...state, ...change };
      for (const listener of listeners) listener(state, previous);
    },
    subscribe(listener) {
      listeners.add(listener);
      return () => listeners.delete(listener);
    },
  };
}
