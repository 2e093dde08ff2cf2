// Measurement view (#/measurement/{id}): an uploaded record read like a result - its facts,
// time histories and orbits with keyphasor dots, and the run-up views (Bode, polar, cascade,
// full cascade, centreline) from the same answers under /measurements/{id}.

import {api} from '../api.js';
import {card, factItems, fmt, fmtTime, h, loading, show} from '../dom.js';
import {queryMaximum} from '../schema.js';
import {fmtIn, speed} from '../units.js';
import {defaultMaxFrequency, ORBIT_STATIONS} from './common.js';
import {orbitSection, timeSection} from './result.js';
import {runupSection} from './runup.js';

export async function measurementView(root, {args: [id]}, ctx) {
  const {signal} = ctx;
  show(root, loading('Loading the measurement…'));
  const [m, maxPoints] = await Promise.all([api(`/measurements/${id}`, {signal}), queryMaximum('/channels', 'max_points')]);
  const src = `/measurements/${id}`;
  const probes = m.channels.filter((c) => /\.(x|y)$/.test(c));
  const stations = ORBIT_STATIONS.filter((s) => probes.includes(`${s}.x`) && probes.includes(`${s}.y`));
  const fastest = Math.max(Math.abs(m.omega_L || 0), Math.abs(m.omega_H || 0));
  show(root,
    card(null, h('div', {class: 'job-title'}, h('h1', {}, m.name), h('span', {class: 'mono hint'}, m.id)),
      h('dl', {class: 'facts'}, factItems([['ω_L', fmtIn(speed(), m.omega_L)], ['ω_H', fmtIn(speed(), m.omega_H)],
        ['sample rate', `${fmt(m.sample_rate)} Hz`], ['duration', `${fmt(m.duration_s, 4)} s`],
        ['format', m.source?.format ?? '—'], ['uploaded', fmtTime(m.created_at)],
        ['channels', m.channels.join(', ')]])),
      h('div', {class: 'actions'}, h('a', {class: 'btn', href: '#/diagnosis'}, 'Diagnose it…'))),
    timeSection(src, probes, null, maxPoints, signal),
    stations.length ? orbitSection(src, stations, signal) : null,
    runupSection(src, probes, stations, signal, {name: m.name, maxFrequencyHz: defaultMaxFrequency(fastest, fastest),
      speedRatio: m.omega_H / m.omega_L}));
}
