// Diagnosis views.  #/diagnosis: upload a measurement (CSV or NPZ with its speeds and units),
// list measurements and start a diagnosis.  #/diagnosis/{id}: the diagnosis polled until it
// is done - the ranking table, confidence and "cannot tell apart", the recovered severity,
// the features that decided it, and the measured orbit and spectrum overlaid with those of
// the best-matching simulation.

import {api, ApiError, BASE, NetworkError, token} from '../api.js';
import {card, empty, errorBox, factItems, field, fmt, fmtTime, h, loading, progressBar, setProgress, shortId, show,
  statusBadge} from '../dom.js';
import {axis, COLORS, draw, plotCard, setStatus} from '../plots.js';
import {amplitude, convertFor, fmtIn, position, speed, titled} from '../units.js';
import {orbitAxes, orbitXY, pretty, referenceLines, referenceMarks, warningBadge, warningCodes} from './common.js';

const FAMILY = {healthy: 'healthy', loose: 'pedestal looseness', rub: 'blade-casing rub',
  loose_rub: 'looseness + rub'};
// clearances, gaps and eccentricities are lengths: the position unit
const LEN = (m) => fmtIn(position(), m);
const PARAM = {k_p1_ratio: (v) => `k_p1 = ${fmt(v)} k_p2`, delta_1: (v) => `δ1 = ${LEN(v)}`, gap: (v) => `gap = ${LEN(v)}`};
/**
 * The families of a diagnosis' library that have no finished simulation yet, while it runs.
 * The ranking compares each family's best match, so a verdict means something only once
 * every family has one: before that the first family is merely the first one computed
 * ("healthy, confidence 1" after 1 of 42), and the page shows the count instead.  A finished
 * diagnosis shows its verdict (a family whose every simulation failed is listed as failed).
 */
function familiesWaiting(d) {
  return d.status === 'succeeded' || d.status === 'failed' ? [] : d.ranking?.families_waiting || [];
}
const computed = (d) => `${d.ranking?.n_finished ?? 0} of ${d.n_hypotheses} hypotheses computed`;
const paramText = (params) => Object.entries(params || {}).map(([k, v]) => (PARAM[k] || ((x) => `${k} = ${fmt(x)}`))(v))
  .join(', ') || '—';
/** the small library of the "quick" option (1 + 4 + 3 + 2 hypotheses) */
const QUICK_GRID = {loose: {k_p1_ratio: [0.0, 0.1], delta_1: [3e-5, 5e-5]}, rub: {gap: [1.2e-5, 2e-5, 3e-5]},
  loose_rub: {k_p1_ratio: [0.0], delta_1: [3e-5, 5e-5], gap: [2e-5]}};

/** POST a multipart upload with the tab's token (api() speaks JSON only). */
async function uploadForm(form, signal) {
  const headers = {Accept: 'application/json'};
  if (token()) headers.Authorization = `Bearer ${token()}`;
  let response;
  try {
    response = await fetch(`${BASE}/measurements`, {method: 'POST', body: form, headers, signal});
  } catch (e) {
    if (e?.name === 'AbortError') throw e;
    throw new NetworkError(e);
  }
  const data = await response.json().catch(() => ({detail: response.statusText}));
  if (!response.ok) throw new ApiError(response.status, data?.detail ?? response.statusText, data);
  return data;
}

