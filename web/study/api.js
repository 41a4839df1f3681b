// The study pages' helpers, on the dashboard's one REST client (dash/rest.js: JSON in/out,
// Bearer token, ApiError with the status and the server's message) and its token storage
// (dash/token.js: this tab's sessionStorage, #token=… taken once from the address).
import { ApiError, Rest } from '../dash/rest.js';
import { getToken, storeToken, takeTokenFromHash } from '../dash/token.js';

export { ApiError };

export async function api(path, { method = 'GET', body, token } = {}) {
  return new Rest(() => token || '').request(path, { method, json: body });
}

// Downloads an authenticated resource as a file.
export async function downloadAuthenticated(path, token, filename) {
  saveBlob(await new Rest(() => token || '').blob(path), filename);
}

export function saveBlob(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

// The operator token: from the URL fragment (#token=…, then removed from the address bar),
// else what this tab stored before.
export function operatorToken() {
  const fromHash = takeTokenFromHash();
  if (fromHash) {
    storeToken(fromHash);
    return fromHash;
  }
  return getToken();
}

export function setOperatorToken(token) { storeToken(token); }

export function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') node.className = v;
    else if (k.startsWith('on')) node.addEventListener(k.slice(2), v);
    else node.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined) node.append(c instanceof Node ? c : String(c));
  return node;
}
