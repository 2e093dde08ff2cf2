// Compare view: two or more results overlaid (orbits, spectra) and their fingerprints side
// by side with the differing keys highlighted (the API's /compare decides what differs).

import {api} from '../api.js';
import {card, empty, errorBox, fmt, h, loading, saveBlob, select, shortId, show, statusBadge} from '../dom.js';
import {axis, COLORS, draw, plotCard, setStatus} from '../plots.js';
import {queryEnum} from '../schema.js';
import {convertFor, fingerprintConversion, titled} from '../units.js';
import {defaultMaxFrequency, orbitAxes, ORBIT_STATIONS, orbitXY, referenceLines, referenceMarks} from './common.js';
import {bodeQuery, drawBode, drawPolar, ORDERS, orderName, revolutionsInput, ROTORS} from './runup.js';

async function picker(root, chosen, ctx) {
  const page = await api('/simulations?status=succeeded&limit=200', {signal: ctx.signal});
  const selected = new Set(chosen);
  const go = h('button', {type: 'button', class: 'btn primary', id: 'compare-go'}, 'Compare');
  const sync = () => { go.disabled = selected.size < 2; go.textContent = `Compare ${selected.size || ''}`.trim(); };
  go.addEventListener('click', () => { location.hash = `#/compare?ids=${[...selected].join(',')}`; });
  sync();
  if (!page.items.length) {
    return card('Pick results', empty('No finished simulation yet: ', h('a', {href: '#/scenario'}, 'run some'), '.'));
  }
  const rows = page.items.map((j) => {
    const box = h('input', {type: 'checkbox', checked: selected.has(j.id), 'data-id': j.id,
      'aria-label': `compare ${j.name} ${shortId(j.id)}`});
    box.addEventListener('change', () => { if (box.checked) selected.add(j.id); else selected.delete(j.id); sync(); });
    return h('tr', {}, h('td', {}, box), h('td', {}, h('a', {href: `#/result/${j.id}`}, j.name)),
      h('td', {class: 'mono'}, shortId(j.id)), h('td', {}, statusBadge(j.status)),
      h('td', {}, new Date(j.created_at).toLocaleString()));
  });
  return card('Pick results to compare (two or more)',
    h('div', {class: 'table-wrap tall'}, h('table', {class: 'table compact', id: 'compare-picker'},
      h('thead', {}, h('tr', {}, ['', 'name', 'id', 'status', 'created'].map((t) => h('th', {}, t)))),
      h('tbody', {}, rows))),
    h('div', {class: 'actions'}, go));
}

export async function compareView(root, {params}, ctx) {
  const ids = (params.get('ids') || '').split(',').map((s) => s.trim()).filter(Boolean);
  show(root, loading('Loading…'));
  if (ids.length < 2 || params.has('pick')) {
    show(root, h('div', {class: 'view-head'}, h('h1', {}, 'Compare'),
      h('p', {class: 'hint'}, 'Overlaid orbits and spectra, and the fingerprints side by side.')),
    await picker(root, ids, ctx));
    return;
  }
  let cmp;
  try {
    cmp = await api(`/compare?ids=${ids.join(',')}`, {signal: ctx.signal});
  } catch (e) {
    if (e?.status === 409 || e?.status === 404) {
      show(root, h('div', {class: 'view-head'}, h('h1', {}, 'Compare')), errorBox(e),
        await picker(root, ids, ctx));
      return;
    }
    throw e;
  }
  const names = cmp.ids.map((id, i) => `${cmp.names[i]} (${cmp.kinds[i] === 'measurement' ? 'measured ' : ''}${shortId(id)})`);
  // a measurement overlays like a result, from its own endpoints
  const sources = cmp.ids.map((id, i) => `/${cmp.kinds[i] === 'measurement' ? 'measurements' : 'simulations'}/${id}`);
  const [channels, stations, bodeChannels] = await Promise.all([queryEnum('/spectrum', 'channel'),
    queryEnum('/orbit', 'station'), queryEnum('/bode', 'channel')]);
  const fp = Object.fromEntries(cmp.keys.map((k) => [k.key, k]));
  const omegaL = fp.omega_L?.values.find((v) => v !== null) ?? 0;
  const omegaH = fp.omega_H?.values.find((v) => v !== null) ?? 0;

  show(root,
    h('div', {class: 'view-head'}, h('h1', {}, `Compare ${cmp.ids.length} results`),
      h('p', {class: 'legend-list'}, cmp.ids.map((id, i) => h('a', {href: cmp.kinds[i] === 'measurement' ?
        `#/diagnosis` : `#/result/${id}`, class: 'chip',
        style: {borderColor: COLORS[i % COLORS.length]}}, names[i]))),
      h('a', {href: `#/compare?ids=${cmp.ids.join(',')}&pick=1`, class: 'btn btn-small'}, 'change the selection')),
    h('div', {class: 'columns'}, orbitOverlay(sources, names, stations, ctx.signal),
      spectrumOverlay(sources, names, channels, omegaL, omegaH, ctx.signal)),
    vectorOverlay(sources, names, bodeChannels, omegaH / omegaL, ctx.signal),
    fingerprintTable(cmp, names));
}

