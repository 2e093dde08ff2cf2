// Scenario view: start from a preset, edit the parameters analysts change most, run a
// simulation or a sweep (one or two axes).  Every edited field is sent as a dotted-path
// override of the preset, so the API's 422 errors name the field and are shown beside it.

import {api} from '../api.js';
import {h, loading, show} from '../dom.js';
import {scenarioField} from '../schema.js';
import {clearErrors, pathField, readValue, setValue, showErrors, showFieldError} from './form.js';

const GROUPS = [
  ['Speeds', [
    ['operating.omega_L', 'LP speed ω_L'],
    ['operating.omega_H', 'HP speed ω_H'],
    ['operating.eta', 'speed ratio η = ω_H/ω_L'],
  ]],
  ['Imbalance', [
    ['imbalance.e_L', 'LP turbine eccentricity e_L'],
    ['imbalance.e_H', 'HP turbine eccentricity e_H'],
  ]],
  ['Pedestal looseness', [
    ['faults.looseness.enabled', 'looseness on', 'bool'],
    ['faults.looseness.pedestal', 'loose pedestal', 'select'],
    ['faults.looseness.k_p1', 'stiffness in the gap k_p1'],
    ['faults.looseness.delta_1', 'looseness gap δ_1'],
  ]],
  ['Blade-casing rub', [
    ['faults.rub.enabled', 'rub on', 'bool'],
    ['faults.rub.gap_L', 'LP blade gap δ_L0'],
    ['faults.rub.gap_H', 'HP blade gap δ_H0'],
  ]],
  ['Simulation', [
    ['simulation.duration', 'simulated time'],
    ['simulation.discard', 'discarded transient'],
    ['simulation.sample_rate', 'sample rate'],
    ['simulation.method', 'time integration', 'select'],
  ]],
];

const SWEEP_PATHS = ['operating.omega_L', 'operating.omega_H', 'operating.eta', 'faults.rub.gap_L',
  'faults.rub.gap_H', 'faults.looseness.k_p1', 'faults.looseness.delta_1', 'imbalance.e_L', 'imbalance.e_H'];

const get = (obj, path) => path.split('.').reduce((o, k) => (o == null ? undefined : o[k]), obj);

/** "150, 200, 250" or "100:300:5" (5 values from 100 to 300) -> values, or an error text. */
export function parseValues(text) {
  const t = text.trim();
  if (!t) return {error: 'give at least one value'};
  const range = /^(-?[\d.eE+-]+)\s*:\s*(-?[\d.eE+-]+)\s*:\s*(\d+)$/.exec(t);
  if (range) {
    const [a, b, n] = [Number(range[1]), Number(range[2]), Number(range[3])];
    if (!Number.isFinite(a) || !Number.isFinite(b) || n < 1) return {error: 'use start:stop:count'};
    if (n === 1) return {values: [a]};
    return {values: Array.from({length: n}, (_, i) => Number((a + (b - a) * i / (n - 1)).toPrecision(12)))};
  }
  const values = [];
  for (const part of t.split(/[\s,;]+/).filter(Boolean)) {
    if (part === 'true' || part === 'false') { values.push(part === 'true'); continue; }
    const v = Number(part);
    if (!Number.isFinite(v)) return {error: `'${part}' is not a number`};
    values.push(v);
  }
  return {values};
}

