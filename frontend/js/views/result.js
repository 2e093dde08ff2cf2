// Result view: the job's status and progress (polled), then time histories, orbits of the
// four discs and both casings, the spectrum with labelled peaks, the full spectrum and the
// fingerprint with units; downloads of the whole result.

import {api} from '../api.js';
import {card, empty, errorBox, factItems, fmt, fmtDuration, fmtTime, h, loading, progressBar, select, setProgress,
  shortId, show, statusBadge} from '../dom.js';
import {axis, COLORS, draw, plotCard, setStatus} from '../plots.js';
import {queryEnum, queryMaximum} from '../schema.js';
import {amplitude, convertFor, fingerprintConversion, fmtIn, frequency, position, titled} from '../units.js';
import {defaultMaxFrequency, downloadLink, orbitAxes, ORBIT_STATIONS, orbitXY, pretty, referenceLines,
  referenceMarks, warningBadge} from './common.js';
import {orbitKeyphasorTraces, runupSection, timebaseKeyphasorTraces} from './runup.js';

/** A job's card: name, id, status badge, progress bar and facts; `update(job)` refreshes it. */
export function jobHeader(job) {
  const bar = progressBar(job.progress, {id: 'job-progress', 'data-testid': 'job-progress'});
  const status = h('span', {id: 'job-status'});
  const facts = h('dl', {class: 'facts'});
  const error = h('div', {class: 'job-error'});
  const el = h('section', {class: 'card', id: 'job-header'},
    h('div', {class: 'job-title'}, h('h1', {}, job.name), h('span', {class: 'mono hint'}, job.id), status),
    bar, facts, error);
  const update = (j) => {
    show(status, statusBadge(j.status));
    setProgress(bar, j.status === 'succeeded' ? 1 : j.progress, j.status);
    show(facts, factItems([['created', fmtTime(j.created_at)], ['started', fmtTime(j.started_at)],
      ['finished', fmtTime(j.finished_at)], ['run time', fmtDuration(j.duration_s)], ['queue', j.queue],
      ['attempts', j.attempts], ['worker', j.worker || '—']]));
    if (j.status === 'failed') {
      show(error, errorBox({title: 'The simulation failed', message: j.error || 'no error message was recorded'}));
    } else show(error);
  };
  update(job);
  return {el, update};
}

export async function resultView(root, {args: [id]}, ctx) {
  show(root, loading('Loading the simulation…'));
  const job = await api(`/simulations/${id}`, {signal: ctx.signal});
  const header = jobHeader(job);
  const body = h('div', {id: 'result-body'});
  show(root, header.el, body);
  if (job.status !== 'succeeded') {
    show(body, job.status === 'failed' ? null : loading(`The simulation is ${job.status}; its plots appear when it is done.`));
    await new Promise((resolve) => {
      ctx.poll(async () => {
        const j = await api(`/simulations/${id}`, {signal: ctx.signal});
        header.update(j);
        if (j.status === 'succeeded') { resolve(); return false; }
        if (j.status === 'failed') { show(body); return false; }
        return true;
      }, 700);
    });
  }
  if (ctx.signal.aborted) return;
  await showResult(body, id, job, ctx);
}