function orbitOverlay(sources, names, stations, signal) {
  const c = plotCard('compare-orbit', 'Orbits overlaid', {csvName: 'compare-orbit', tall: true});
  const station = select(ORBIT_STATIONS.filter((s) => !stations.length || stations.includes(s)), 'LP_turbine_disc',
    {id: 'compare-orbit-station', 'aria-label': 'station'});
  const filter = select([['raw', 'raw'], ['1X_L', '1X LP'], ['1X_H', '1X HP']], 'raw', {'aria-label': 'filter'});
  c.controls.append(station, filter);
  let seq = 0;
  async function load() {
    const mine = ++seq;
    setStatus(c, 'loading…');
    const out = await Promise.all(sources.map((src) => api(`${src}/orbit?station=${station.value}` +
      `&filter=${filter.value}&max_points=2000`, {signal}).catch((e) => e)));
    if (mine !== seq) return;
    const failed = out.filter((o) => o instanceof Error);
    setStatus(c, failed.length ? failed.map((e) => e.message).join('; ') : '', failed.length ? 'error' : '');
    await draw(c.plot, out.map((o, i) => (o instanceof Error ? {type: 'scatter', x: [], y: [], name: names[i]} : {
      type: 'scatter', mode: 'lines', name: names[i], ...orbitXY(o), line: {width: 1, color: COLORS[i % COLORS.length]}})),
    {...orbitAxes(),
      margin: {l: 70, r: 20, t: 20, b: 90}});
  }
  station.addEventListener('change', () => load().catch(() => {}));
  filter.addEventListener('change', () => load().catch(() => {}));
  load().catch(() => {});
  return c.card;
}

function spectrumOverlay(sources, names, channels, omegaL, omegaH, signal) {
  const c = plotCard('compare-spectrum', 'Spectra overlaid', {csvName: 'compare-spectrum', tall: true});
  const channel = select(channels, 'LP_turbine_disc.x', {id: 'compare-spectrum-channel', 'aria-label': 'channel'});
  const scale = select([['log', 'log'], ['linear', 'linear']], 'log', {'aria-label': 'scale'});
  c.controls.append(channel, scale);
  const maxF = defaultMaxFrequency(omegaL, omegaH);
  let seq = 0;
  async function load() {
    const mine = ++seq;
    setStatus(c, 'loading…');
    const out = await Promise.all(sources.map((src) => api(`${src}/spectrum?channel=${channel.value}` +
      `&max_frequency_hz=${maxF}&max_points=3000`, {signal}).catch((e) => e)));
    if (mine !== seq) return;
    const failed = out.filter((o) => o instanceof Error);
    setStatus(c, failed.length ? failed.map((e) => e.message).join('; ') : '', failed.length ? 'error' : '');
    const first = out.find((o) => !(o instanceof Error));
    const marks = referenceMarks(referenceLines(first?.omega_L ?? omegaL, first?.omega_H ?? omegaH), {maxF});
    const amp = convertFor(first?.unit || 'm', 'amplitude');
    await draw(c.plot, out.map((o, i) => (o instanceof Error ? {type: 'scatter', x: [], y: [], name: names[i]} : {
      type: 'scatter', mode: 'lines', name: names[i], x: o.frequency_hz, y: amp.convert(o.amplitude),
      line: {width: 1, color: COLORS[i % COLORS.length]}})),
    {xaxis: axis('frequency [Hz]'), yaxis: axis(titled('amplitude', amp.unit), {type: scale.value}), shapes: marks.shapes,
      annotations: marks.annotations, margin: {l: 70, r: 20, t: 25 + 13 * marks.levels, b: 50}});
  }
  channel.addEventListener('change', () => load().catch(() => {}));
  scale.addEventListener('change', () => load().catch(() => {}));
  load().catch(() => {});
  return c.card;
}

