// The page's only door to the server: JSON and image requests with the access token, and the
// Server-Sent Events stream read through fetch (EventSource cannot send the token header).

const TOKEN_KEY = 'evbsort.token';
let token = sessionStorage.getItem(TOKEN_KEY) || '';
let asked = false;  // ask for the token once per page; the Token button asks again

export class ApiError extends Error {
  constructor(status, body) {
    const error = (body && body.error) || {};
    super(error.message || `HTTP ${status}`);
    this.status = status;
    this.code = error.code || 'http_' + status;
    this.where = error.where || '';
    this.body = body;
  }
}

export function askToken() {
  const given = window.prompt('This server needs an access token:', token);
  if (given !== null) {
    token = given.trim();
    sessionStorage.setItem(TOKEN_KEY, token);
  }
  return token;
}

async function request(method, path, body) {
  for (let attempt = 0; attempt < 2; ++attempt) {
    const headers = {};
    if (token) headers.Authorization = `Bearer ${token}`;
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    const response = await fetch(path, {
      method, headers, cache: 'no-store',
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    if (response.status === 401 && !asked) {
      asked = true;
      askToken();
      continue;
    }
    return response;
  }
  throw new ApiError(401, {error: {code: 'unauthorized', message: 'access token refused', where: ''}});
}

async function parse(response) {
  const text = await response.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch { body = null; }
  if (!response.ok) throw new ApiError(response.status, body);
  return body;
}

export async function getJson(path) { return parse(await request('GET', path)); }
export async function postJson(path, body = {}) { return parse(await request('POST', path, body)); }
export async function deleteJson(path) { return parse(await request('DELETE', path)); }
/** A text answer (the tree's XML); JSON error bodies become ApiErrors as for getJson. */
export async function getText(path) {
  const response = await request('GET', path);
  if (!response.ok) return parse(response);
  return response.text();
}

/** An image as an ImageBitmap plus the response headers (frame number, sim time). */
export async function getImage(path) {
  const response = await request('GET', path);
  if (!response.ok) await parse(response);
  const blob = await response.blob();
  return {bitmap: await createImageBitmap(blob), headers: response.headers, blob};
}

/**
 * Follows a run's event stream; calls onEvent({seq, sim_time_s, type, data}) per message.
 * Returns a function that stops it. Reconnects after `after` when the connection drops.
 * The server replays the last 200 events to a new stream; `fromStart` asks for all it keeps.
 */
export function followEvents(runId, onEvent, {fromStart = false} = {}) {
  const controller = new AbortController();
  let after = fromStart ? 0 : null;
  let stopped = false;
  (async () => {
    while (!stopped) {
      try {
        const headers = token ? {Authorization: `Bearer ${token}`} : {};
        const query = after === null ? '' : `?after=${after}`;
        const response = await fetch(`/api/runs/${runId}/events${query}`, {headers, signal: controller.signal});
        if (!response.ok) return;  // unknown or ended run: nothing to follow
        const reader = response.body.getReader();
        const decoder = new TextDecoder();
        let buffer = '';
        for (;;) {
          const {value, done} = await reader.read();
          if (done) break;
          buffer += decoder.decode(value, {stream: true});
          let end;
          while ((end = buffer.indexOf('\n\n')) >= 0) {
            const message = buffer.slice(0, end);
            buffer = buffer.slice(end + 2);
            const data = message.split('\n').filter((l) => l.startsWith('data: ')).map((l) => l.slice(6)).join('');
            if (!data) continue;
            try {
              const event = JSON.parse(data);
              after = event.seq;
              onEvent(event);
            } catch { /* a malformed message is skipped */ }
          }
        }
        // The stream ends when the run ends.
        const ended = await fetch(`/api/runs/${runId}`, {headers}).then((r) => r.json()).catch(() => null);
        if (!ended || !['running', 'paused', 'created'].includes(ended.status)) return;
      } catch (error) {
        if (stopped) return;
      }
      await new Promise((resolve) => setTimeout(resolve, 1000));
    }
  })();
  return () => { stopped = true; controller.abort(); };
}
