// Plotly wrappers: every plot sits in a card with a title, its own controls and a "CSV"
// button (the plot's data as CSV); Plotly's mode bar keeps its PNG export.  Plots are drawn
// and updated with Plotly.react (cheap on repeated updates; zoom kept via uirevision).

import {h, saveBlob} from './dom.js';

export const COLORS = ['#1f6feb', '#d9480f', '#2f9e44', '#ae3ec9', '#f08c00', '#0c8599', '#c2255c',
  '#5c940d', '#364fc7', '#862e9c', '#e8590c', '#495057'];

export const RUB_COLORS = {none: '#9aa0a6', partial: '#f59f00', full_annular: '#e03131'};

const CONFIG = {
  responsive: true,
  displaylogo: false,
  displayModeBar: true,
  showSendToCloud: false,          // never offer to send data to an outside server
  plotlyServerURL: '',
  modeBarButtonsToRemove: ['sendChartToCloud', 'select2d', 'lasso2d'],
};

const LAYOUT = {
  margin: {l: 70, r: 20, t: 30, b: 55},
  font: {family: 'system-ui, -apple-system, "Segoe UI", Roboto, sans-serif', size: 12},
  paper_bgcolor: '#ffffff',
  plot_bgcolor: '#ffffff',
  hovermode: 'closest',
  uirevision: 'keep',
  legend: {orientation: 'h', y: -0.22},
};

export function Plotly() {
  if (!window.Plotly) throw new Error('plotly.js did not load (/static/plotly.min.js)');
  return window.Plotly;
}

export const axis = (title, extra = {}) => ({title: {text: title}, exponentformat: 'SI', automargin: true,
  zeroline: false, gridcolor: '#e9ecef', ...extra});

/**
 * A plot card: {card, plot, controls, status}.  `plot` is the Plotly div (id given), `controls`
 * a slot for selects, `status` a line for loading/error text.
 */
export function plotCard(id, title, {csvName, tall = false, small = false} = {}) {
  const plot = h('div', {id, class: `plot${tall ? ' plot-tall' : ''}${small ? ' plot-small' : ''}`});
  const status = h('div', {class: 'plot-status', 'data-for': id});
  const controls = h('div', {class: 'plot-controls'});
  const csv = h('button', {type: 'button', class: 'btn btn-small csv', 'data-csv-for': id,
    title: 'Download the data of this plot as CSV', onclick: () => exportCsv(plot, csvName || id)}, 'CSV');
  const titleEl = h('h3', {}, title);
  const card = h('section', {class: 'card plot-card'},
    h('header', {class: 'plot-header'}, titleEl, controls, csv), status, plot);
  return {card, plot, controls, status, titleEl};
}

/** Draw or update a plot (Plotly.react); resolves when drawn. */
export function draw(div, traces, layout = {}) {
  const P = Plotly();
  const full = {...LAYOUT, ...layout};
  const config = {...CONFIG, toImageButtonOptions: {format: 'png', filename: div.id, scale: 2}};
  div.classList.add('has-plot');
  return P.react(div, traces, full, config);
}

export function setStatus(card, text, kind = '') {
  card.status.textContent = text || '';
  card.status.className = `plot-status${kind ? ` plot-status-${kind}` : ''}`;
}

export function purgeAll(root) {
  if (!window.Plotly) return;
  for (const div of root.querySelectorAll('.js-plotly-plot')) window.Plotly.purge(div);
}

// ------------------------------------------------------------------ CSV
const csvCell = (v) => {
  if (v === null || v === undefined) return '';
  const s = typeof v === 'number' ? String(v) : String(v);
  return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
};

function axisTitle(layout, which, trace) {
  if (trace.type === 'scatterpolar') return which === 'x' ? 'angle [deg]' : layout.polar?.radialaxis?.title?.text || 'r';
  const key = (trace[which + 'axis'] || which).replace(/^([xyz])(\d*)$/, (_, a, n) => `${a}axis${n}`);
  const ax = trace.type === 'surface' || trace.type === 'scatter3d' ? layout.scene?.[`${which}axis`] : layout[key];
  return ax?.title?.text || which;
}

/** The data of a plot as CSV: one row per point (trace name, x, y[, z]); grids as (y, x, z). */
export function plotCsv(div) {
  const layout = div.layout || {};
  // polar traces as (angle, radius) rows
  const traces = (div.data || []).filter((t) => !(t.meta && t.meta.csv === false))
    .map((t) => (t.type === 'scatterpolar' ? {...t, x: t.theta, y: t.r} : t));
  const rows = [];
  const grids = traces.filter((t) => Array.isArray(t.z) && Array.isArray(t.z[0]));
  const lines = traces.filter((t) => !(Array.isArray(t.z) && Array.isArray(t.z[0])));
  if (lines.length) {
    const t0 = lines[0];
    const has3 = lines.some((t) => Array.isArray(t.z));
    const header = ['trace', axisTitle(layout, 'x', t0), axisTitle(layout, 'y', t0)];
    if (has3) header.push(axisTitle(layout, 'z', t0));
    const hasText = lines.some((t) => Array.isArray(t.text));
    if (hasText) header.push('label');
    rows.push(header);
    for (const t of lines) {
      const n = Math.max(t.x?.length || 0, t.y?.length || 0);
      for (let i = 0; i < n; i++) {
        const row = [t.name || '', t.x?.[i], t.y?.[i]];
        if (has3) row.push(t.z?.[i]);
        if (hasText) row.push(Array.isArray(t.text) ? t.text[i] : '');
        rows.push(row);
      }
    }
  }
  for (const t of grids) {
    if (rows.length) rows.push([]);
    const sceneAxis = (w) => (t.type === 'surface' ? layout.scene?.[`${w}axis`]?.title?.text : null);
    const xt = sceneAxis('x') || axisTitle(layout, 'x', t);
    const yt = sceneAxis('y') || axisTitle(layout, 'y', t);
    const zt = sceneAxis('z') || t.colorbar?.title?.text || 'z';
    rows.push(['trace', yt, xt, zt]);
    t.z.forEach((row, i) => row.forEach((z, j) => {
      rows.push([t.name || '', t.y ? t.y[i] : i, t.x ? t.x[j] : j, z]);
    }));
  }
  return rows.map((r) => r.map(csvCell).join(',')).join('\n') + '\n';
}

export function exportCsv(div, name) {
  saveBlob(new Blob([plotCsv(div)], {type: 'text/csv;charset=utf-8'}), `${name}.csv`);
}
