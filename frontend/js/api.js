// The dashboard talks only to the public API under /api/v1.  Every call goes through api():
// it adds the bearer token kept for this tab (sessionStorage), asks for a token on 401 and
// retries, and turns failures into ApiError (an HTTP answer) or NetworkError (no answer).

import {h, saveBlob} from './dom.js';

export const BASE = '/api/v1';
const TOKEN_KEY = 'dualrotor.token';

export class ApiError extends Error {
  constructor(status, detail, body) {
    const text = typeof detail === 'string' ? detail
      : Array.isArray(detail) ? detail.map((e) => `${(e.loc || []).join('.')}: ${e.msg}`).join('; ')
        : `HTTP ${status}`;
    super(text);
    this.status = status;
    this.detail = detail;
    this.body = body;
    this.title = {401: 'Not authorised', 404: 'Not found', 409: 'Not ready', 413: 'Request too large',
      422: 'Invalid request', 503: 'Service unavailable'}[status] || `Error ${status}`;
  }
}

export class NetworkError extends Error {
  constructor(cause) {
    super('The API is not reachable: is the server running? (it retries by itself)');
    this.title = 'API down';
    this.cause = cause;
  }
}

export const isAbort = (e) => e?.name === 'AbortError';

export function token() {
  try { return sessionStorage.getItem(TOKEN_KEY); } catch { return null; }
}

function setToken(value) {
  try {
    if (value) sessionStorage.setItem(TOKEN_KEY, value); else sessionStorage.removeItem(TOKEN_KEY);
  } catch { /* storage disabled: the token lives as long as the page */ }
  memoryToken = value || null;
}
let memoryToken = null;

let asking = null;   // one token prompt at a time, shared by all requests that met a 401

/** Ask the user for a bearer token (a modal <dialog>); resolves with it, rejects on cancel. */
export function askToken(message) {
  if (asking) return asking;
  asking = new Promise((resolve, reject) => {
    const input = h('input', {type: 'password', id: 'token-input', autocomplete: 'off', required: true,
      'aria-label': 'API token'});
    const dialog = h('dialog', {id: 'token-dialog', class: 'dialog'},
      h('form', {method: 'dialog'},
        h('h2', {}, 'API token needed'),
        h('p', {}, message || 'This server requires a bearer token (DUALROTOR_API_TOKENS).'),
        h('p', {class: 'hint'}, 'It is kept for this browser tab only.'),
        input,
        h('div', {class: 'actions'},
          h('button', {type: 'submit', value: 'ok', class: 'btn primary', id: 'token-ok'}, 'Use token'),
          h('button', {type: 'submit', value: 'cancel', class: 'btn', formnovalidate: true}, 'Cancel'))));
    document.body.append(dialog);
    dialog.addEventListener('close', () => {
      const value = input.value.trim();
      dialog.remove();
      asking = null;
      if (dialog.returnValue === 'ok' && value) { setToken(value); resolve(value); }
      else reject(new ApiError(401, 'an API token is needed to use this server'));
    });
    dialog.showModal();
    input.focus();
  });
  return asking;
}

/**
 * fetch BASE + path; JSON in and out.  Options: method, body (JSON-encoded), signal,
 * raw (return the Response, for downloads).  Throws ApiError / NetworkError / AbortError.
 */
export async function api(path, {method = 'GET', body, signal, raw = false} = {}) {
  for (let attempt = 0; ; attempt++) {
    const headers = {Accept: raw ? '*/*' : 'application/json'};
    const bearer = token() || memoryToken;
    if (bearer) headers.Authorization = `Bearer ${bearer}`;
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    let response;
    try {
      response = await fetch(BASE + path, {method, headers, signal,
        body: body === undefined ? undefined : JSON.stringify(body)});
    } catch (e) {
      if (isAbort(e)) throw e;
      throw new NetworkError(e);
    }
    if (response.status === 401 && attempt < 3) {
      const answer = await response.json().catch(() => ({}));
      setToken(null);
      await askToken(bearer ? `The token was refused (${answer.detail || 'invalid token'}). Enter another.`
        : answer.detail);
      continue;
    }
    if (raw && response.ok) return response;
    let data = null;
    const text = await response.text();
    try { data = text ? JSON.parse(text) : null; } catch { data = {detail: text.slice(0, 300)}; }
    if (!response.ok) throw new ApiError(response.status, data?.detail ?? response.statusText, data);
    return data;
  }
}

/** Download an API file with the token (a plain link cannot send the Authorization header). */
export async function download(path, filename) {
  const response = await api(path, {raw: true});
  saveBlob(await response.blob(), filename);
}

let openapi = null;
/** The server's OpenAPI document (units and bounds of every field); cached. */
export function openApi() {
  if (!openapi) {
    openapi = fetch('/openapi.json').then((r) => {
      if (!r.ok) throw new ApiError(r.status, 'the OpenAPI document is not available');
      return r.json();
    }).catch((e) => { openapi = null; throw e instanceof ApiError ? e : new NetworkError(e); });
  }
  return openapi;
}
