// Sweep view: progress per point, then (while it runs, from the points finished so far)
// impact force versus the axis per rotor coloured by rub class, the 2-D map for two axes,
// the waterfall and the max displacement.  Polls without overlapping requests and updates
// with Plotly.react; the heavy waterfall is refreshed at most every few seconds.

import {api} from '../api.js';
import {empty, fmt, fmtTime, h, loading, progressBar, select, setProgress, shortId, show, statusBadge} from '../dom.js';
import {axis, COLORS, draw, plotCard, RUB_COLORS, setStatus} from '../plots.js';
import {queryEnum, scenarioField} from '../schema.js';
import {convertFor, titled} from '../units.js';
import {convertedSpread, FLAG_COLOR, flaggedTrace, spreadBars, spreadHover} from './common.js';

const ROTORS = {L: {name: 'LP rotor (L)', symbol: 'circle', color: '#1f6feb'},
  H: {name: 'HP rotor (H)', symbol: 'diamond', color: '#ae3ec9'}};

const label = (path, unit) => `${path}${unit ? ` [${unit}]` : ''}`;

// the robust numbers lead: RMS force and contact fraction; the peak moves with the contact onsets
const IMPACT_QUANTITIES = {rms_force_N: 'RMS normal force [N]', contact_fraction: 'contact fraction [-]',
  peak_force_N: 'peak normal force [N]'};

const scaleSelect = (id) => select([['linear', 'linear'], ['log', 'log']], 'linear', {id, 'aria-label': 'scale'});

/** ' · bars: min–max over N members' when some point ran as an ensemble. */
function ensembleNote(points) {
  const sizes = [...new Set(points.map((p) => p.ensemble_size || 1).filter((n) => n > 1))];
  return sizes.length ? ` · bars: min–max over ${sizes.join('/')} ensemble members` : '';
}

