// Form fields bound to dotted request paths, with units and bounds from the OpenAPI schema,
// and the API's 422 errors shown next to the field they name.

import {h} from '../dom.js';
import {boundsText} from '../schema.js';

const safeId = (path) => `f-${path.replace(/[^A-Za-z0-9_-]/g, '-')}`;

/**
 * A labelled input for `path`.  kind: 'number' (text input parsed as a number, so that the
 * API, not the browser, judges bounds), 'bool' (checkbox), 'select' (info.enum), 'text'.
 */
export function pathField(path, label, info, {kind = 'number', help} = {}) {
  const id = safeId(path);
  let input;
  if (kind === 'bool') {
    input = h('input', {type: 'checkbox', id, 'data-path': path, 'data-kind': kind});
  } else if (kind === 'select') {
    input = h('select', {id, 'data-path': path, 'data-kind': kind},
      (info?.enum || []).map((v) => h('option', {value: v}, v)));
  } else {
    input = h('input', {type: 'text', id, 'data-path': path, 'data-kind': kind, autocomplete: 'off',
      inputmode: kind === 'number' ? 'decimal' : undefined, spellcheck: 'false'});
  }
  const unit = info?.unit && info.unit !== '-' ? info.unit : (info?.unit === '-' ? '–' : '');
  const bounds = boundsText(info);
  const error = h('span', {class: 'field-error', 'data-error-for': path, id: `${id}-error`, role: 'alert'});
  input.setAttribute('aria-describedby', `${id}-error`);
  const title = [info?.description, bounds && `${bounds}${unit && unit !== '–' ? ` ${unit}` : ''}`].filter(Boolean).join(' · ');
  return h('div', {class: `field field-${kind}`, 'data-field': path},
    h('label', {class: 'field-label', for: id, title}, label),
    h('span', {class: 'field-input'}, input, h('span', {class: 'unit', title: 'unit'}, unit)),
    h('span', {class: 'hint'}, help || (kind === 'number' ? bounds : '')),
    error);
}

export function setValue(form, path, value) {
  const input = form.querySelector(`[data-path="${CSS.escape(path)}"]`);
  if (!input) return;
  if (input.type === 'checkbox') input.checked = !!value;
  else input.value = value === null || value === undefined ? '' : numberText(value);
}

/** 1e-5 rather than 0.00001: the way analysts write gaps and eccentricities. */
function numberText(value) {
  if (typeof value !== 'number' || value === 0) return String(value);
  const abs = Math.abs(value);
  return abs < 1e-3 || abs >= 1e7 ? value.toExponential().replace('e+', 'e') : String(value);
}

/**
 * Read one field's value.  Text that is not a number is sent as it is: the API's one 422
 * then names it together with every other problem of the request (bounds, cross-field
 * rules, service limits), instead of the page stopping at the first.
 */
export function readValue(input) {
  const kind = input.dataset.kind;
  if (kind === 'bool') return input.checked;
  const text = input.value.trim();
  const number = Number(text);
  return kind === 'number' && text !== '' && Number.isFinite(number) ? number : text;
}

export function clearErrors(scope) {
  for (const el of scope.querySelectorAll('.field-error')) el.textContent = '';
  for (const el of scope.querySelectorAll('.invalid')) el.classList.remove('invalid');
  for (const el of scope.querySelectorAll('.form-errors')) el.replaceChildren();
}

export function showFieldError(scope, key, message) {
  const el = scope.querySelector(`[data-error-for="${CSS.escape(key)}"]`);
  if (!el) return false;
  el.textContent = el.textContent ? `${el.textContent}; ${message}` : message;
  el.closest('.field, .axis-row')?.classList.add('invalid');
  return true;
}

/**
 * Where a 422 error's `loc` points in the form: the dotted scenario path (overrides or
 * scenario), 'axes.<k>.path' / 'axes.<k>.values', or the top-level request property.
 */
export function locKey(loc) {
  const parts = [...(loc || [])];
  if (parts[0] === 'body') parts.shift();
  if (parts[0] === 'overrides' && parts.length >= 2) return String(parts[1]);
  if (parts[0] === 'scenario' && parts.length >= 2) return parts.slice(1).join('.');
  if (parts[0] === 'axes' && parts.length >= 3) return `axes.${parts[1]}.${parts[2]}`;
  return parts.join('.');
}

/** Show each error of a 422 next to its field; the rest in the form's general error list. */
export function showErrors(scope, error, general = scope.querySelector('.form-errors')) {
  const details = Array.isArray(error?.detail) ? error.detail : null;
  if (!details) {
    general?.append(h('div', {class: 'state state-error', role: 'alert'},
      h('strong', {}, error?.title || 'Error'), ' ', error?.message || String(error)));
    return;
  }
  for (const e of details) {
    const key = locKey(e.loc);
    if (!showFieldError(scope, key, e.msg) && !(key.startsWith('axes') && showFieldError(scope, 'axes', e.msg))) {
      general?.append(h('div', {class: 'error-line'}, `${key || 'request'}: ${e.msg}`));
    }
  }
  if (general?.childElementCount) general.prepend(h('strong', {}, 'The API refused the request:'));
}
