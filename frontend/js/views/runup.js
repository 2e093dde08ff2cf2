// Run-up views of a result or a measurement (the same API under /simulations/{id} and
// /measurements/{id}): Bode (an order's amplitude and phase lag against speed, two stacked
// plots), polar (the same vectors, phase lag plotted as ADRE does), cascade and full cascade
// (spectra against speed, in Hz or orders), and the shaft centreline (mean position against
// speed); one control bar picks the channel, station, keyphasor rotor and order for all of
// them.  drawBode/drawPolar also draw the compare view's overlays of several records.

import {api} from '../api.js';
import {fmt, h, select} from '../dom.js';
import {axis, COLORS, draw, plotCard, setStatus} from '../plots.js';
import {convertFor, PHASE_UNIT, position, speed, titled} from '../units.js';
import {orbitAxes, orbitXY} from './common.js';

export const ROTORS = [['LP', 'LP rotor (keyphasor L)'], ['HP', 'HP rotor (keyphasor H)']];
export const ORDERS = [['1', '1X'], ['2', '2X'], ['0.5', '0.5X']];
const ORDER_LINES = [0.5, 1, 2];

/** Orders as analysts write them: 1X, 2X, 0.5X. */
export const orderName = (order) => `${fmt(Number(order))}X`;

/**
 * The fewest revolutions per vector N that keep the other rotor's 1X out of order n: its line
 * sits at r = |omega_other / omega| orders and leaks |sinc((r - n) N)| into n, zero when
 * (r - n) N is whole (docs/analyst-guide.md, "Order tracking a time signal"); N also holds
 * whole cycles of n (even for 0.5X).  Null when no N up to `most` does it (the line sits on the
 * order, or the ratio changes along the record): the API's default then.
 */
export function leakFreeRevolutions(ratio, order, most = 24) {
  if (!Number.isFinite(ratio) || ratio <= 0 || Math.abs(ratio - order) < 1e-9) return null;
  for (let n = 1; n <= most; n++) {
    const cycles = n * order;
    const offset = (ratio - order) * n;
    if (Math.abs(cycles - Math.round(cycles)) < 1e-9 && Math.abs(offset - Math.round(offset)) < 1e-6) return n;
  }
  return null;
}

/** The query of a Bode/polar request from the controls' state. */
export const bodeQuery = (s) => `channel=${encodeURIComponent(s.channel)}&rotor=${s.rotor}&order=${s.order}` +
  (Number(s.revolutions) > 0 ? `&revolutions=${Number(s.revolutions)}` : '');

/**
 * Where the polar's phase lag runs: against the rotation (ADRE / System 1).  Viewed as the
 * orbits are (x up, y across) a positive speed turns clockwise, so its lag runs counter-
 * clockwise from the probe at the top.
 */
export const lagDirection = (speedRadS) => (speedRadS < 0 ? 'clockwise' : 'counterclockwise');

/** The convention line every polar plot carries. */
export function polarConvention(speedRadS) {
  const rotation = speedRadS < 0 ? 'counterclockwise' : 'clockwise';
  return `phase lag [${PHASE_UNIT}] from the keyphasor to the next positive peak, 0° at the probe (top), ` +
    `increasing against rotation (rotation ${rotation} in this view, x up, y across)`;
}

/**
 * A readable range for a speed axis whose speeds are all the same (a constant-speed record:
 * its windows' mean speeds differ by rounding only); undefined (autorange) otherwise.
 */
export function steadyRange(values) {
  const finite = values.filter(Number.isFinite);
  if (!finite.length) return undefined;
  const lo = Math.min(...finite);
  const hi = Math.max(...finite);
  const mid = (lo + hi) / 2;
  if (hi - lo > 1e-6 * Math.abs(mid)) return undefined;
  const half = Math.max(0.05 * Math.abs(mid), 1e-9);
  return [mid - half, mid + half];
}