// ================================================================== upload and lists
export async function diagnosisHomeView(root, _route, ctx) {
  const file = h('input', {type: 'file', id: 'measurement-file', accept: '.csv,.txt,.npz', required: true});
  const name = h('input', {type: 'text', id: 'measurement-name', placeholder: 'e.g. rig 3, run 12'});
  const omegaL = h('input', {type: 'text', inputmode: 'decimal', id: 'measurement-omega-L', size: 8});
  const omegaH = h('input', {type: 'text', inputmode: 'decimal', id: 'measurement-omega-H', size: 8});
  const units = h('input', {type: 'text', id: 'measurement-units', placeholder: '{"probe 1": "um"}'});
  const channelMap = h('input', {type: 'text', id: 'measurement-channel-map',
    placeholder: '{"probe 1": "LP_turbine_disc.x"}'});
  const gaps = h('select', {id: 'measurement-gaps'}, h('option', {value: 'refuse'}, 'refuse the file'),
    h('option', {value: 'drop'}, 'drop channels with gaps'));
  const errors = h('div', {class: 'form-errors', id: 'upload-errors', role: 'alert'});
  const result = h('div', {id: 'upload-result'});
  const submit = h('button', {type: 'submit', class: 'btn primary', id: 'upload-submit'}, 'Upload');
  const form = h('form', {id: 'upload-form'},
    field('file', file, null, 'CSV: a time column t [s], channels like LP_turbine_disc.x [um]; or NPZ (SI units)'),
    field('name', name),
    field('ω_L', omegaL, 'rad/s', 'constant LP speed; leave empty when the file has an omega_L column'),
    field('ω_H', omegaH, 'rad/s', 'constant HP speed; or an omega_H column (rad/s or rpm)'),
    field('units', units, null, 'JSON, where the header gives no unit'),
    field('channel map', channelMap, null, 'JSON: your column names -> model channels (null ignores a column)'),
    field('gaps', gaps),
    h('div', {class: 'actions'}, submit), errors);
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    show(errors);
    if (!file.files.length) { show(errors, 'Choose a file.'); return; }
    const data = new FormData();
    data.append('file', file.files[0], file.files[0].name);
    const put = (key, value) => { if (value.trim()) data.append(key, value.trim()); };
    put('name', name.value || file.files[0].name);
    put('omega_L', omegaL.value);
    put('omega_H', omegaH.value);
    put('units', units.value);
    put('channel_map', channelMap.value);
    data.append('gaps', gaps.value);
    submit.disabled = true;
    try {
      const m = await uploadForm(data, ctx.signal);
      show(result, measurementCard(m));
      refresh();
    } catch (e) {
      show(errors, errorBox(e));
    } finally {
      submit.disabled = false;
    }
  });

  const list = h('div', {id: 'measurement-list'}, loading());
  const diagnoses = h('div', {id: 'diagnosis-list'}, loading());
  async function refresh() {
    const [ms, ds] = await Promise.all([api('/measurements?limit=20', {signal: ctx.signal}),
      api('/diagnoses?limit=20', {signal: ctx.signal})]);
    show(list, ms.items.length ? h('table', {class: 'table compact'},
      h('thead', {}, h('tr', {}, ['name', 'id', `ω_L / ω_H [${speed().unit}]`, 'channels', 'duration', 'uploaded', '']
        .map((t) => h('th', {}, t)))),
      h('tbody', {}, ms.items.map((m) => h('tr', {'data-id': m.id},
        h('td', {}, h('a', {href: `#/measurement/${m.id}`, 'data-measurement': m.id}, m.name)),
        h('td', {class: 'mono'}, shortId(m.id)),
        h('td', {class: 'num'}, `${fmt(speed().convert(m.omega_L))} / ${fmt(speed().convert(m.omega_H))}`),
        h('td', {}, m.channels.length),
        h('td', {class: 'num'}, `${fmt(m.duration_s, 3)} s`), h('td', {}, fmtTime(m.created_at)),
        h('td', {}, diagnoseButtons(m.id, ctx)))))) : empty('No measurement yet: upload one.'));
    show(diagnoses, ds.items.length ? h('table', {class: 'table compact'},
      h('thead', {}, h('tr', {}, ['diagnosis', 'measurement', 'status', 'progress', 'result', 'created']
        .map((t) => h('th', {}, t)))),
      h('tbody', {}, ds.items.map((d) => h('tr', {},
        h('td', {}, h('a', {href: `#/diagnosis/${d.id}`, class: 'mono'}, shortId(d.id))),
        h('td', {class: 'mono'}, shortId(d.measurement_id)), h('td', {}, statusBadge(d.status)),
        h('td', {}, progressBar(d.progress)),
        h('td', {}, d.ranking?.family && !familiesWaiting(d).length
          ? `${FAMILY[d.ranking.family]} (${fmt(d.ranking.confidence, 2)})` : d.ranking ? computed(d) : '—'),
        h('td', {}, fmtTime(d.created_at))))))
      : empty('No diagnosis yet.'));
    return true;
  }
  show(root,
    h('div', {class: 'view-head'}, h('h1', {}, 'Diagnosis'),
      h('span', {class: 'hint'}, 'measured vibration in, ranked fault hypotheses out')),
    h('div', {class: 'columns'}, card('Upload a measurement', form, result), card('Measurements', list)),
    card('Diagnoses', diagnoses));
  ctx.poll(refresh, 5000);
}