async function showResult(body, id, job, ctx) {
  const {signal} = ctx;
  show(body, loading('Loading the result…'));
  const [result, channels, stations, maxPoints, runupChannels, runupStations] = await Promise.all([
    api(`/simulations/${id}/result`, {signal}),
    queryEnum('/spectrum', 'channel'), queryEnum('/orbit', 'station'), queryMaximum('/channels', 'max_points'),
    queryEnum('/bode', 'channel'), queryEnum('/centerline', 'station')]);
  const scenario = job.scenario || {};
  const omegaL = result.fingerprint.omega_L?.value ?? scenario.operating?.omega_L ?? 0;
  const omegaH = result.fingerprint.omega_H?.value ?? scenario.operating?.omega_H ?? 0;
  const rubOn = !!scenario.faults?.rub?.enabled;
  // a run-up's spectra reach its highest speed: the profile's end or table values count too
  const profile = scenario.operating?.profile || {};
  const fastest = Math.max(Math.abs(omegaL), Math.abs(omegaH), ...[profile.omega_L_end, profile.omega_H_end,
    ...(profile.omega_L || []), ...(profile.omega_H || [])].filter(Number.isFinite).map(Math.abs));

  show(body,
    summaryCard(id, result),
    timeSection(`/simulations/${id}`, channels, rubOn, maxPoints, signal),
    orbitSection(`/simulations/${id}`, stations, signal),
    spectrumSection(id, channels, omegaL, omegaH, signal),
    fullSpectrumSection(id, stations, omegaL, omegaH, signal),
    runupSection(`/simulations/${id}`, runupChannels, runupStations, signal, {name: `${job.name} (${shortId(id)})`,
      maxFrequencyHz: defaultMaxFrequency(fastest, fastest), speedRatio: speedRatio(scenario)}),
    fingerprintCard(result.fingerprint));
}

/** The result's validity warnings: a badge and one line per warning (nothing when clean). */
function warningsBlock(warnings) {
  if (!warnings?.length) return null;
  return h('div', {id: 'result-warnings', class: 'warnings'},
    h('p', {}, warningBadge(warnings, {id: 'result-warning-badge'}),
      ' this run succeeded but lies outside what the model can answer:'),
    h('ul', {}, warnings.map((w) => h('li', {'data-code': w.code}, h('strong', {}, w.code),
      w.time_s !== null && w.time_s !== undefined ? ` at t = ${fmt(w.time_s, 4)} s` : '',
      w.channel ? ` (${w.channel})` : '', `: ${w.message}`))));
}

function summaryCard(id, result) {
  const s = result.summary || {};
  // the robust numbers first: RMS force and contact fraction; the peak moves with the contact onsets
  const rub = Object.entries(s.rub || {}).map(([rotor, r]) =>
    h('tr', {}, h('td', {}, rotor), h('td', {}, fmt(r.rms_force_N)), h('td', {}, fmt(r.contact_fraction)),
      h('td', {}, fmt(r.peak_force_N))));
  return card('Summary',
    warningsBlock(s.warnings),
    h('dl', {class: 'facts'}, factItems(
      [['scenario', s.scenario ?? '—'], ['wall time', fmtDuration(s.wall_time_s)], ['steps', s.steps ?? '—'],
        ['time step', s.step_s ? `${fmt(s.step_s)} s` : '—'], ['stored', `${fmt(result.size_bytes / 1e6, 3)} MB`]])),
    s.method ? h('p', {class: 'hint'}, `method: ${s.method}`) : null,
    rub.length ? h('table', {class: 'table compact', id: 'rub-summary'}, h('thead', {}, h('tr', {}, h('th', {}, 'rub'),
      h('th', {}, 'RMS force [N]'), h('th', {}, 'contact fraction [-]'), h('th', {}, 'peak force [N]'))),
    h('tbody', {}, rub)) : null,
    h('div', {class: 'actions'},
      downloadLink(`/simulations/${id}/download?format=npz`, `dualrotor-${id}.npz`, 'Download NPZ', {id: 'download-npz'}),
      downloadLink(`/simulations/${id}/download?format=csv`, `dualrotor-${id}.csv`, 'Download CSV', {id: 'download-csv'}),
      h('a', {class: 'btn', href: `#/compare?ids=${id}`}, 'Compare with…')));
}

/**
 * omega_H / omega_L of a scenario when it holds along the whole record (constant speeds, or a
 * ramp or table keeping the ratio), else NaN.
 */
function speedRatio(scenario) {
  const op = scenario.operating || {};
  const p = op.profile || {};
  const start = op.omega_H / op.omega_L;
  const ends = p.kind === 'ramp' ? [p.omega_H_end / p.omega_L_end]
    : p.kind === 'table' ? p.omega_L.map((w, i) => p.omega_H[i] / w) : [];
  return ends.every((r) => Math.abs(r - start) < 1e-9 * Math.abs(start)) ? start : NaN;
}