/** Bode of one or more answers of /bode: amplitude on top, phase lag below, one speed axis. */
export function drawBode(div, answers, names) {
  const sp = speed();
  const amp = convertFor(answers[0]?.unit || 'm', 'amplitude');
  const traces = [];
  answers.forEach((b, i) => {
    const color = COLORS[i % COLORS.length];
    const x = sp.convert(b.speed_rad_s);
    const mode = b.n_points > 200 ? 'lines' : 'lines+markers';
    traces.push({type: 'scatter', mode, name: `${names[i]} amplitude`, legendgroup: names[i], x,
      y: amp.convert(b.amplitude), line: {width: 1.5, color}, marker: {size: 4}});
    traces.push({type: 'scatter', mode: 'markers', name: `${names[i]} phase lag`, legendgroup: names[i], showlegend: false,
      x, y: b.phase_lag_deg, yaxis: 'y2', marker: {size: 4, color}});
  });
  const order = answers[0] ? orderName(answers[0].order) : '';
  const range = steadyRange(traces.flatMap((t) => t.x));
  return draw(div, traces, {
    uirevision: answers.map((b) => `${b.channel}/${b.rotor}/${b.order}`).join(),
    xaxis: axis(titled(`${answers[0]?.rotor ?? ''} speed`, sp.unit), {anchor: 'y2', ...(range ? {range} : {})}),
    yaxis: axis(titled(`${order} amplitude`, amp.unit), {domain: [0.55, 1], rangemode: 'tozero'}),
    yaxis2: axis(titled(`${order} phase lag`, PHASE_UNIT), {domain: [0, 0.45], range: [0, 360], dtick: 90, anchor: 'x'}),
    margin: {l: 75, r: 20, t: 20, b: 50}});
}

/** Polar of one or more answers of /polar: the vectors, radius the amplitude, angle the phase lag. */
export function drawPolar(div, answers, names) {
  const amp = convertFor(answers[0]?.unit || 'm', 'amplitude');
  const sp = speed();
  const first = answers.find((b) => b.n_points) || answers[0];
  const sign = first?.speed_rad_s?.[0] ?? 1;
  const traces = answers.map((b, i) => ({type: 'scatterpolar', mode: b.n_points > 200 ? 'lines' : 'lines+markers',
    name: names[i], r: amp.convert(b.amplitude), theta: b.phase_lag_deg, customdata: sp.convert(b.speed_rad_s),
    line: {width: 1.5, color: COLORS[i % COLORS.length]}, marker: {size: 4},
    hovertemplate: `%{r:.4g} ${amp.unit} ∠ %{theta:.1f}°<br>%{customdata:.4g} ${sp.unit}<extra>${names[i]}</extra>`}));
  return draw(div, traces, {
    // a new channel, rotor or order starts from its own radial range
    uirevision: answers.map((b) => `${b.channel}/${b.rotor}/${b.order}`).join(),
    polar: {angularaxis: {rotation: 90, direction: lagDirection(sign), dtick: 30, ticksuffix: '°'},
      radialaxis: {title: {text: titled(`${first ? orderName(first.order) : ''} amplitude`, amp.unit)}, angle: 0,
        tickangle: 0, exponentformat: 'SI'}},
    annotations: [{text: polarConvention(sign).replace(', increasing', ',<br>increasing'), showarrow: false,
      xref: 'paper', yref: 'paper', x: 0, y: -0.14, xanchor: 'left', align: 'left', font: {size: 10, color: '#6c757d'}}],
    margin: {l: 40, r: 40, t: 30, b: 80}});
}

/** Order lines over a cascade: n x speed in Hz (axis hz) or the order itself (axis order). */
function orderLines(c, ys, rotor) {
  return ORDER_LINES.map((n) => ({type: 'scatter', mode: 'lines', name: `${orderName(n)} ${rotor}`, meta: {csv: false},
    x: c.axis === 'order' ? ys.map(() => n) : c.speed_rad_s.map((w) => (n * Math.abs(w)) / (2 * Math.PI)), y: ys,
    line: {color: '#ffffff', width: 1, dash: 'dot'}, hoverinfo: 'name'}));
}