function diagnoseButtons(measurementId, ctx) {
  const start = async (grid) => {
    try {
      const d = await api('/diagnoses', {method: 'POST', body: {measurement_id: measurementId, ...(grid ? {grid} : {})},
        signal: ctx.signal});
      location.hash = `#/diagnosis/${d.id}`;
    } catch (e) {
      alert(`The diagnosis was refused: ${e.message}`);
    }
  };
  return h('span', {class: 'toolbar'},
    h('button', {type: 'button', class: 'btn btn-small primary', 'data-diagnose': measurementId,
      title: 'the full library (about 45 simulations)', onclick: () => start(null)}, 'Diagnose'),
    h('button', {type: 'button', class: 'btn btn-small', 'data-diagnose-quick': measurementId,
      title: 'a small library (10 simulations)', onclick: () => start(QUICK_GRID)}, 'quick'));
}

function measurementCard(m) {
  const fp = m.fingerprint || {};
  return h('div', {class: 'measurement', id: `measurement-${m.id}`},
    h('p', {}, h('strong', {}, m.name), ' uploaded: ', h('span', {class: 'mono'}, m.id)),
    h('dl', {class: 'facts'}, factItems([['ω_L', fmtIn(speed(), m.omega_L)], ['ω_H', fmtIn(speed(), m.omega_H)],
      ['sample rate', `${fmt(m.sample_rate)} Hz`], ['samples', m.n_samples], ['channels', m.channels.join(', ')],
      ['HP disc orbit', fmtIn(amplitude(), fp['HP_turbine_disc.orbit.major']?.value)]])),
    (m.warnings || []).length ? h('ul', {class: 'hint'}, m.warnings.map((w) => h('li', {}, w))) : null);
}

// ================================================================== one diagnosis
export async function diagnosisView(root, {args: [id]}, ctx) {
  show(root, loading('Loading the diagnosis…'));
  const first = await api(`/diagnoses/${id}`, {signal: ctx.signal});
  const measurement = await api(`/measurements/${first.measurement_id}`, {signal: ctx.signal});
  const bar = progressBar(first.progress, {id: 'diagnosis-progress'});
  const status = h('span', {id: 'diagnosis-status'});
  const stage = h('span', {class: 'hint', id: 'diagnosis-stage'});
  const verdict = h('div', {id: 'diagnosis-verdict', class: 'verdict'});
  const ranking = h('div', {id: 'ranking', class: 'table-wrap'});
  const features = h('div', {id: 'deciding-features', class: 'table-wrap'});
  const orbitCard = plotCard('diagnosis-orbit', 'Orbit: measured vs best match', {csvName: `orbit-${shortId(id)}`});
  const spectrumCard = plotCard('diagnosis-spectrum', 'Spectrum: measured vs best match',
    {csvName: `spectrum-${shortId(id)}`, tall: true});
  show(root,
    card(null, h('div', {class: 'job-title'}, h('h1', {}, `Diagnosis of ${measurement.name}`),
      h('span', {class: 'mono hint'}, id), status, stage), bar, verdict),
    h('div', {class: 'columns'}, card('Ranking', ranking), card('Deciding features', features)),
    h('div', {class: 'columns'}, orbitCard.card, spectrumCard.card));
  let overlaid = null;
  ctx.poll(async () => {
    const d = await api(`/diagnoses/${id}`, {signal: ctx.signal});
    show(status, statusBadge(d.status));
    setProgress(bar, d.progress, d.status);
    stage.textContent = d.stage === 'calibrating'
      ? `fitting the imbalance to the measured 1X (run ${d.calibration.length} of 2)`
      : d.stage === 'library' ? `library: ${computed(d)}` : '';
    if (d.status === 'failed' && !d.ranking?.n_finished) {
      show(verdict, errorBox({title: 'The diagnosis failed', message: d.error || 'see its calibration jobs'}));
      return false;
    }
    const r = d.ranking;
    const waiting = familiesWaiting(d);
    if (r && r.best) {
      show(verdict, waiting.length ? h('p', {class: 'verdict-line', id: 'verdict-waiting'}, h('strong', {}, computed(d)),
        h('span', {class: 'hint'}, ` · no verdict until every family has a finished simulation; waiting for ` +
          waiting.map((f) => FAMILY[f]).join(', '))) : verdictBlock(r, d.status, d.measurement_id));
      show(ranking, rankingTable(r));
      show(features, featuresTable(r));
      if (d.overlay?.best && d.overlay.best.job_id !== overlaid) {
        overlaid = d.overlay.best.job_id;
        overlay(d.overlay, measurement, orbitCard, spectrumCard, ctx.signal);
      }
    } else {
      show(ranking, empty('The ranking appears as the library simulations finish.'));
    }
    return d.status !== 'succeeded' && d.status !== 'failed';
  }, 1500);
}

