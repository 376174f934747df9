// This browser's localStorage, or null where it is refused (a privacy setting, a
// sandboxed frame): what is kept there then lasts as long as the page.

export function safeLocalStorage(): Storage | null {
  try {
    return window.localStorage;
  } catch {
    return null;
  }
}