// ------------------------------------------------------------------ time histories
function channelPicker(channels, chosen, onChange) {
  const boxes = channels.map((c) => h('label', {class: 'check'},
    h('input', {type: 'checkbox', value: c, checked: chosen.includes(c)}), ` ${c}`));
  const summary = h('summary', {}, 'channels');
  const details = h('details', {class: 'picker'}, summary, h('div', {class: 'picker-list'}, boxes));
  const sync = () => {
    const picked = boxes.map((b) => b.querySelector('input')).filter((i) => i.checked).map((i) => i.value);
    summary.textContent = `channels (${picked.length})`;
    return picked;
  };
  details.addEventListener('change', () => onChange(sync()));
  sync();
  return details;
}

/** Time histories of a record (`src`: '/simulations/{id}' or '/measurements/{id}') with keyphasor dots. */
export function timeSection(src, channels, rubOn, maxPoints, signal) {
  const id = src.split('/').pop();
  const displacement = plotCard('plot-time', 'Time histories: displacements', {csvName: `time-${shortId(id)}`});
  const force = plotCard('plot-force', 'Time histories: blade-casing rub', {csvName: `rub-${shortId(id)}`});
  const probes = channels.filter((c) => !c.startsWith('rub_'));
  let chosen = ['LP_turbine_disc.x', 'HP_turbine_disc.x'].filter((c) => probes.includes(c));
  if (!chosen.length) chosen = probes.slice(0, 2);
  let points = Math.min(4000, maxPoints || 4000);
  const pointsSelect = select([1000, 2000, 4000, 10000, 20000].filter((n) => !maxPoints || n <= maxPoints)
    .map((n) => [n, `${n} points`]), points, {'aria-label': 'points per channel'});
  pointsSelect.addEventListener('change', () => { points = Number(pointsSelect.value); load(); });
  const forceScale = select([['linear', 'linear'], ['log', 'log']], 'linear', {id: 'force-scale', 'aria-label': 'force scale'});
  forceScale.addEventListener('change', load);
  force.controls.append(forceScale);
  displacement.controls.append(channelPicker(probes, chosen,
    (picked) => { chosen = picked; load(); }), pointsSelect);

  let seq = 0;
  async function load() {
    const mine = ++seq;
    const rubChannels = ['rub_L.force', 'rub_H.force', 'rub_L.contacts', 'rub_H.contacts'];
    const names = [...chosen, ...(rubOn ? rubChannels : [])];
    setStatus(displacement, 'loading…');
    try {
      const data = await api(`${src}/channels?names=${names.join(',')}&max_points=${points}`, {signal});
      if (mine !== seq) return;
      setStatus(displacement, data.downsampled
        ? `${data.n_samples} samples shown as min/max of ${data.bucket_size}-sample buckets (every peak kept); zoom to inspect`
        : `${data.n_samples} samples at ${fmt(data.sample_rate)} Hz`);
      const pos = position();
      const traces = chosen.map((c, i) => ({type: 'scatter', mode: 'lines', name: c, x: data.t,
        y: pos.convert(data.channels[c].values), line: {width: 1, color: COLORS[i % COLORS.length]}}));
      traces.push(...timebaseKeyphasorTraces(data, chosen, pos.convert));
      await draw(displacement.plot, traces, {xaxis: axis('t [s]'), yaxis: axis(titled('displacement', pos.unit)),
        margin: {l: 70, r: 20, t: 20, b: 50}});
      if (!rubOn) return;
      const forceTraces = ['rub_L.force', 'rub_H.force'].map((c, i) => ({type: 'scatter', mode: 'lines',
        name: `${c} [N]`, x: data.t, y: data.channels[c].values, line: {width: 1, color: COLORS[i + 1]}}));
      // blades in contact of both rotors (the HP blades are the ones that rub in most runs)
      const contacts = ['rub_L.contacts', 'rub_H.contacts'];
      contacts.forEach((c, i) => forceTraces.push({type: 'scatter', mode: 'lines', name: `${c} [-]`, x: data.t,
        yaxis: 'y2', y: data.channels[c].values, line: {width: 1, dash: 'dot', color: COLORS[i + 1]}}));
      const most = Math.max(1, ...contacts.flatMap((c) => data.channels[c].values));
      await draw(force.plot, forceTraces, {xaxis: axis('t [s]'), yaxis: axis('normal force [N]', {type: forceScale.value}),
        // whole blades: integer ticks, about five of them
        yaxis2: axis('blades in contact [-]', {overlaying: 'y', side: 'right', showgrid: false, rangemode: 'tozero',
          tick0: 0, dtick: Math.max(1, Math.ceil(most / 5)), tickformat: 'd'}),
        margin: {l: 70, r: 60, t: 20, b: 50}});
    } catch (e) {
      if (e?.name !== 'AbortError') setStatus(displacement, `could not load the channels: ${e.message}`, 'error');
    }
  }
  load();
  // rubOn null: a record without rub channels (a measurement)
  return h('div', {class: 'section'}, displacement.card, rubOn ? force.card : rubOn === null ? null
    : h('p', {class: 'hint'}, 'Blade-casing rub is off in this scenario: its force channels are zero (not plotted).'));
}