/** Cascade or full cascade (answers of /cascade, /full-cascade) as a speed-frequency map. */
export function drawCascade(div, c, {log = false, full = false} = {}) {
  const sp = speed();
  const amp = convertFor(c.unit, 'amplitude');
  // at constant speed the rows stand at one speed: they are drawn against time instead
  const steady = steadyRange(c.speed_rad_s) !== undefined;
  const ys = steady ? c.time_s : sp.convert(c.speed_rad_s);
  const yTitle = steady ? 't [s] (constant speed)' : titled(`${c.rotor} speed`, sp.unit);
  const bins = c.axis === 'order' ? c.order : c.frequency_hz;
  const values = amp.convert(c.amplitude);
  const z = log ? values.map((row) => row.map((v) => (v > 0 ? Math.log10(v) : null))) : values;
  const what = full ? 'whirl amplitude' : 'amplitude';
  const xTitle = c.axis === 'order' ? `order of the ${c.rotor} rotor [-]` : 'frequency [Hz]';
  return draw(div, [{type: 'heatmap', name: c.channel || c.station, x: bins, y: ys, z, colorscale: 'Viridis',
    colorbar: {title: {text: titled(log ? `log10 ${what}` : what, amp.unit)}},
    hovertemplate: `%{x:.4g}<br>%{y:.4g} ${steady ? 's' : sp.unit}<br>%{z:.4g}<extra></extra>`}, ...orderLines(c, ys, c.rotor)],
  {xaxis: axis(full ? `${xTitle} (negative = backward whirl)` : xTitle, {range: [bins[0], bins.at(-1)]}),
    yaxis: axis(yTitle), showlegend: false, uirevision: `${c.channel || c.station}/${c.rotor}/${c.axis}`,
    margin: {l: 75, r: 20, t: 20, b: 50}});
}

/** Shaft centreline (answer of /centerline): the mean position, coloured by speed. */
export function drawCenterline(div, c) {
  const sp = speed();
  const {x, y} = orbitXY({x: c.x_m, y: c.y_m});
  const pos = position();
  return draw(div, [{type: 'scatter', mode: 'lines+markers', name: `${c.station} mean position`, x, y,
    line: {width: 1, color: '#adb5bd'},
    marker: {size: 6, color: sp.convert(c.speed_rad_s), colorscale: 'Viridis', showscale: true,
      ...(steadyRange(c.speed_rad_s) ? (([cmin, cmax]) => ({cmin, cmax}))(steadyRange(sp.convert(c.speed_rad_s))) : {}),
      colorbar: {title: {text: titled(`${c.rotor} speed`, sp.unit)}}},
    customdata: sp.convert(c.speed_rad_s),
    hovertemplate: `y %{x:.4g} ${pos.unit}, x %{y:.4g} ${pos.unit}<br>%{customdata:.4g} ${sp.unit}<extra></extra>`}],
  {...orbitAxes(), showlegend: false, margin: {l: 70, r: 20, t: 20, b: 50}});
}

/** Linear interpolation of (xs, ys) at t; null outside. */
export function interpolate(xs, ys, t) {
  if (!xs.length || t < xs[0] || t > xs.at(-1)) return null;
  let lo = 0;
  let hi = xs.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (xs[mid] <= t) lo = mid; else hi = mid;
  }
  const span = xs[hi] - xs[lo];
  return span > 0 ? ys[lo] + ((ys[hi] - ys[lo]) * (t - xs[lo])) / span : ys[lo];
}

/** Marker traces of the keyphasor events of both rotors, `at(marks)` giving their {x, y}. */
export function keyphasorTraces(keyphasor, at) {
  return ROTORS.map(([rotor], i) => [rotor, keyphasor?.[rotor], i]).filter(([, k]) => k?.times_s?.length)
    .map(([rotor, k, i]) => ({type: 'scatter', mode: 'markers', name: `keyphasor ${rotor}`, ...at(k),
      marker: {size: 7, color: ['#212529', '#e8590c'][i], symbol: 'circle'}, meta: {csv: false, keyphasor: rotor},
      hovertemplate: `keyphasor ${rotor}<extra></extra>`}));
}