function verdictBlock(r, status, measurementId) {
  const best = r.best;
  const sev = r.severity?.params || {};
  const value = (k, v) => (k === 'k_p1_ratio' ? `${fmt(v)} k_p2` : LEN(v));
  // a ranking stored before the range existed: the best's neighbours
  const range = (p) => p.range ?? [p.lower_neighbour ?? p.value, p.upper_neighbour ?? p.value];
  const bracket = Object.entries(sev).map(([k, p]) => h('li', {'data-param': k},
    `${(PARAM[k] || ((v) => `${k} = ${fmt(v)}`))(p.value)}`,
    h('span', {class: 'hint'}, ` (range ${value(k, range(p)[0])} .. ${value(k, range(p)[1])}: the grid neighbours ` +
      `around ${(p.within_margin ?? [p.value]).map((v) => value(k, v)).join(', ')}, within the margin` +
      `${p.identified ? '' : '; not identified: every grid value fits'})`)));
  const cannot = r.distinguishable === false;
  return h('div', {},
    h('p', {class: 'verdict-line'}, h('strong', {id: 'verdict-family', 'data-family': r.family}, FAMILY[r.family]),
      ` — confidence ${fmt(r.confidence, 2)}`, status !== 'succeeded' ? h('span', {class: 'hint'}, ' (so far)') : null),
    cannot ? h('p', {class: 'warn', id: 'cannot-tell', style: {color: '#a61e1e', fontWeight: 600}}, `Cannot tell apart from ${r.indistinguishable_from
      .map((f) => FAMILY[f]).join(', ')}: their best hypotheses are within the margin ${fmt(r.margin)} of the distance. ` +
      'Measure more stations (a pedestal, a casing) to separate them.') : null,
    h('p', {}, `best hypothesis: ${best.label} (D = ${fmt(best.distance, 3)} ± ${fmt(best.distance_sd, 3)} ` +
      `over ${best.members} members) `,
      best.job_id ? h('a', {href: `#/compare?ids=${measurementId},${best.job_id}`, class: 'btn btn-small',
        id: 'compare-with-best'}, 'compare measured with best match') : null),
    best.warnings?.length ? h('p', {class: 'warn', id: 'best-flagged', style: {color: '#a61e1e', fontWeight: 600}},
      `The best match is flagged (${warningCodes(best.warnings)}): its simulation lies outside the model's ` +
      'validity, so treat this verdict with caution. ', warningBadge(best.warnings)) : null,
    bracket.length ? h('ul', {class: 'severity'}, bracket) : null,
    r.imbalance ? h('p', {class: 'hint'}, `fitted imbalance e_L = ${LEN(r.imbalance.e_L)}, e_H = ${LEN(r.imbalance.e_H)}` +
      ` (rub hypotheses: ${LEN(r.imbalance.rub_e_L)}, ${LEN(r.imbalance.rub_e_H)})`) : null);
}