// ------------------------------------------------------------------ orbits
/** Orbits of a record's stations (`src` as timeSection's) with the keyphasor dots of both rotors. */
export function orbitSection(src, stations, signal) {
  const id = src.split('/').pop();
  const filter = select([['raw', 'raw'], ['1X_L', '1X of the LP rotor'], ['1X_H', '1X of the HP rotor']], 'raw',
    {id: 'orbit-filter', 'aria-label': 'orbit filter'});
  const cards = ORBIT_STATIONS.filter((s) => !stations.length || stations.includes(s))
    .map((s) => [s, plotCard(`orbit-${s}`, pretty(s), {csvName: `orbit-${s}-${shortId(id)}`, small: true})]);
  let seq = 0;
  async function load() {
    const mine = ++seq;
    await Promise.all(cards.map(async ([station, c]) => {
      setStatus(c, 'loading…');
      try {
        const o = await api(`${src}/orbit?station=${station}&filter=${filter.value}`, {signal});
        if (mine !== seq) return;
        // the semi-axes are amplitudes: pk-pk units show the whole axis
        setStatus(c, `${o.whirl} whirl · major ${fmtIn(amplitude(), o.major)} · minor ${fmtIn(amplitude(), o.minor)}`);
        const n = o.x.length;
        const {x, y} = orbitXY(o);
        await draw(c.plot, [
          {type: 'scatter', mode: 'lines', name: `${station} (${o.filter})`, x, y, line: {width: 1, color: COLORS[0]}},
          {type: 'scatter', mode: 'markers', name: 'last sample', x: n ? [x[n - 1]] : [], y: n ? [y[n - 1]] : [],
            marker: {color: COLORS[1], size: 7}, meta: {csv: false}},
          ...orbitKeyphasorTraces(o),
        ], {...orbitAxes(), showlegend: false,
          margin: {l: 60, r: 10, t: 10, b: 45}});
      } catch (e) {
        if (e?.name !== 'AbortError') setStatus(c, e.message, 'error');
      }
    }));
  }
  filter.addEventListener('change', load);
  load();
  return h('section', {class: 'section'},
    h('header', {class: 'section-head'}, h('h2', {}, 'Orbits'), h('label', {}, 'filter ', filter)),
    h('div', {class: 'grid-3'}, cards.map(([, c]) => c.card)));
}

