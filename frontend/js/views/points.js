// The points of a study (or sweep) as a table and a scatter, from GET /studies/{id}/table (or /sweeps/…):
// the rows are loaded page by page (1,000 each, up to MAX_ROWS), then sorted, filtered and
// paged here; the scatter draws any feature against any parameter (or feature), coloured by
// fault family or rub class, with the members' min–max as error bars at the points run as
// ensembles (the plotted feature's spread, loaded once per feature) and flagged points
// marked, as in the sweep plots; a click on a point opens its result.  The whole table
// downloads as CSV (headers `name [unit]`) or Parquet (units in the field metadata).

import {api} from '../api.js';
import {card, empty, errorBox, field, fmt, h, select, shortId, show} from '../dom.js';
import {COLORS, RUB_COLORS, axis, draw, plotCard, setStatus} from '../plots.js';
import {fingerprintConversion} from '../units.js';
import {convertedSpread, downloadLink, flaggedTrace, spreadBars, spreadHover} from './common.js';

const PAGE = 1000;
const RESOURCES = {study: 'studies', sweep: 'sweeps'};
const MAX_ROWS = 20000;
const ROWS_PER_PAGE = 25;
const FIXED = ['item', 'point', 'job_id', 'status', 'warnings', 'fault_family'];
const DEFAULT_FEATURES = ['rub_H.class', 'rub_H.peak_force', 'rub_L.peak_force', 'HP_turbine_disc.x.max_abs'];
const COLOR_BY = ['fault_family', 'rub_L.class', 'rub_H.class'];
const FAMILY_COLORS = {healthy: '#2f9e44', loose: '#1f6feb', rub: '#e03131', loose_rub: '#ae3ec9'};

const numeric = (c) => c.type === 'number' || c.type === 'integer';
// shown in the analyst's units (a gap in µm, a speed in rpm); the downloads stay SI
const conversion = (c) => fingerprintConversion(c.name, numeric(c) ? c.unit : '', c.description);
const label = (c) => `${c.name} [${numeric(c) ? conversion(c).unit : c.unit}]`;
const shown = (c, v) => (numeric(c) ? conversion(c).convert(v) : v);

/** The table's rows page by page; `query` is added to every page's request (e.g. `&spread=key`). */
async function loadRows(kind, id, signal, onProgress, query = '') {
  const path = `/${RESOURCES[kind]}/${id}/table`;
  const first = await api(`${path}?format=json&limit=${PAGE}${query}`, {signal});
  const rows = [...first.rows];
  const wanted = Math.min(first.total, MAX_ROWS);
  onProgress(rows.length, first.total);
  while (rows.length < wanted && first.rows.length) {
    const page = await api(`${path}?format=json&offset=${rows.length}&limit=${PAGE}${query}`, {signal});
    if (!page.rows.length) break;
    rows.push(...page.rows);
    onProgress(rows.length, first.total);
  }
  return {columns: first.columns, total: first.total, rows: rows.slice(0, wanted)};
}

function cell(column, row) {
  const v = row[column.name];
  if (column.name === 'job_id') return h('td', {class: 'mono'}, h('a', {href: `#/result/${v}`}, shortId(v)));
  if (column.name === 'warnings') {
    return h('td', {}, (v || []).map((w) => (typeof w === 'object' ? w.code : w)).join('; '));
  }
  if (column.name === 'status') return h('td', {'data-status': v}, v);
  return h('td', {class: numeric(column) ? 'num' : ''}, fmt(shown(column, v)));
}

function compare(a, b) {
  if (a === b) return 0;
  if (a === null || a === undefined) return 1;          // missing values last, either way
  if (b === null || b === undefined) return -1;
  return typeof a === 'number' && typeof b === 'number' ? a - b : String(a).localeCompare(String(b));
}