function rankingTable(r) {
  return h('table', {class: 'table compact', id: 'ranking-table'},
    h('thead', {}, h('tr', {}, ['#', 'family', 'severity', 'D (mean ± sd of the members)', 'simulation']
      .map((t) => h('th', {}, t)))),
    h('tbody', {}, r.ranking.map((e) => h('tr', {'data-family': e.effective_family},
      h('td', {}, e.rank),
      h('td', {}, FAMILY[e.effective_family], e.effective_family !== e.family
        ? h('span', {class: 'hint'}, ` (asked: ${FAMILY[e.family]}, never touched)`) : null),
      h('td', {}, paramText(e.params)), h('td', {class: 'num'}, `${fmt(e.distance, 3)} ± ${fmt(e.distance_sd, 3)}`),
      h('td', {}, e.job_id ? h('a', {href: `#/result/${e.job_id}`, class: 'mono'}, shortId(e.job_id)) : '—')))),
    h('caption', {class: 'hint'}, `${r.n_finished} of ${r.n_hypotheses} hypotheses; families: ` +
      Object.entries(r.families).map(([f, v]) => `${f} p = ${fmt(v.probability, 2)}`).join(', ')));
}

function featuresTable(r) {
  if (!r.deciding_features.length) return empty('No other family finished yet.');
  return h('div', {},
    h('p', {class: 'hint'}, `what separates ${r.best.label} from ${r.runner_up?.label} (share of the distance gap):`),
    h('table', {class: 'table compact', id: 'features-table'},
      h('thead', {}, h('tr', {}, ['feature', 'measured', 'best', 'runner-up', 'ΔD'].map((t) => h('th', {}, t)))),
      h('tbody', {}, r.deciding_features.map((f) => h('tr', {},
        h('td', {class: 'mono'}, f.key), h('td', {class: 'num'}, fmt(f.measured)), h('td', {class: 'num'}, fmt(f.best)),
        h('td', {class: 'num'}, fmt(f.runner_up)), h('td', {class: 'num'}, fmt(f.contribution, 2)))))));
}

async function overlay(ov, measurement, orbitCard, spectrumCard, signal) {
  const rel = (url) => url.replace(/^\/api\/v1/, '');
  try {
    setStatus(orbitCard, 'loading…');
    const [mo, so] = await Promise.all([api(rel(ov.measured.orbit), {signal}), api(rel(ov.best.orbit), {signal})]);
    setStatus(orbitCard, `${pretty(ov.station)} · measured major ${fmtIn(amplitude(), mo.major)} · ` +
      `${ov.best.label} ${fmtIn(amplitude(), so.major)}`);
    await draw(orbitCard.plot, [
      {type: 'scatter', mode: 'lines', name: 'measured', ...orbitXY(mo), line: {width: 1, color: COLORS[0]}},
      {type: 'scatter', mode: 'lines', name: ov.best.label, ...orbitXY(so), line: {width: 1, color: COLORS[1]}}],
    {...orbitAxes(),
      margin: {l: 60, r: 10, t: 10, b: 60}});
  } catch (e) {
    if (e?.name !== 'AbortError') setStatus(orbitCard, e.message, 'error');
  }
  try {
    setStatus(spectrumCard, 'loading…');
    const maxF = 6 * Math.max(Math.abs(measurement.omega_L), Math.abs(measurement.omega_H)) / (2 * Math.PI);
    const q = `&max_frequency_hz=${Math.ceil(maxF)}`;
    const [ms, ss] = await Promise.all([api(rel(ov.measured.spectrum) + q, {signal}), api(rel(ov.best.spectrum) + q, {signal})]);
    const marks = referenceMarks(referenceLines(ms.omega_L, ms.omega_H), {maxF: Math.ceil(maxF)});
    const amp = convertFor(ms.unit, 'amplitude');
    setStatus(spectrumCard, `${ms.channel} · measured noise floor ${fmtIn(amp, ms.noise_floor)}`);
    await draw(spectrumCard.plot, [
      {type: 'scatter', mode: 'lines', name: 'measured', x: ms.frequency_hz, y: amp.convert(ms.amplitude),
        line: {width: 1, color: COLORS[0]}},
      {type: 'scatter', mode: 'lines', name: ov.best.label, x: ss.frequency_hz, y: amp.convert(ss.amplitude),
        line: {width: 1, color: COLORS[1]}}],
    {xaxis: axis('frequency [Hz]'), yaxis: axis(titled('amplitude', amp.unit), {type: 'log'}), shapes: marks.shapes,
      annotations: marks.annotations, margin: {l: 70, r: 20, t: 25 + 13 * marks.levels, b: 50}});
  } catch (e) {
    if (e?.name !== 'AbortError') setStatus(spectrumCard, e.message, 'error');
  }
}
