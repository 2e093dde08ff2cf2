// Small DOM helpers: element builder, number formatting, progress bars and the loading /
// empty / error states every view uses.

/** h('div', {class: 'x', onclick: fn, dataset: {id: 1}}, 'text', child, [more]) */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') el.className = value;
    else if (key === 'dataset') Object.assign(el.dataset, value);
    else if (key === 'style' && typeof value === 'object') Object.assign(el.style, value);
    else if (key.startsWith('on') && typeof value === 'function') el.addEventListener(key.slice(2), value);
    else if (key === 'value' || key === 'checked' || key === 'disabled' || key === 'selected') el[key] = value;
    else el.setAttribute(key, value === true ? '' : String(value));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const child of children) {
    if (child === null || child === undefined || child === false) continue;
    if (Array.isArray(child)) append(el, child);
    else el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
}

/** Numbers for people: 4 significant digits, scientific notation when very small or large. */
export function fmt(value, digits = 4) {
  if (value === null || value === undefined) return '—';
  if (typeof value === 'boolean') return value ? 'true' : 'false';
  if (typeof value !== 'number') return String(value);
  if (!Number.isFinite(value)) return String(value);
  if (value === 0) return '0';
  const abs = Math.abs(value);
  if (abs >= 1e5 || abs < 1e-3) return value.toExponential(digits - 1).replace(/\.?0+e/, 'e');
  return String(Number(value.toPrecision(digits)));
}

export function fmtTime(iso) {
  if (!iso) return '—';
  const d = new Date(iso);
  return Number.isNaN(d.getTime()) ? String(iso) : d.toLocaleString();
}

export function fmtDuration(seconds) {
  if (seconds === null || seconds === undefined) return '—';
  if (seconds < 60) return `${fmt(seconds, 3)} s`;
  const m = Math.floor(seconds / 60);
  return `${m} min ${Math.round(seconds - 60 * m)} s`;
}

export const shortId = (id) => String(id).slice(0, 8);

export const FINAL = new Set(['succeeded', 'failed']);

export function statusBadge(status) {
  return h('span', {class: `badge status-${status}`, 'data-status': status}, status);
}

/** A progress bar (role=progressbar, aria-valuenow in %) with its percentage as text. */
export function progressBar(value = 0, attrs = {}) {
  const fill = h('div', {class: 'progress-fill'});
  const label = h('span', {class: 'progress-label'});
  const bar = h('div', {class: 'progress', role: 'progressbar', 'aria-valuemin': 0, 'aria-valuemax': 100, ...attrs},
    fill, label);
  setProgress(bar, value);
  return bar;
}

export function setProgress(bar, value, status) {
  const pct = Math.max(0, Math.min(100, Math.round((Number(value) || 0) * 100)));
  bar.setAttribute('aria-valuenow', String(pct));
  bar.querySelector('.progress-fill').style.width = `${pct}%`;
  bar.querySelector('.progress-label').textContent = `${pct} %`;
  if (status) bar.dataset.status = status;
}

export function loading(text = 'Loading…') {
  return h('div', {class: 'state state-loading', role: 'status'}, h('span', {class: 'spinner'}), text);
}

export function empty(text, ...more) {
  return h('div', {class: 'state state-empty'}, text, ...more);
}

/** An error box for any thrown error (ApiError, NetworkError or other), with an optional retry. */
export function errorBox(error, retry) {
  const title = error?.title || 'Something went wrong';
  const lines = [];
  if (error?.status === 422 && Array.isArray(error.detail)) {
    for (const e of error.detail) lines.push(`${(e.loc || []).join('.')}: ${e.msg}`);
  } else {
    lines.push(error?.message || String(error));
  }
  return h('div', {class: 'state state-error', role: 'alert'},
    h('strong', {}, title), ...lines.map((l) => h('div', {class: 'error-line'}, l)),
    retry ? h('button', {type: 'button', class: 'btn', onclick: retry}, 'Retry') : null);
}

/** Replace the children of el. */
export function show(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

export function select(options, value, attrs = {}) {
  return h('select', attrs, options.map((o) => {
    const [v, label] = Array.isArray(o) ? o : [o, o];
    return h('option', {value: v, selected: String(v) === String(value)}, label);
  }));
}

export function field(labelText, control, unit, hint) {
  return h('label', {class: 'field'}, h('span', {class: 'field-label'}, labelText),
    h('span', {class: 'field-input'}, control, unit ? h('span', {class: 'unit'}, unit) : null),
    hint ? h('span', {class: 'hint'}, hint) : null);
}

/** The items of a <dl class="facts">: each label over its value, one grid cell per pair. */
export function factItems(pairs) {
  return pairs.map(([label, value]) => h('div', {class: 'fact'}, h('dt', {}, label), h('dd', {}, value)));
}

/** Save a Blob as a file (a temporary object URL and an <a download>). */
export function saveBlob(blob, filename) {
  const url = URL.createObjectURL(blob);
  const a = h('a', {href: url, download: filename, style: {display: 'none'}});
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

export function card(title, ...children) {
  return h('section', {class: 'card'}, title ? h('h2', {}, title) : null, ...children);
}
