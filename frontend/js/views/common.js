// Pieces shared by the result, compare, sweep and study views.

import {api, download, token} from '../api.js';
import {h} from '../dom.js';
import {axis} from '../plots.js';
import {position, titled} from '../units.js';

/** Stations whose orbits are drawn: the discs and casings of the server's station list. */
export const ORBIT_STATIONS = await api('/stations')
  .then(({items}) => items.filter((s) => s.kind === 'disc' || s.kind === 'casing').map((s) => s.name))
  .catch((e) => { console.error('station list unavailable:', e); return []; });

export const pretty = (station) => station.replace(/_/g, ' ');

/**
 * Orbits as analysts draw them: the scenario's x (vertical, docs/model.md) up and y (lateral)
 * across, so a plot's horizontal data is the orbit's y.  Viewed that way a positive speed,
 * which turns x towards y, whirls clockwise.  Coordinates in the chosen position unit.
 */
export const orbitXY = (o) => {
  const p = position();
  return {x: p.convert(o.y), y: p.convert(o.x)};
};

/** The axes of an orbit plot: titles with the position unit, equal scales. */
export function orbitAxes() {
  const {unit} = position();
  // fixed margins: auto margins and a locked aspect ratio can chase each other
  return {xaxis: axis(titled('y, lateral', unit), {automargin: false}),
    yaxis: axis(titled('x, vertical', unit), {scaleanchor: 'x', scaleratio: 1, automargin: false})};
}

/** A link to an API file; with a token it is fetched (a plain link cannot send the header). */
export function downloadLink(path, filename, text, attrs = {}) {
  const a = h('a', {href: `/api/v1${path}`, download: filename, class: 'btn', ...attrs}, text);
  a.addEventListener('click', (event) => {
    if (!token()) return;
    event.preventDefault();
    download(path, filename).catch((e) => alert(`Download failed: ${e.message}`));
  });
  return a;
}

/** Reference frequencies [Hz] of the two speeds and their usual combinations. */
export function referenceLines(omegaL, omegaH) {
  const fL = Math.abs(omegaL) / (2 * Math.PI);
  const fH = Math.abs(omegaH) / (2 * Math.PI);
  const lines = [['ω_L', fL], ['ω_H', fH], ['ω_H−ω_L', Math.abs(fH - fL)], ['ω_H+ω_L', fL + fH],
    ['2ω_L', 2 * fL], ['2ω_H', 2 * fH]];
  const out = [];
  for (const [label, f] of lines) {
    if (f > 0 && !out.some(([, g]) => Math.abs(g - f) < 1e-6 * Math.max(f, 1))) out.push([label, f]);
  }
  return out;
}

/**
 * Plotly shapes + annotations marking reference frequencies (dotted lines labelled at the
 * top; labels closer than 4 % of the range are stacked so that they stay readable).
 */
export function referenceMarks(lines, {mirror = false, maxF = Infinity} = {}) {
  const marks = [];
  for (const [label, f] of lines) {
    for (const x of mirror ? [f, -f] : [f]) if (Math.abs(x) <= maxF) marks.push([x < 0 ? `−${label}` : label, x]);
  }
  marks.sort((a, b) => a[1] - b[1]);
  const span = Number.isFinite(maxF) ? (mirror ? 2 * maxF : maxF) : Math.max(1, ...marks.map(([, x]) => Math.abs(x)));
  const lastAtLevel = [];
  const shapes = [];
  const annotations = [];
  for (const [text, x] of marks) {
    let level = 0;
    // a label is about 1.4 % of the range wide per character on a typical plot
    const clear = (prev) => x - prev.x >= 0.014 * span * (prev.text.length + text.length) / 2 + 0.005 * span;
    while (lastAtLevel[level] !== undefined && !clear(lastAtLevel[level])) level++;
    lastAtLevel[level] = {x, text};
    shapes.push({type: 'line', xref: 'x', yref: 'paper', x0: x, x1: x, y0: 0, y1: 1,
      line: {color: '#adb5bd', width: 1, dash: 'dot'}});
    annotations.push({x, y: 1, xref: 'x', yref: 'paper', yanchor: 'bottom', yshift: 13 * level, text,
      showarrow: false, font: {size: 10, color: '#6c757d'}});
  }
  return {shapes, annotations, levels: lastAtLevel.length};
}