export async function scenarioView(root, {params}, ctx) {
  show(root, loading('Loading the presets and the scenario format…'));
  const {items: presets} = await api('/presets', {signal: ctx.signal});
  const paths = GROUPS.flatMap(([, fields]) => fields.map((f) => f[0]));
  const infos = Object.fromEntries(await Promise.all(
    [...paths, ...SWEEP_PATHS].map(async (p) => [p, await scenarioField(p)])));

  let presetName = params.get('preset') || 'paper';
  if (!presets.some((p) => p.name === presetName)) presetName = presets[0]?.name;

  // ---------------------------------------------------------------- scenario form
  const presetSelect = h('select', {id: 'preset'}, presets.map((p) =>
    h('option', {value: p.name, selected: p.name === presetName}, p.name)));
  const presetDescription = h('p', {class: 'hint preset-description'});
  const nameInput = h('input', {type: 'text', id: 'f-name', 'data-path': 'name', 'data-kind': 'text',
    maxlength: 200, autocomplete: 'off'});
  const speedMode = h('div', {class: 'speed-mode', role: 'radiogroup', 'aria-label': 'HP speed given as'},
    h('label', {}, h('input', {type: 'radio', name: 'speed-mode', value: 'omega_H', checked: true}), ' ω_H given'),
    h('label', {}, h('input', {type: 'radio', name: 'speed-mode', value: 'eta'}), ' η given (ω_H = η ω_L)'));
  const form = h('form', {id: 'scenario-form', class: 'scenario-form', novalidate: true},
    h('div', {class: 'field'}, h('label', {class: 'field-label', for: 'preset'}, 'preset'),
      h('span', {class: 'field-input'}, presetSelect), presetDescription),
    h('div', {class: 'field', 'data-field': 'name'}, h('label', {class: 'field-label', for: 'f-name'}, 'label'),
      h('span', {class: 'field-input'}, nameInput), h('span', {class: 'hint'}, 'free name of the run'),
      h('span', {class: 'field-error', 'data-error-for': 'name'})),
    GROUPS.map(([title, fields]) => h('fieldset', {class: 'group'}, h('legend', {}, title),
      title === 'Speeds' ? speedMode : null,
      fields.map(([path, label, kind]) => pathField(path, label, infos[path], {kind: kind || 'number'})))),
    h('div', {class: 'form-errors', 'aria-live': 'polite'}),
    h('div', {class: 'actions'},
      h('button', {type: 'submit', class: 'btn primary', id: 'run-simulation'}, 'Run simulation'),
      h('a', {class: 'btn', id: 'campbell-link', href: '#/campbell'}, 'Campbell diagram of this preset')));

  const input = (path) => form.querySelector(`[data-path="${path}"]`);
  const mode = () => form.querySelector('input[name="speed-mode"]:checked').value;

  function syncEnabled() {
    const eta = mode() === 'eta';
    input('operating.eta').disabled = !eta;
    input('operating.omega_H').disabled = eta;
    const wL = Number(input('operating.omega_L').value);
    if (eta) {
      const e = Number(input('operating.eta').value);
      if (Number.isFinite(wL * e)) input('operating.omega_H').value = String(Number((wL * e).toPrecision(8)));
    } else {
      const wH = Number(input('operating.omega_H').value);
      input('operating.eta').value = wL ? String(Number((wH / wL).toPrecision(6))) : '';
    }
    const loose = input('faults.looseness.enabled').checked;
    for (const p of ['faults.looseness.pedestal', 'faults.looseness.k_p1', 'faults.looseness.delta_1']) {
      input(p).closest('.field').classList.toggle('inactive', !loose);
    }
    const rub = input('faults.rub.enabled').checked;
    for (const p of ['faults.rub.gap_L', 'faults.rub.gap_H']) input(p).closest('.field').classList.toggle('inactive', !rub);
    const etaText = input('operating.eta').value.trim();
    form.querySelector('#campbell-link').href = `#/campbell?preset=${encodeURIComponent(presetSelect.value)}` +
      (etaText && Number.isFinite(Number(etaText)) ? `&eta=${encodeURIComponent(etaText)}` : '');
  }

  async function loadPreset(name, fromParams) {
    const preset = await api(`/presets/${encodeURIComponent(name)}`, {signal: ctx.signal});
    presetDescription.textContent = preset.description;
    nameInput.value = preset.scenario.name;
    for (const path of paths) setValue(form, path, get(preset.scenario, path));
    const eta = get(preset.scenario, 'operating.eta');
    form.querySelector(`input[name="speed-mode"][value="${eta === null || eta === undefined ? 'omega_H' : 'eta'}"]`).checked = true;
    if (fromParams) {        // shared links: #/scenario?preset=rub&operating.omega_L=250
      for (const [key, value] of params) if (paths.includes(key) || key === 'name') setValue(form, key, value === 'true' ? true : value === 'false' ? false : value);
      if (params.get('operating.eta')) form.querySelector('input[name="speed-mode"][value="eta"]').checked = true;
    }
    clearErrors(root);
    syncEnabled();
  }

  /** The request body's preset and overrides (the API judges every value). */
  function collect() {
    clearErrors(root);
    const overrides = {};
    for (const el of form.querySelectorAll('[data-path]')) {
      const path = el.dataset.path;
      if (path === 'operating.eta' && mode() !== 'eta') { overrides[path] = null; continue; }
      if (path === 'operating.omega_H' && mode() === 'eta') continue;
      const value = readValue(el);
      if (path === 'name' && value === '') continue;
      overrides[path] = value;
    }
    return {preset: presetSelect.value, overrides};
  }

  async function submit(button, path, body, target) {
    const general = button.closest('form').querySelector('.form-errors');
    button.disabled = true;
    const text = button.textContent;
    button.textContent = 'Submitting…';
    try {
      const job = await api(path, {method: 'POST', body, signal: ctx.signal});
      location.hash = target(job);
    } catch (e) {
      if (e?.name === 'AbortError') return;
      showErrors(root, e, general);
      root.querySelector('.invalid input, .invalid select')?.focus();
    } finally {
      button.disabled = false;
      button.textContent = text;
    }
  }

  form.addEventListener('submit', (event) => {
    event.preventDefault();
    submit(form.querySelector('#run-simulation'), '/simulations', collect(), (job) => `#/result/${job.id}`);
  });
  form.addEventListener('input', syncEnabled);
  form.addEventListener('change', syncEnabled);
  presetSelect.addEventListener('change', () => {
    history.replaceState(null, '', `#/scenario?preset=${encodeURIComponent(presetSelect.value)}`);
    loadPreset(presetSelect.value, false).catch((e) => showErrors(root, e));
  });

  // ---------------------------------------------------------------- sweep form
  const datalist = h('datalist', {id: 'sweep-paths'}, SWEEP_PATHS.map((p) => h('option', {value: p})));
  const axisRow = (k, path, values) => {
    const unit = h('span', {class: 'unit'});
    const preview = h('span', {class: 'hint', 'data-preview': k});
    const pathInput = h('input', {type: 'text', id: `axis-${k}-path`, list: 'sweep-paths', value: path,
      autocomplete: 'off', spellcheck: 'false', 'aria-label': `axis ${k + 1} path`});
    const valuesInput = h('input', {type: 'text', id: `axis-${k}-values`, value: values, autocomplete: 'off',
      placeholder: '150, 200, 250   or   100:300:5', 'aria-label': `axis ${k + 1} values`});
    const update = async () => {
      const info = infos[pathInput.value] || await scenarioField(pathInput.value).catch(() => null);
      unit.textContent = info ? info.unit : '';
      unit.title = info ? info.description : 'not a scenario path';
      const parsed = parseValues(valuesInput.value);
      preview.textContent = parsed.error ? '' : `${parsed.values.length} value${parsed.values.length === 1 ? '' : 's'}`;
    };
    pathInput.addEventListener('input', update);
    valuesInput.addEventListener('input', update);
    update();
    return h('div', {class: 'axis-row', 'data-axis': k},
      h('div', {class: 'field'}, h('label', {class: 'field-label', for: `axis-${k}-path`}, `axis ${k + 1} path`),
        h('span', {class: 'field-input'}, pathInput), h('span', {class: 'field-error', 'data-error-for': `axes.${k}.path`})),
      h('div', {class: 'field'}, h('label', {class: 'field-label', for: `axis-${k}-values`}, 'values'),
        h('span', {class: 'field-input'}, valuesInput, unit), preview,
        h('span', {class: 'field-error', 'data-error-for': `axes.${k}.values`})));
  };
  const second = h('input', {type: 'checkbox', id: 'axis-2-on'});
  const axis2 = axisRow(1, 'faults.rub.gap_H', '1e-5, 2e-5');
  axis2.hidden = true;
  second.addEventListener('change', () => { axis2.hidden = !second.checked; });
  const sweepName = h('input', {type: 'text', id: 'sweep-name', value: 'sweep', maxlength: 200});
  const sweepForm = h('form', {id: 'sweep-form', class: 'sweep-form', novalidate: true},
    h('p', {class: 'hint'}, 'The scenario above is the base of every point; each axis sets one dotted path. ' +
      'Points are every combination (first axis slowest).'),
    datalist,
    h('div', {class: 'field'}, h('label', {class: 'field-label', for: 'sweep-name'}, 'sweep label'),
      h('span', {class: 'field-input'}, sweepName)),
    axisRow(0, 'operating.omega_L', '150, 200, 250'),
    h('label', {class: 'check'}, second, ' second axis (2-D map)'),
    axis2,
    h('span', {class: 'field-error', 'data-error-for': 'axes'}),
    h('div', {class: 'form-errors', 'aria-live': 'polite'}),
    h('div', {class: 'actions'}, h('button', {type: 'submit', class: 'btn primary', id: 'run-sweep'}, 'Run sweep')));

  sweepForm.addEventListener('submit', (event) => {
    event.preventDefault();
    const body = collect();
    const axes = [];
    let ok = true;
    for (const k of second.checked ? [0, 1] : [0]) {
      const path = sweepForm.querySelector(`#axis-${k}-path`).value.trim();
      const parsed = parseValues(sweepForm.querySelector(`#axis-${k}-values`).value);
      if (!path) { ok = false; showFieldError(root, `axes.${k}.path`, 'give a dotted scenario path'); }
      if (parsed.error) { ok = false; showFieldError(root, `axes.${k}.values`, parsed.error); }
      axes.push({path, values: parsed.values});
    }
    if (!ok) return;
    submit(sweepForm.querySelector('#run-sweep'), '/sweeps', {...body, name: sweepName.value || 'sweep', axes},
      (sweep) => `#/sweep/${sweep.id}`);
  });

  show(root,
    h('div', {class: 'view-head'}, h('h1', {}, 'Scenario'),
      h('p', {class: 'hint'}, 'Start from a preset and change what you need; units and bounds come from the API ' +
        'schema. Other parameters keep the preset\'s values (see ', h('a', {href: '/docs', target: '_blank'}, 'API docs'), ').')),
    h('div', {class: 'columns'},
      h('section', {class: 'card'}, h('h2', {}, 'Simulation'), form),
      h('section', {class: 'card'}, h('h2', {}, 'Sweep'), sweepForm)));
  await loadPreset(presetName, true);
}
