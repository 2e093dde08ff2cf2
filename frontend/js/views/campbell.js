// Campbell diagram (POST /campbell, synchronous): natural frequencies along
// omega_H = eta omega_L, both rotors' 1X excitation lines and the critical speeds.

import {api} from '../api.js';
import {card, fmt, h, loading, show} from '../dom.js';
import {axis, COLORS, draw, plotCard, setStatus} from '../plots.js';
import {requestField} from '../schema.js';
import {speed, titled} from '../units.js';
import {clearErrors, pathField, readValue, setValue, showErrors} from './form.js';

const FIELDS = [['eta', 'speed ratio η = ω_H/ω_L'], ['max_speed', 'highest LP speed ω_L'],
  ['n_speeds', 'speed points'], ['n_modes', 'modes tracked']];

const WHIRL = {forward: '#1f6feb', backward: '#e03131', mixed: '#868e96'};

export async function campbellView(root, {params}, ctx) {
  show(root, loading('Loading…'));
  const [{items: presets}, ...infos] = await Promise.all([api('/presets', {signal: ctx.signal}),
    ...FIELDS.map(([name]) => requestField('CampbellRequest', name))]);
  const preset = h('select', {id: 'campbell-preset'}, presets.map((p) =>
    h('option', {value: p.name, selected: p.name === (params.get('preset') || 'paper')}, p.name)));
  const form = h('form', {id: 'campbell-form', class: 'inline-form', novalidate: true},
    h('div', {class: 'field'}, h('label', {class: 'field-label', for: 'campbell-preset'}, 'preset'),
      h('span', {class: 'field-input'}, preset)),
    FIELDS.map(([name, text], i) => pathField(name, text, infos[i])),
    h('div', {class: 'actions'}, h('button', {type: 'submit', class: 'btn primary', id: 'run-campbell'}, 'Compute')),
    h('div', {class: 'form-errors'}));
  for (const [i, [name]] of FIELDS.entries()) setValue(form, name, params.get(name) ?? infos[i]?.default ?? '');

  const plot = plotCard('campbell-plot', 'Campbell diagram', {csvName: 'campbell', tall: true});
  const table = h('div', {class: 'table-wrap'});
  show(root, h('div', {class: 'view-head'}, h('h1', {}, 'Campbell diagram'),
    h('p', {class: 'hint'}, 'Damped natural frequencies of the linearised system as both rotors speed up together ' +
      '(ω_H = η ω_L); critical speeds where a mode meets a rotor\'s 1X line.')),
  card(null, form), plot.card, card('Critical speeds', table));

  async function run() {
    clearErrors(form);
    const body = {preset: preset.value};
    for (const el of form.querySelectorAll('[data-path]')) body[el.dataset.path] = readValue(el);
    history.replaceState(null, '', `#/campbell?${new URLSearchParams({preset: body.preset,
      ...Object.fromEntries(FIELDS.map(([n]) => [n, body[n]]))})}`);
    const button = form.querySelector('#run-campbell');
    button.disabled = true;
    setStatus(plot, 'computing the modes at every speed…');
    try {
      const c = await api('/campbell', {method: 'POST', body, signal: ctx.signal});
      await render(c);
      setStatus(plot, `η = ${fmt(c.eta)} · ${c.omega_L.length} speeds · ${c.critical_speeds.length} critical speeds`);
    } catch (e) {
      if (e?.name === 'AbortError') return;
      setStatus(plot, '');
      showErrors(form, e);
    } finally {
      button.disabled = false;
    }
  }

  async function render(c) {
    const sp = speed();
    const omegaL = sp.convert(c.omega_L);
    const nModes = Math.max(0, ...c.frequencies_hz.map((row) => row.length));
    const traces = [];
    for (let m = 0; m < nModes; m++) {
      const whirls = c.whirl.map((row) => row[m]);
      traces.push({type: 'scatter', mode: 'lines+markers', name: `mode ${m + 1}`, x: omegaL,
        y: c.frequencies_hz.map((row) => row[m] ?? null), text: whirls,
        line: {color: '#adb5bd', width: 1}, marker: {size: 5, color: whirls.map((w) => WHIRL[w] || WHIRL.mixed)},
        hovertemplate: `mode ${m + 1}<br>ω_L %{x:.4g} ${sp.unit}<br>%{y:.2f} Hz<br>%{text} whirl<extra></extra>`,
        showlegend: false});
    }
    for (const [w, color] of Object.entries(WHIRL).slice(0, 2)) {
      traces.push({type: 'scatter', mode: 'markers', x: [null], y: [null], name: `${w} whirl`, marker: {color, size: 7},
        meta: {csv: false}});
    }
    const exc = Object.entries(c.excitation_hz);
    exc.forEach(([name, ys], i) => traces.push({type: 'scatter', mode: 'lines', name: `${name} excitation`, x: omegaL,
      y: ys, line: {color: [COLORS[0], COLORS[3]][i % 2], width: 2, dash: 'dash'}}));
    traces.push({type: 'scatter', mode: 'markers+text', name: 'critical speeds',
      x: c.critical_speeds.map((s) => sp.convert(s.omega_L)), y: c.critical_speeds.map((s) => s.frequency_hz),
      text: c.critical_speeds.map((s) => `${fmt(sp.convert(s.omega_L), 3)}`), textposition: 'top left',
      customdata: c.critical_speeds.map((s) => `${s.excitation}, mode ${s.mode_index + 1}, ${s.whirl}; ` +
        `ω_H ${fmt(sp.convert(s.omega_H))} ${sp.unit}`),
      marker: {symbol: 'x', size: 12, color: '#212529', line: {width: 2}},
      hovertemplate: `critical speed ω_L %{x:.4g} ${sp.unit}<br>%{y:.2f} Hz<br>%{customdata}<extra></extra>`});
    const fmax = Math.max(...c.frequencies_hz.flat().filter((v) => v !== null), 1);
    await draw(plot.plot, traces, {xaxis: axis(titled('LP speed ω_L', sp.unit)),
      yaxis: axis('natural frequency [Hz]', {range: [0, fmax * 1.05]}), legend: {orientation: 'h', y: -0.18}});
    show(table, c.critical_speeds.length ? h('table', {class: 'table compact', id: 'critical-speeds'},
      h('thead', {}, h('tr', {}, [titled('ω_L', sp.unit), titled('ω_H', sp.unit), 'frequency [Hz]', 'excitation', 'mode', 'whirl']
        .map((t) => h('th', {}, t)))),
      h('tbody', {}, c.critical_speeds.map((s) => h('tr', {}, h('td', {}, fmt(sp.convert(s.omega_L))),
        h('td', {}, fmt(sp.convert(s.omega_H))),
        h('td', {}, fmt(s.frequency_hz)), h('td', {}, s.excitation), h('td', {}, s.mode_index + 1), h('td', {}, s.whirl)))))
      : h('p', {class: 'hint'}, 'No critical speed below the highest speed.'));
  }

  form.addEventListener('submit', (e) => { e.preventDefault(); run(); });
  await run();
}
