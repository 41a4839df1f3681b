// REST client for the startle API: JSON in/out, the operator token as a Bearer header, server
// errors as ApiError carrying the HTTP status and the server's message.
export class ApiError extends Error {
  constructor(status, message, detail) { super(message); this.status = status; this.detail = detail; }
}

export class Rest {
  constructor(tokenSource) { this.tokenSource = tokenSource; }

  headers(extra = {}) {
    const token = this.tokenSource();
    return token ? { ...extra, Authorization: `Bearer ${token}` } : extra;
  }

  async request(path, { method = 'GET', json, body, headers = {} } = {}) {
    const h = this.headers(headers);
    if (json !== undefined) h['Content-Type'] = 'application/json';
    const res = await fetch(path, { method, headers: h, cache: 'no-store',
      body: json !== undefined ? JSON.stringify(json) : body });
    const text = await res.text();
    let data = null;
    try { data = text ? JSON.parse(text) : null; } catch { data = text; }
    if (!res.ok) throw new ApiError(res.status, (data && data.error) || `HTTP ${res.status}`, data && data.detail);
    return data;
  }

  // A binary resource (an export, a media file) as a Blob; a refusal is an ApiError as above.
  async blob(path) {
    const res = await fetch(path, { headers: this.headers(), cache: 'no-store' });
    if (res.ok) return res.blob();
    const text = await res.text();
    let data = null;
    try { data = text ? JSON.parse(text) : null; } catch { data = null; }
    throw new ApiError(res.status, (data && data.error) || `HTTP ${res.status}`, data && data.detail);
  }

  get(path) { return this.request(path); }
  post(path, json) { return this.request(path, { method: 'POST', json: json ?? {} }); }
  put(path, json) { return this.request(path, { method: 'PUT', json }); }
  putForm(path, form) { return this.request(path, { method: 'PUT', body: form }); }
  postForm(path, form) { return this.request(path, { method: 'POST', body: form }); }
}

export function mediaUrl(trialId, name) {
  return `/api/trials/${encodeURIComponent(trialId)}/media/${encodeURIComponent(name)}`;
}