// ------------------------------------------------------------------ spectra
function spectrumSection(id, channels, omegaL, omegaH, signal) {
  const c = plotCard('plot-spectrum', 'Spectrum with labelled peaks', {csvName: `spectrum-${shortId(id)}`, tall: true});
  const channel = select(channels, 'LP_turbine_disc.x', {id: 'spectrum-channel', 'aria-label': 'channel'});
  const maxF = h('input', {type: 'text', inputmode: 'decimal', size: 6, value: defaultMaxFrequency(omegaL, omegaH),
    id: 'spectrum-max-f', 'aria-label': 'highest frequency [Hz]'});
  const scale = select([['log', 'log'], ['linear', 'linear']], 'log', {'aria-label': 'amplitude scale'});
  c.controls.append(channel, h('label', {}, 'up to ', maxF, ' Hz'), scale);
  const peaksTable = h('div', {class: 'table-wrap', id: 'peaks-table'});
  let seq = 0;
  async function load() {
    const mine = ++seq;
    setStatus(c, 'loading…');
    try {
      const limit = Number(maxF.value) > 0 ? `&max_frequency_hz=${Number(maxF.value)}` : '';
      const s = await api(`/simulations/${id}/spectrum?channel=${channel.value}${limit}`, {signal});
      if (mine !== seq) return;
      const amp = convertFor(s.unit, 'amplitude');
      const hz = frequency();
      const {unit} = amp;
      const top = [...s.peaks].sort((a, b) => b.amplitude - a.amplitude).slice(0, 8);
      const labelled = top.filter((p) => p.line_omega !== null);   // lines clear of the noise floor
      const marks = referenceMarks(referenceLines(s.omega_L, s.omega_H), {maxF: s.frequency_hz.at(-1)});
      setStatus(c, `${s.channel} · ${s.n_samples} samples · ${s.window} window · noise floor ${fmtIn(amp, s.noise_floor)}` +
        (s.downsampled ? ' · bins merged by peak hold' : ''));
      await draw(c.plot, [
        {type: 'scatter', mode: 'lines', name: `${s.channel} [${unit}]`, x: s.frequency_hz, y: amp.convert(s.amplitude),
          line: {width: 1, color: COLORS[0]}},
        {type: 'scatter', mode: 'markers', name: 'peaks', x: s.peaks.map((p) => p.frequency_hz),
          y: amp.convert(s.peaks.map((p) => p.amplitude)), text: s.peaks.map((p) => p.label),
          marker: {color: '#c92a2a', size: 6}, hovertemplate: `%{text}<br>%{x:.2f} Hz<br>%{y:.4g} ${unit}<extra></extra>`},
        {type: 'scatter', mode: 'text', name: 'peak labels', x: labelled.map((p) => p.frequency_hz),
          y: amp.convert(labelled.map((p) => p.amplitude)), text: labelled.map((p) => p.label), textposition: 'top center',
          textfont: {size: 11, color: '#c92a2a'}, hoverinfo: 'skip', showlegend: false, meta: {csv: false}},
      ], {xaxis: axis('frequency [Hz]'), yaxis: axis(`amplitude [${unit}]`, {type: scale.value}),
        shapes: marks.shapes, annotations: marks.annotations, margin: {l: 70, r: 20, t: 25 + 13 * marks.levels, b: 50}});
      show(peaksTable, s.peaks.length ? h('table', {class: 'table compact'},
        h('thead', {}, h('tr', {}, ['label', 'frequency [Hz]', `amplitude [${unit}]`, 'line frequency [Hz]',
          'deviation [Hz]'].map((t) => h('th', {}, t)))),
        h('tbody', {}, s.peaks.map((p) => h('tr', {}, h('td', {}, p.label), h('td', {}, fmt(p.frequency_hz)),
          h('td', {}, fmt(amp.convert(p.amplitude))), h('td', {}, fmt(hz.convert(p.line_omega))),
          h('td', {}, fmt(hz.convert(p.deviation))))))) : empty('No peak above the threshold.'));
    } catch (e) {
      if (e?.name !== 'AbortError') setStatus(c, e.message, 'error');
    }
  }
  channel.addEventListener('change', load);
  scale.addEventListener('change', load);
  maxF.addEventListener('change', load);
  load();
  c.card.append(h('details', {class: 'peaks'}, h('summary', {}, 'peaks table'), peaksTable));
  return c.card;
}