/** The control bar shared by the run-up plots; `onChange(state)` runs on every change. */
function controls(channels, stations, maxFrequencyHz, speedRatio, onChange) {
  const channel = select(channels, channels.includes('LP_turbine_disc.x') ? 'LP_turbine_disc.x' : channels[0],
    {id: 'runup-channel', 'aria-label': 'channel'});
  const station = select(stations, stations.includes('LP_turbine_disc') ? 'LP_turbine_disc' : stations[0],
    {id: 'runup-station', 'aria-label': 'station'});
  const rotor = select(ROTORS, 'LP', {id: 'runup-rotor', 'aria-label': 'keyphasor rotor'});
  const order = select(ORDERS, '1', {id: 'runup-order', 'aria-label': 'order'});
  const revolutions = revolutionsInput('runup-revolutions', speedRatio, rotor, order);
  const cascadeAxis = select([['hz', 'Hz'], ['order', 'orders']], 'hz', {id: 'runup-axis', 'aria-label': 'cascade axis'});
  const scale = select([['linear', 'linear'], ['log', 'log']], 'linear', {id: 'runup-scale', 'aria-label': 'cascade scale'});
  const maxF = h('input', {type: 'text', inputmode: 'decimal', size: 5, value: maxFrequencyHz, id: 'runup-max-f',
    'aria-label': 'highest cascade frequency [Hz]'});
  const state = () => ({channel: channel.value, station: station.value, rotor: rotor.value, order: order.value,
    revolutions: revolutions.value.trim(), axis: cascadeAxis.value, log: scale.value === 'log',
    maxF: Number(maxF.value) > 0 ? Number(maxF.value) : maxFrequencyHz});
  const el = h('div', {class: 'plot-controls runup-controls', id: 'runup-controls'},
    h('label', {}, 'channel ', channel), h('label', {}, 'station ', station), h('label', {}, 'keyphasor ', rotor),
    h('label', {}, 'order ', order), h('label', {}, 'revolutions per vector ', revolutions),
    h('label', {}, 'cascade axis ', cascadeAxis), h('label', {}, 'up to ', maxF, ' Hz'), h('label', {}, 'colour ', scale));
  el.addEventListener('change', () => onChange(state()));
  return {el, state};
}

/**
 * The revolutions-per-vector field: filled with leakFreeRevolutions for the rotor and order
 * chosen (omega_H / omega_L = `speedRatio`) until the user types a value of their own.
 */
export function revolutionsInput(id, speedRatio, rotor, order) {
  const input = h('input', {type: 'text', inputmode: 'numeric', size: 4, id, placeholder: 'auto',
    'aria-label': 'revolutions per vector', title: 'revolutions per vector: chosen so that the other rotor\'s 1X ' +
      'does not leak into the order (empty: the API\'s default)'});
  let typed = false;
  input.addEventListener('input', () => { typed = true; });
  const suggest = () => {
    if (typed) return;
    const ratio = rotor.value === 'HP' ? 1 / Math.abs(speedRatio) : Math.abs(speedRatio);
    input.value = leakFreeRevolutions(ratio, Number(order.value)) ?? '';
  };
  // before the change handlers that read it (capture phase)
  for (const el of [rotor, order]) el.addEventListener('change', suggest, true);
  suggest();
  return input;
}

/** A plot's loader: status while it loads, the error in the status line, stale answers dropped. */
function loader(card, what, fetchAndDraw) {
  let seq = 0;
  return async (state) => {
    const mine = ++seq;
    setStatus(card, `computing the ${what}…`, 'loading');
    try {
      const status = await fetchAndDraw(state, () => mine !== seq);
      if (mine === seq) setStatus(card, status || '');
    } catch (e) {
      if (e?.name !== 'AbortError' && mine === seq) setStatus(card, e.message, 'error');
    }
  };
}

const keyphasorText = (k) => `keyphasor: ${k.source} (${k.phase_reference})`;

/**
 * The run-up section of a record: `src` is its API path ('/simulations/{id}' or
 * '/measurements/{id}'), `channels` and `stations` what its answers accept.
 */
