// The operator token: asked once, kept in this tab's sessionStorage (the same key the study
// pages use), checked against /api/auth; listeners hear when it changes.
const KEY = 'startle.operator_token';
const listeners = new Set();

export function getToken() { return sessionStorage.getItem(KEY) || ''; }

export function onTokenChange(fn) { listeners.add(fn); }

function notify() { for (const fn of listeners) fn(getToken()); }

// Returns true when the server accepts `token`; stores it then.
export async function setToken(token) {
  const res = await fetch('/api/auth', { headers: { Authorization: `Bearer ${token}` }, cache: 'no-store' });
  if (!res.ok) return false;
  sessionStorage.setItem(KEY, token);
  notify();
  return true;
}

// Keeps `token` for this tab without asking the server (the study pages check it on first use).
export function storeToken(token) {
  sessionStorage.setItem(KEY, token);
  notify();
}

export function clearToken() {
  sessionStorage.removeItem(KEY);
  notify();
}

// A token passed as #token=… is taken once and removed from the address bar.
export function takeTokenFromHash() {
  const hash = new URLSearchParams(location.hash.slice(1));
  const t = hash.get('token');
  if (!t) return null;
  hash.delete('token');
  history.replaceState(null, '', location.pathname + location.search + (hash.toString() ? `#${hash}` : ''));
  return t;
}