export function defaultMaxFrequency(omegaL, omegaH) {
  const f = Math.max(Math.abs(omegaL), Math.abs(omegaH)) / (2 * Math.PI);
  return Math.max(100, Math.ceil((6 * f) / 50) * 50);
}

/** Validity warnings of a result ({code, message, time_s, channel}): the codes, joined. */
export const warningCodes = (warnings) => [...new Set((warnings || []).map((w) => w.code))].join(', ');

/**
 * The badge of a flagged result: its codes, the messages as the hover text; null when the
 * result has no warning (docs/model.md, "Validity warnings").
 */
export function warningBadge(warnings, attrs = {}) {
  if (!warnings?.length) return null;
  return h('span', {class: 'badge badge-warning', title: warnings.map((w) => w.message).join('\n'), ...attrs},
    `⚠ ${warningCodes(warnings)}`);
}

/** The colour of the markers over flagged points (sweep and study plots). */
export const FLAG_COLOR = '#e8590c';

/**
 * Markers over the points flagged by a validity warning (one outlier outside the model's
 * validity should be seen as such, not flatten the plot unnoticed); null when none is.
 * `xy(point, i)` gives a point's coordinates, `extra` the trace's axes (3-D: z).
 */
export function flaggedTrace(points, xy, extra = {}) {
  const flagged = points.map((p, i) => [p, i]).filter(([p]) => p.warnings?.length);
  if (!flagged.length) return null;
  const coords = flagged.map(([p, i]) => xy(p, i));
  return {type: 'scatter', mode: 'markers', name: 'flagged (validity warning)', meta: {csv: false, flagged: true},
    x: coords.map((c) => c[0]), y: coords.map((c) => c[1]), ...(coords[0].length > 2 ? {z: coords.map((c) => c[2])} : {}),
    text: flagged.map(([p]) => warningCodes(p.warnings)), customdata: flagged.map(([p]) => p.job_id),
    marker: {symbol: 'x-thin-open', size: 18, color: FLAG_COLOR, line: {color: FLAG_COLOR, width: 3}},
    hovertemplate: 'flagged: %{text}<br>(click: open the result)<extra></extra>', ...extra};
}

/**
 * Error bars from the members' min to max at the points run as ensembles (simulation.ensemble),
 * around the plotted member-1 value `y`; none where no point has a spread.  The hover gives the
 * members' mean +- std.
 */
export function spreadBars(y, spread, color) {
  if (!spread?.some((s) => s)) return {};
  const at = (i, f) => (spread[i] && y[i] !== null && y[i] !== undefined ? f(spread[i], y[i]) : null);
  return {
    error_y: {type: 'data', symmetric: false, visible: true, thickness: 1.5, width: 5, ...(color ? {color} : {}),
      array: y.map((_, i) => at(i, (s, v) => Math.max(s.max - v, 0))),
      arrayminus: y.map((_, i) => at(i, (s, v) => Math.max(v - s.min, 0)))},
    meta: {spread: true},
  };
}

/** A point's member spread (mean, std, min, max) in the units a conversion shows. */
export const convertedSpread = (spread, c) => spread?.map((s) => (s ? {mean: c.convert(s.mean), std: c.convert(s.std),
  min: c.convert(s.min), max: c.convert(s.max)} : s));

export const spreadHover = (spread, i) => (spread?.[i] ? `<br>members: mean ${spread[i].mean.toPrecision(4)} ± ` +
  `${spread[i].std.toPrecision(2)} (std), ${spread[i].min.toPrecision(4)}–${spread[i].max.toPrecision(4)}` : '');