/** Bode and polar of every record overlaid (run-up against coast-down, healthy against rubbing). */
function vectorOverlay(sources, names, channels, speedRatio, signal) {
  const bode = plotCard('compare-bode', 'Bode overlaid', {csvName: 'compare-bode', tall: true});
  const polar = plotCard('compare-polar', 'Polar overlaid', {csvName: 'compare-polar', tall: true});
  const channel = select(channels, 'LP_turbine_disc.x', {id: 'compare-bode-channel', 'aria-label': 'channel'});
  const rotor = select(ROTORS, 'LP', {id: 'compare-bode-rotor', 'aria-label': 'keyphasor rotor'});
  const order = select(ORDERS, '1', {id: 'compare-bode-order', 'aria-label': 'order'});
  // the first record's speed ratio chooses the default revolutions per vector
  const revolutions = revolutionsInput('compare-bode-revolutions', speedRatio, rotor, order);
  bode.controls.append(channel, rotor, order, h('label', {}, 'rev/vector ', revolutions));
  let seq = 0;
  async function load() {
    const mine = ++seq;
    for (const c of [bode, polar]) setStatus(c, 'computing the vectors of every record…', 'loading');
    const query = bodeQuery({channel: channel.value, rotor: rotor.value, order: order.value,
      revolutions: revolutions.value.trim()});
    const out = await Promise.all(sources.map((src) => api(`${src}/bode?${query}`, {signal}).catch((e) => e)));
    if (mine !== seq) return;
    const failed = out.map((o, i) => [o, names[i]]).filter(([o]) => o instanceof Error);
    const ok = out.map((o, i) => [o, names[i]]).filter(([o]) => !(o instanceof Error));
    const text = failed.length ? failed.map(([e, n]) => `${n}: ${e.message}`).join('; ')
      : `${orderName(order.value)} of ${channel.value} against the ${rotor.value} keyphasor`;
    for (const c of [bode, polar]) setStatus(c, text, failed.length ? 'error' : '');
    await drawBode(bode.plot, ok.map(([o]) => o), ok.map(([, n]) => n));
    await drawPolar(polar.plot, ok.map(([o]) => o), ok.map(([, n]) => n));
  }
  bode.controls.addEventListener('change', () => load().catch(() => {}));
  load().catch(() => {});
  return h('div', {class: 'columns', id: 'compare-vectors'}, bode.card, polar.card);
}

function differsFromFirst(a, b) {
  if (typeof a === 'number' && typeof b === 'number') return Math.abs(a - b) > 1e-12 + 0.01 * Math.max(Math.abs(a), Math.abs(b));
  return a !== b;
}

function fingerprintTable(cmp, names) {
  const only = h('input', {type: 'checkbox', id: 'only-differing'});
  const filter = h('input', {type: 'search', placeholder: 'filter keys', 'aria-label': 'filter keys'});
  const shown = cmp.keys.map((k) => {
    const conv = fingerprintConversion(k.key, k.unit, k.description);
    return {...k, unit: conv.unit, values: conv.convert(k.values)};
  });
  const rows = shown.map((k, n) => h('tr', {class: k.differs ? 'differs' : '', 'data-key': k.key, 'data-differs': String(k.differs)},
    h('td', {class: 'mono'}, k.key), h('td', {}, k.unit),
    k.values.map((v, i) => h('td', {class: `num${i > 0 && k.differs && differsFromFirst(k.values[0], v) ? ' cell-diff' : ''}`,
      title: v === null ? 'undefined' : `${cmp.keys[n].values[i]} ${cmp.keys[n].unit} (SI)`}, fmt(v)))));
  const apply = () => {
    const q = filter.value.trim().toLowerCase();
    for (const r of rows) r.hidden = (only.checked && r.dataset.differs !== 'true') || (q && !r.dataset.key.toLowerCase().includes(q));
  };
  only.addEventListener('change', apply);
  filter.addEventListener('input', apply);
  const downloadCsv = () => {
    const cell = (v) => (v === null || v === undefined ? '' : /[",\n]/.test(String(v)) ? `"${String(v).replace(/"/g, '""')}"` : String(v));
    const lines = [['key', 'unit', ...names, 'differs'].map(cell).join(',')];
    for (const k of shown) lines.push([k.key, k.unit, ...k.values, k.differs].map(cell).join(','));
    const blob = new Blob([lines.join('\n') + '\n'], {type: 'text/csv'});
    saveBlob(blob, 'compare-fingerprints.csv');
  };
  return h('section', {class: 'card', id: 'compare-fingerprints'},
    h('header', {class: 'card-head'}, h('h2', {}, `Fingerprints: ${cmp.differing.length} of ${cmp.keys.length} keys differ`),
      h('label', {class: 'check'}, only, ' only differing'), filter,
      h('button', {type: 'button', class: 'btn btn-small csv', onclick: downloadCsv}, 'CSV')),
    h('p', {class: 'hint'}, `Highlighted rows differ by more than ${cmp.atol} + ${cmp.rtol} × max|value|; ` +
      'bold cells differ from the first result.'),
    h('div', {class: 'table-wrap tall'}, h('table', {class: 'table compact', id: 'compare-table'},
      h('thead', {}, h('tr', {}, h('th', {}, 'key'), h('th', {}, 'unit'), names.map((n) => h('th', {}, n)))),
      h('tbody', {}, rows))));
}