function fullSpectrumSection(id, stations, omegaL, omegaH, signal) {
  const c = plotCard('plot-full-spectrum', 'Full spectrum (forward > 0, backward < 0)',
    {csvName: `full-spectrum-${shortId(id)}`});
  const station = select(stations.length ? stations : ORBIT_STATIONS, 'LP_turbine_disc', {id: 'full-spectrum-station',
    'aria-label': 'station'});
  const scale = select([['log', 'log'], ['linear', 'linear']], 'log', {'aria-label': 'amplitude scale'});
  // a dry whirl can sit far above the speeds (492 Hz at 42 Hz shafts): the range is the user's
  const maxFInput = h('input', {type: 'text', inputmode: 'decimal', size: 6, value: defaultMaxFrequency(omegaL, omegaH),
    id: 'full-spectrum-max-f', 'aria-label': 'highest frequency [Hz]'});
  c.controls.append(station, h('label', {}, '± ', maxFInput, ' Hz'), scale);
  let seq = 0;
  async function load() {
    const mine = ++seq;
    const maxF = Number(maxFInput.value) > 0 ? Number(maxFInput.value) : defaultMaxFrequency(omegaL, omegaH);
    setStatus(c, 'loading…');
    try {
      const s = await api(`/simulations/${id}/full-spectrum?station=${station.value}&max_frequency_hz=${maxF}`, {signal});
      if (mine !== seq) return;
      const marks = referenceMarks(referenceLines(omegaL, omegaH).slice(0, 3), {mirror: true, maxF});
      const amp = convertFor(s.unit, 'amplitude');
      setStatus(c, `${s.station} · forward share ${fmt(s.forward_share)} · backward share ${fmt(s.backward_share)}`);
      await draw(c.plot, [{type: 'scatter', mode: 'lines', name: `${s.station} x + i y [${amp.unit}]`, x: s.frequency_hz,
        y: amp.convert(s.amplitude), line: {width: 1, color: COLORS[2]}}],
      {xaxis: axis('frequency [Hz] (negative = backward whirl)'), yaxis: axis(titled('amplitude', amp.unit), {type: scale.value}),
        shapes: marks.shapes, annotations: marks.annotations, margin: {l: 70, r: 20, t: 25 + 13 * marks.levels, b: 50}});
    } catch (e) {
      if (e?.name !== 'AbortError') setStatus(c, e.message, 'error');
    }
  }
  station.addEventListener('change', load);
  scale.addEventListener('change', load);
  maxFInput.addEventListener('change', load);
  load();
  return c.card;
}

// ------------------------------------------------------------------ fingerprint
function fingerprintCard(fingerprint) {
  const filter = h('input', {type: 'search', placeholder: 'filter keys, e.g. rub_ or orbit', id: 'fingerprint-filter',
    'aria-label': 'filter fingerprint keys'});
  const rows = Object.entries(fingerprint).map(([key, f]) => {
    const conv = fingerprintConversion(key, f.unit, f.description);
    return h('tr', {'data-key': key}, h('td', {class: 'mono'}, key),
      h('td', {class: 'num', title: f.value === null ? 'undefined' : `${f.value} ${f.unit} (SI)`}, fmt(conv.convert(f.value))),
      h('td', {}, conv.unit), h('td', {class: 'hint'}, f.description));
  });
  const tbody = h('tbody', {}, rows);
  filter.addEventListener('input', () => {
    const q = filter.value.trim().toLowerCase();
    for (const r of rows) r.hidden = q && !r.dataset.key.toLowerCase().includes(q);
  });
  return h('section', {class: 'card', id: 'fingerprint'},
    h('header', {class: 'card-head'}, h('h2', {}, 'Fingerprint'), filter),
    h('div', {class: 'table-wrap tall'}, h('table', {class: 'table compact', id: 'fingerprint-table'},
      h('thead', {}, h('tr', {}, ['key', 'value', 'unit', 'meaning'].map((t) => h('th', {}, t)))), tbody)));
}