/** The table and scatter of a study's or sweep's points, drawn into `root`. */
export async function pointsView(root, kind, id, ctx) {
  const status = h('p', {class: 'hint', id: 'table-status'}, 'Loading the table…');
  show(root, status);
  let data;
  try {
    data = await loadRows(kind, id, ctx.signal, (n, total) => {
      status.textContent = `Loading the table: ${n} of ${total} rows…`;
    });
  } catch (e) {
    if (e?.name === 'AbortError') return;
    show(root, errorBox(e));
    return;
  }
  const byName = Object.fromEntries(data.columns.map((c) => [c.name, c]));
  const params = data.columns.filter((c) => c.group === 'parameter');
  const features = data.columns.filter((c) => c.group === 'fingerprint');
  const state = {sort: null, desc: false, page: 0, filter: '', status: '',
    features: DEFAULT_FEATURES.filter((f) => byName[f])};

  status.textContent = data.total > data.rows.length
    ? `${data.rows.length} of ${data.total} rows loaded (download the file for all of them).`
    : `${data.total} rows.`;

  const filterInput = h('input', {type: 'search', id: 'table-filter', placeholder: 'text in any shown column',
    oninput: () => { state.filter = filterInput.value.trim().toLowerCase(); state.page = 0; render(); }});
  const statusSelect = select([['', 'any'], 'queued', 'running', 'succeeded', 'failed'], '',
    {id: 'table-status-filter', onchange: () => { state.status = statusSelect.value; state.page = 0; render(); }});
  const featureSelect = h('select', {id: 'table-features', multiple: true, size: 4,
    onchange: () => { state.features = [...featureSelect.selectedOptions].map((o) => o.value); render(); }},
  features.map((c) => h('option', {value: c.name, selected: state.features.includes(c.name)}, label(c))));
  const tableEl = h('table', {class: 'table compact', id: 'points-table'});
  const pageInfo = h('span', {class: 'hint', id: 'table-page-info'});
  const prev = h('button', {type: 'button', class: 'btn btn-small', id: 'table-prev',
    onclick: () => { state.page -= 1; render(); }}, '‹ Previous');
  const next = h('button', {type: 'button', class: 'btn btn-small', id: 'table-next',
    onclick: () => { state.page += 1; render(); }}, 'Next ›');

  const shownColumns = () => [...FIXED.map((n) => byName[n]).filter(Boolean), ...params,
    ...state.features.map((n) => byName[n])];

  function visibleRows() {
    const cols = shownColumns();
    let rows = data.rows.filter((r) => (!state.status || r.status === state.status)
      && (!state.filter || cols.some((c) => String(r[c.name] ?? '').toLowerCase().includes(state.filter))));
    if (state.sort) {
      rows = [...rows].sort((a, b) => compare(a[state.sort], b[state.sort]));
      if (state.desc) rows.reverse();
    }
    return rows;
  }

  function render() {
    const cols = shownColumns();
    const rows = visibleRows();
    const pages = Math.max(1, Math.ceil(rows.length / ROWS_PER_PAGE));
    state.page = Math.min(Math.max(state.page, 0), pages - 1);
    const start = state.page * ROWS_PER_PAGE;
    const head = h('tr', {}, cols.map((c) => h('th', {
      'data-column': c.name, title: c.description, class: 'sortable',
      'aria-sort': state.sort === c.name ? (state.desc ? 'descending' : 'ascending') : 'none',
      onclick: () => {
        state.desc = state.sort === c.name ? !state.desc : false;
        state.sort = c.name;
        render();
      }}, label(c), state.sort === c.name ? (state.desc ? ' ▼' : ' ▲') : '')));
    const body = rows.slice(start, start + ROWS_PER_PAGE).map((r) => h('tr', {}, cols.map((c) => cell(c, r))));
    show(tableEl, h('thead', {}, head), h('tbody', {}, body.length ? body : h('tr', {}, h('td', {colspan: cols.length},
      'No row matches.'))));
    pageInfo.textContent = rows.length ? `rows ${start + 1}–${Math.min(start + ROWS_PER_PAGE, rows.length)} of ` +
      `${rows.length}${rows.length < data.rows.length ? ` (filtered from ${data.rows.length})` : ''}` : '0 rows';
    prev.disabled = state.page === 0;
    next.disabled = state.page >= pages - 1;
  }

  // ---------------------------------------------------------------- scatter
  const numericFeatures = features.filter(numeric);
  const xChoices = [...params.filter(numeric), ...numericFeatures];
  const scatter = plotCard('points-scatter', 'Feature against parameter', {csvName: `${kind}-${id}-scatter`});
  const xSelect = select(xChoices.map((c) => [c.name, label(c)]), xChoices[0]?.name, {id: 'scatter-x'});
  const ySelect = select(numericFeatures.map((c) => [c.name, label(c)]),
    byName['rub_H.peak_force'] ? 'rub_H.peak_force' : numericFeatures[0]?.name, {id: 'scatter-y'});
  const colorSelect = select(COLOR_BY.filter((n) => byName[n]), 'fault_family', {id: 'scatter-color'});
  scatter.controls.append(field('x', xSelect), field('y', ySelect), field('colour', colorSelect));

  // per fingerprint key (loaded when first plotted): each row's ensemble spread in row order
  // (SI; null for a one-member or unfinished point)
  const spreads = new Map();
  function spreadOf(column) {
    if (column.group !== 'fingerprint') return Promise.resolve(null);
    if (!spreads.has(column.name)) {
      const pending = loadRows(kind, id, ctx.signal, () => {}, `&spread=${encodeURIComponent(column.name)}`)
        .then(({rows}) => rows.map((r, i) => (r.job_id === data.rows[i]?.job_id ? r.spread[column.name] : null)));
      pending.catch(() => spreads.delete(column.name));      // tried again at the next draw
      spreads.set(column.name, pending);
    }
    return spreads.get(column.name);
  }

  let latestDraw = 0;      // the latest draw wins when the choices change while a spread loads
  async function drawScatter() {
    const x = byName[xSelect.value];
    const y = byName[ySelect.value];
    if (!x || !y) { setStatus(scatter, 'No numeric column to plot.'); return; }
    const ticket = ++latestDraw;
    let ySpread = null;
    try {
      ySpread = await spreadOf(y);
    } catch (e) {
      if (e?.name === 'AbortError') return;
      console.warn('the members\' spread could not be loaded:', e);
    }
    if (ticket !== latestDraw) return;
    const by = colorSelect.value;
    const palette = by === 'fault_family' ? FAMILY_COLORS : RUB_COLORS;
    const groups = new Map();
    const plotted = [];
    data.rows.forEach((r, i) => {
      if (typeof r[x.name] !== 'number' || typeof r[y.name] !== 'number') return;
      const key = String(r[by] ?? 'not finished');
      if (!groups.has(key)) groups.set(key, []);
      groups.get(key).push([r, ySpread?.[i] ?? null]);
      plotted.push(r);
    });
    const traces = [...groups.entries()].map(([key, members], i) => {
      const rows = members.map(([r]) => r);
      const ys = rows.map((r) => shown(y, r[y.name]));
      const spread = convertedSpread(members.map(([, s]) => s), conversion(y));
      const color = palette[key] || COLORS[i % COLORS.length];
      return {
        type: 'scatter', mode: 'markers', name: `${by} = ${key}`,
        x: rows.map((r) => shown(x, r[x.name])), y: ys, customdata: rows.map((r) => r.job_id),
        text: rows.map((r) => shortId(r.job_id)), hovertext: rows.map((_, k) => spreadHover(spread, k)),
        marker: {size: 8, color},
        hovertemplate: `%{text}<br>${x.name} = %{x}<br>${y.name} = %{y}%{hovertext}<extra>${key}</extra>`,
        ...spreadBars(ys, spread, color)};
    });
    const flags = flaggedTrace(plotted, (r) => [shown(x, r[x.name]), shown(y, r[y.name])]);
    if (flags) traces.push(flags);
    const n = plotted.length;
    const withBars = traces.some((t) => t.meta?.spread) ? ' · bars: min–max over the ensemble members' : '';
    const nFlagged = plotted.filter((r) => r.warnings?.length).length;
    setStatus(scatter, n ? `${n} finished points${withBars}${nFlagged ? ` · ${nFlagged} flagged (✕)` : ''}; ` +
      'click one to open its result.' : 'No finished point yet.');
    draw(scatter.plot, traces, {xaxis: axis(label(x)), yaxis: axis(label(y))}).then(() => {
      if (scatter.plot.dataset.linked) return;
      scatter.plot.dataset.linked = '1';
      scatter.plot.on('plotly_click', (event) => {
        const jobId = event.points?.[0]?.customdata;
        if (jobId) location.hash = `#/result/${jobId}`;
      });
    });
  }
  for (const s of [xSelect, ySelect, colorSelect]) s.addEventListener('change', drawScatter);

  const downloads = h('div', {class: 'actions'},
    downloadLink(`/${RESOURCES[kind]}/${id}/table?format=csv`, `${kind}-${id}.csv`, 'Download CSV', {id: 'table-csv'}),
    downloadLink(`/${RESOURCES[kind]}/${id}/table?format=parquet`, `${kind}-${id}.parquet`, 'Download Parquet',
      {id: 'table-parquet'}));
  show(root,
    card('Points', status, h('div', {class: 'plot-controls'}, field('filter', filterInput),
      field('status', statusSelect), field('feature columns', featureSelect), downloads),
    h('div', {class: 'table-wrap tall'}, tableEl), h('div', {class: 'actions'}, prev, pageInfo, next)),
    data.rows.length ? scatter.card : card('Feature against parameter', empty('No point yet.')));
  render();
  if (data.rows.length) drawScatter();
}