export function runupSection(src, channels, stations, signal,
  {name = 'this record', maxFrequencyHz = 300, speedRatio = NaN} = {}) {
  const bode = plotCard('plot-bode', 'Bode: amplitude and phase lag against speed', {csvName: 'bode', tall: true});
  const polar = plotCard('plot-polar', 'Polar: the order\'s vector', {csvName: 'polar', tall: true});
  const cascadeCard = plotCard('plot-cascade', 'Cascade: spectra against speed', {csvName: 'cascade', tall: true});
  const fullCard = plotCard('plot-full-cascade', 'Full cascade: forward (> 0) and backward (< 0) whirl against speed',
    {csvName: 'full-cascade', tall: true});
  const centreCard = plotCard('plot-centerline', 'Shaft centreline: mean position against speed', {csvName: 'centerline'});
  // records drawn over this one's Bode and polar (section.overlay(src, name)), same query
  const overlays = [];
  const overlaid = (answer, s) => Promise.all([src, ...overlays.map((o) => o.src)]
    .map((path) => api(`${path}/${answer}?${bodeQuery(s)}`, {signal})));
  const vectors = (b) => `${b.channel} · ${orderName(b.order)} of ${b.rotor} · ${b.n_points} vectors of ` +
    `${b.revolutions_per_window} rev · ${keyphasorText(b.keyphasor)}${b.note ? ` · ${b.note}` : ''}`;
  const loads = [
    loader(bode, 'Bode', async (s, stale) => {
      const [b, ...more] = await overlaid('bode', s);
      if (stale()) return null;
      await drawBode(bode.plot, [b, ...more], [name, ...overlays.map((o) => o.name)]);
      return vectors(b);
    }),
    loader(polar, 'polar plot', async (s, stale) => {
      const [b, ...more] = await overlaid('polar', s);
      if (stale()) return null;
      await drawPolar(polar.plot, [b, ...more], [name, ...overlays.map((o) => o.name)]);
      return vectors(b);
    }),
    loader(cascadeCard, 'cascade', async (s, stale) => {
      const c = await api(`${src}/cascade?channel=${encodeURIComponent(s.channel)}&rotor=${s.rotor}&axis=${s.axis}` +
        `&max_frequency_hz=${s.maxF}`, {signal});
      if (stale()) return null;
      await drawCascade(cascadeCard.plot, c, {log: s.log});
      return `${c.channel} · ${c.n_windows} windows of ${fmt(c.window_s)} s (${c.window})` +
        `${c.downsampled ? ' · bins merged by peak hold' : ''} · dotted: 0.5X, 1X, 2X of ${c.rotor}`;
    }),
    loader(fullCard, 'full cascade', async (s, stale) => {
      const c = await api(`${src}/full-cascade?station=${s.station}&rotor=${s.rotor}&axis=${s.axis}` +
        `&max_frequency_hz=${s.maxF}`, {signal});
      if (stale()) return null;
      await drawCascade(fullCard.plot, c, {log: s.log, full: true});
      const back = c.backward_share.filter((v) => v !== null);
      return `${c.station} · ${c.n_windows} windows of ${fmt(c.window_s)} s · backward share ` +
        `${fmt(Math.min(...back), 2)}–${fmt(Math.max(...back), 2)}`;
    }),
    loader(centreCard, 'centreline', async (s, stale) => {
      const c = await api(`${src}/centerline?station=${s.station}&rotor=${s.rotor}`, {signal});
      if (stale()) return null;
      await drawCenterline(centreCard.plot, c);
      return `${c.station} · ${c.n_points} means of ${c.revolutions_per_point} rev` + (c.note ? ` · note: ${c.note}` : '');
    }),
  ];
  const bar = controls(channels, stations, maxFrequencyHz, speedRatio, (s) => loads.forEach((load) => load(s)));
  loads.forEach((load) => load(bar.state()));
  const section = h('section', {class: 'section', id: 'runup'},
    h('header', {class: 'section-head'}, h('h2', {}, 'Run-up: Bode, polar, cascade, centreline')),
    h('div', {class: 'card'}, bar.el, h('p', {class: 'hint'}, 'Vectors are tracked against the chosen rotor\'s ' +
      'keyphasor.  The other rotor\'s 1X leaks into an order unless each vector spans N revolutions with ' +
      '(r − n) N whole (r: its line in orders, n: the order); N is filled in for this record\'s speed ratio ' +
      '(5 for 1X at η = 1.2); empty: the API\'s default.')),
    h('div', {class: 'columns'}, bode.card, polar.card), cascadeCard.card, fullCard.card, centreCard.card);
  /** Draw the record at API path `other` over the Bode and polar, named `otherName`. */
  section.overlay = (other, otherName) => {
    overlays.push({src: other, name: otherName});
    loads.slice(0, 2).forEach((load) => load(bar.state()));
  };
  return section;
}

/** The keyphasor dots of an orbit answer (`o.keyphasor[rotor].x/y`), as orbit plot traces. */
export const orbitKeyphasorTraces = (o) => keyphasorTraces(o.keyphasor, (k) => orbitXY({x: k.x, y: k.y}));

/** The keyphasor dots on the displayed waveforms of a /channels answer. */
export function timebaseKeyphasorTraces(data, names, convert) {
  return keyphasorTraces(data.keyphasor, (k) => {
    const x = [];
    const y = [];
    for (const name of names) {
      const values = data.channels[name]?.values || [];
      for (const t of k.times_s) { x.push(t); y.push(convert(interpolate(data.t, values, t))); }
      x.push(null); y.push(null);
    }
    return {x, y};
  });
}