export async function sweepView(root, {args: [id]}, ctx) {
  const {signal} = ctx;
  show(root, loading('Loading the sweep…'));
  let sweep = await api(`/sweeps/${id}`, {signal});
  const siUnits = await Promise.all(sweep.axes.map((a) => scenarioField(a.path).then((f) => f?.unit || '').catch(() => '')));
  // the axes' values in the analyst's units (a speed in rpm, a gap in µm); the scenario stays SI
  const axisConv = siUnits.map((u) => convertFor(u));
  const units = axisConv.map((c) => c.unit);
  const axisValues = sweep.axes.map((a, k) => axisConv[k].convert(a.values));
  const channels = await queryEnum('/waterfall', 'channel');
  const twoAxes = sweep.axes.length === 2;
  const xTitle = label(sweep.axes[0].path, units[0]);

  // ---------------------------------------------------------------- header
  const bar = progressBar(sweep.progress, {id: 'sweep-progress'});
  const status = h('span');
  const counts = h('span', {class: 'hint'});
  const cells = h('div', {class: 'point-grid', id: 'sweep-points'});
  const error = h('div');
  const compareLink = h('a', {class: 'btn btn-small', hidden: true, id: 'sweep-compare'}, 'compare these points');
  const header = h('section', {class: 'card', id: 'sweep-header'},
    h('div', {class: 'job-title'}, h('h1', {}, sweep.name), h('span', {class: 'mono hint'}, sweep.id), status),
    h('p', {}, sweep.axes.map((a, k) => h('span', {class: 'chip'}, `${label(a.path, units[k])}: ${axisValues[k].map((v) => fmt(v)).join(', ')}`)),
      ' ', h('span', {class: 'hint'}, `created ${fmtTime(sweep.created_at)}`)),
    bar, h('div', {class: 'toolbar'}, counts, compareLink), cells, error);

  // ---------------------------------------------------------------- plots
  const impactCard = plotCard('sweep-impact', 'Impact per rotor (colour: rub class; ✕: flagged)', {csvName: `impact-${shortId(id)}`});
  const quantity = select(Object.entries(IMPACT_QUANTITIES).map(([k, t]) => [k, t.replace(/ \[.*/, '')]), 'rms_force_N',
    {id: 'impact-quantity', 'aria-label': 'quantity'});
  const impactScale = scaleSelect('impact-scale');
  impactCard.controls.append(quantity, impactScale, h('span', {class: 'legend-list'}, Object.entries(RUB_COLORS).map(([k, c]) =>
    h('span', {class: 'chip', style: {borderColor: c}}, k))));
  const mapCards = twoAxes ? ['L', 'H'].map((r) => plotCard(`sweep-map-${r}`, `2-D map, ${ROTORS[r].name}`,
    {csvName: `impact-map-${r}-${shortId(id)}`})) : [];
  const waterfallCard = plotCard('sweep-waterfall', 'Waterfall', {csvName: `waterfall-${shortId(id)}`, tall: true});
  const wfChannel = select(channels, 'LP_turbine_disc.x', {id: 'waterfall-channel', 'aria-label': 'channel'});
  const wfKind = select([['surface', '3-D surface'], ['heatmap', '2-D (no WebGL)']], 'surface', {'aria-label': 'waterfall view'});
  const wfMaxF = h('input', {type: 'text', inputmode: 'decimal', size: 5, value: 300, 'aria-label': 'highest frequency [Hz]'});
  waterfallCard.controls.append(wfChannel, h('label', {}, 'up to ', wfMaxF, ' Hz'), wfKind);
  const maxCard = plotCard('sweep-maxdisp', 'Max displacement per station', {csvName: `max-displacement-${shortId(id)}`});
  const direction = select([['x', 'x (vertical)'], ['y', 'y']], 'x', {'aria-label': 'direction'});
  const maxScale = scaleSelect('maxdisp-scale');
  maxCard.controls.append(direction, maxScale);
  const wfScale = scaleSelect('waterfall-scale');
  waterfallCard.controls.append(wfScale);

  show(root, header, impactCard.card, ...mapCards.map((c) => c.card), maxCard.card, waterfallCard.card);

  // the 3-D waterfall is the costly plot (WebGL; seconds on a software renderer): it is drawn
  // only while its card is on screen, and brought up to date when it scrolls into view
  let waterfallVisible = false;
  const observer = new IntersectionObserver((entries) => {
    waterfallVisible = entries.some((e) => e.isIntersecting);
    if (waterfallVisible && waterfallStale) wf(true).then((r) => { if (r !== false) waterfallStale = false; });
  });
  observer.observe(waterfallCard.card);
  signal.addEventListener('abort', () => observer.disconnect(), {once: true});
  setStatus(waterfallCard, 'drawn when this plot is on screen');

  // ---------------------------------------------------------------- updates
  let waterfallStale = false;
  const pointCells = new Map();
  function updateHeader(s) {
    show(status, statusBadge(s.status));
    setProgress(bar, s.progress, s.status);
    const c = s.counts || {};
    counts.textContent = `${c.succeeded || 0} of ${s.n_points} points done` +
      `${c.running ? `, ${c.running} running` : ''}${c.queued ? `, ${c.queued} queued` : ''}${c.failed ? `, ${c.failed} failed` : ''}`;
    for (const p of s.points) {
      let cell = pointCells.get(p.index);
      if (!cell) {
        cell = h('a', {class: 'point', href: `#/result/${p.job_id}`});
        pointCells.set(p.index, cell);
        cells.append(cell);
      }
      cell.className = `point status-${p.status}`;
      cell.title = `${p.values.map((v, k) => fmt(axisConv[k].convert(v))).join(', ')}: ${p.status}${p.status === 'running' ? ` ${Math.round(p.progress * 100)} %` : ''}` +
        `${p.error ? `\n${p.error}` : ''}`;
      cell.style.setProperty('--p', `${Math.round((p.status === 'succeeded' ? 1 : p.progress) * 100)}%`);
    }
    const done = s.points.filter((p) => p.status === 'succeeded').map((p) => p.job_id);
    compareLink.hidden = done.length < 2;
    compareLink.href = `#/compare?ids=${done.slice(0, 10).join(',')}`;
    compareLink.textContent = done.length > 10 ? 'compare the first 10 points' : 'compare these points';
    if (s.error) show(error, h('div', {class: 'state state-error'}, h('strong', {}, 'The sweep failed: '), s.error));
    else if (c.failed) {
      const firstFailed = s.points.find((p) => p.status === 'failed');
      show(error, h('div', {class: 'state state-error'}, `${c.failed} point(s) failed, e.g. `,
        h('a', {href: `#/result/${firstFailed.job_id}`}, firstFailed.values.map((v, k) => fmt(axisConv[k].convert(v))).join(', ')),
        `: ${firstFailed.error || ''}`));
    } else show(error);
  }

  const xOf = (p) => axisConv[0].convert(p.values[0]);
  async function drawImpact() {
    const m = await api(`/sweeps/${id}/impact-map`, {signal});
    if (!m.n_finished) {
      setStatus(impactCard, 'no point finished yet');
    } else setStatus(impactCard, `${m.n_finished} of ${m.n_points} points${ensembleNote(m.points)}`);
    const q = quantity.value;
    const title = IMPACT_QUANTITIES[q];
    const hover = `%{fullData.name}<br>${sweep.axes[0].path} = %{x}%{hovertext}` +
      `<br>${title} %{y:.4g}<br>rub class %{text}<br>(click: open the result)<extra></extra>`;
    const traces = Object.entries(ROTORS).map(([r, style]) => ({
      type: 'scatter', mode: twoAxes ? 'markers' : 'lines+markers', name: style.name,
      x: m.points.map(xOf), y: m[q][r], text: m.rub_class[r], customdata: m.points.map((p) => p.job_id),
      hovertext: m.points.map((p, i) => (twoAxes ? `<br>${sweep.axes[1].path} = ${fmt(axisConv[1].convert(p.values[1]))} ${units[1]}` : '') +
        spreadHover(m.spread?.[q]?.[r], i)),
      line: {color: '#ced4da', width: 1},
      marker: {size: 11, symbol: style.symbol, color: m.rub_class[r].map((c) => RUB_COLORS[c] || '#000000'),
        line: {color: style.color, width: 2}},
      hovertemplate: hover,
      ...spreadBars(m[q][r], m.spread?.[q]?.[r], style.color),
    }));
    const log = impactScale.value === 'log';
    for (const r of Object.keys(ROTORS)) {
      const flags = flaggedTrace(m.points, (p, i) => [xOf(p), m[q][r][i]], {showlegend: r === 'L', legendgroup: 'flagged'});
      if (flags) traces.push(flags);
    }
    await draw(impactCard.plot, traces, {xaxis: axis(xTitle),
      yaxis: axis(title, log ? {type: 'log'} : {type: 'linear', rangemode: 'tozero'})});
    if (twoAxes && m.grid) {
      const cell = (p) => [fmt(axisConv[1].convert(p.values[1])), fmt(xOf(p))];
      for (const [k, r] of ['L', 'H'].entries()) {
        // log: the colour is log10 of the value (zeros left blank), so one outlier keeps the others apart
        const z = m.grid[q][r].map((row) => row.map((v) => (log ? (v > 0 ? Math.log10(v) : null) : v)));
        const traces2 = [{type: 'heatmap', name: ROTORS[r].name, x: axisValues[1].map((v) => fmt(v)),
          y: axisValues[0].map((v) => fmt(v)), z, text: m.grid.rub_class[r],
          colorscale: 'YlOrRd', reversescale: true, ...(log ? {} : {zmin: 0}),
          colorbar: {title: {text: log ? `log10 ${title}` : title}},
          hovertemplate: `${sweep.axes[0].path} %{y}<br>${sweep.axes[1].path} %{x}<br>%{z:.4g}<br>%{text}<extra></extra>`}];
        const flags = flaggedTrace(m.points, cell);
        if (flags) traces2.push(flags);
        await draw(mapCards[k].plot, traces2,
          {xaxis: axis(label(sweep.axes[1].path, units[1]), {type: 'category'}),
            yaxis: axis(label(sweep.axes[0].path, units[0]), {type: 'category'})});
      }
    }
    return m;
  }

  async function drawMax() {
    const d = await api(`/sweeps/${id}/max-displacement?direction=${direction.value}`, {signal});
    // max |x| including the offset: a position, not a vibration amplitude
    const pos = convertFor(d.unit, 'position');
    const traces = Object.entries(d.values).map(([station, values], i) => ({type: 'scatter',
      mode: twoAxes ? 'markers' : 'lines+markers', name: station, x: d.points.map(xOf), y: pos.convert(values),
      line: {width: 1, color: COLORS[i % COLORS.length]}, marker: {size: 6},
      ...spreadBars(pos.convert(values), convertedSpread(d.spread?.[station], pos), COLORS[i % COLORS.length])}));
    // a flagged point is marked at its largest station value
    const flags = flaggedTrace(d.points, (p, i) => [xOf(p), pos.convert(Math.max(...Object.values(d.values).map((v) => v[i] ?? 0)))]);
    if (flags) traces.push(flags);
    setStatus(maxCard, d.n_finished ? ensembleNote(d.points).replace(/^ · /, '') : 'no point finished yet');
    await draw(maxCard.plot, traces, {xaxis: axis(xTitle), yaxis: axis(titled(`max |${d.direction}|`, pos.unit),
      {type: maxScale.value}),
      legend: {orientation: 'v', x: 1.02, y: 1}, margin: {l: 70, r: 170, t: 20, b: 50}});
  }

  let lastWaterfall = 0;
  let waterfallCost = 0;     // ms the last draw took: slow renderers (software WebGL) redraw less often
  async function drawWaterfall(force = false) {
    if (!waterfallVisible) return false;
    const now = Date.now();
    if (!force && now - lastWaterfall < Math.max(5000, 10 * waterfallCost)) return false;
    lastWaterfall = now;
    const maxF = Number(wfMaxF.value) > 0 ? Number(wfMaxF.value) : 300;
    const w = await api(`/sweeps/${id}/waterfall?channel=${wfChannel.value}&max_frequency_hz=${maxF}`, {signal});
    if (!w.n_finished) { setStatus(waterfallCard, 'no point finished yet'); return true; }
    const ys = twoAxes ? w.points.map((p) => p.index) : w.points.map(xOf);
    const yTitle = twoAxes ? 'point index [-]' : xTitle;
    const log = wfScale.value === 'log';
    const amp = convertFor(w.unit, 'amplitude');
    const zTitle = titled(log ? 'log10 amplitude' : 'amplitude', amp.unit);
    // log: log10 of the amplitude (zeros left blank), so one flagged point does not flatten the rest
    const z = log ? amp.convert(w.amplitude).map((row) => row.map((v) => (v > 0 ? Math.log10(v) : null)))
      : amp.convert(w.amplitude);
    const nFlagged = w.points.filter((p) => p.warnings?.length).length;
    setStatus(waterfallCard, `${w.channel} · ${w.n_finished} of ${w.n_points} points${w.window ? ` · ${w.window} window` : ''}` +
      (nFlagged ? ` · ${nFlagged} flagged (✕ at 0 Hz)` : ''));
    const started = performance.now();
    if (wfKind.value === 'heatmap' || w.amplitude.length < 2) {
      const flags = flaggedTrace(w.points, (p, i) => [0, ys[i]]);
      await draw(waterfallCard.plot, [{type: 'heatmap', name: w.channel, x: w.frequency_hz, y: ys, z,
        colorscale: 'Viridis', colorbar: {title: {text: zTitle}}}, ...(flags ? [flags] : [])],
      {xaxis: axis('frequency [Hz]'), yaxis: axis(yTitle, {type: twoAxes ? 'linear' : '-'})});
    } else {
      const top = Math.max(...z.flat().filter((v) => v !== null));
      const flags = flaggedTrace(w.points, (p, i) => [0, ys[i], top], {type: 'scatter3d', marker: {symbol: 'x', size: 6, color: FLAG_COLOR}});
      await draw(waterfallCard.plot, [{type: 'surface', name: w.channel, x: w.frequency_hz, y: ys, z,
        colorscale: 'Viridis', colorbar: {title: {text: zTitle}}, showscale: true}, ...(flags ? [flags] : [])],
      {scene: {xaxis: {title: {text: 'frequency [Hz]'}}, yaxis: {title: {text: yTitle}},
        // the camera stands back far enough for the axis titles nearest to it to stay in the frame
        zaxis: {title: {text: zTitle}, exponentformat: 'SI'}, camera: {eye: {x: 1.6, y: -1.9, z: 1.0}},
        aspectmode: 'manual', aspectratio: {x: 1.5, y: 1.1, z: 0.6}},
      margin: {l: 0, r: 0, t: 10, b: 10}});
    }
    waterfallCost = performance.now() - started;
    return true;
  }

  const safe = (fn, c) => async (...args) => {
    try { return await fn(...args); } catch (e) {
      if (e?.name === 'AbortError') throw e;
      setStatus(c, e.message, 'error');
      return null;
    }
  };
  const impact = safe(drawImpact, impactCard);
  const maxDisp = safe(drawMax, maxCard);
  const wf = safe(drawWaterfall, waterfallCard);
  wfChannel.addEventListener('change', () => wf(true));
  wfKind.addEventListener('change', () => { if (window.Plotly) window.Plotly.purge(waterfallCard.plot); wf(true); });
  wfMaxF.addEventListener('change', () => wf(true));
  wfScale.addEventListener('change', () => wf(true));
  direction.addEventListener('change', () => maxDisp());
  maxScale.addEventListener('change', () => maxDisp());
  quantity.addEventListener('change', () => impact());
  impactScale.addEventListener('change', () => impact());

  function bindClick() {
    const gd = impactCard.plot;
    if (gd.dataset.clickBound || typeof gd.on !== 'function') return;
    gd.dataset.clickBound = '1';
    gd.on('plotly_click', (ev) => {
      const job = ev?.points?.[0]?.customdata;
      if (job) location.hash = `#/result/${job}`;
    });
  }

  let finishedSeen = -1;
  if (!sweep.points.length) show(cells, empty('The sweep is being expanded into its points…'));
  ctx.poll(async () => {
    sweep = await api(`/sweeps/${id}`, {signal});
    if (sweep.points.length && cells.querySelector('.state')) show(cells);
    updateHeader(sweep);
    const done = (sweep.status === 'succeeded' || sweep.status === 'failed') && (sweep.points.length > 0 || !!sweep.error);
    const finished = (sweep.counts?.succeeded || 0) + (sweep.counts?.failed || 0);
    if (finished !== finishedSeen) {
      finishedSeen = finished;
      await impact();
      await maxDisp();
      bindClick();
      waterfallStale = true;
    }
    // the waterfall reads every finished point's record: at most every 5 s, and once at the end
    if (waterfallStale && waterfallVisible) waterfallStale = (await wf(done)) === false;
    return !done;
  }, 1500);
}
