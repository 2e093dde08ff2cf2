// Measurement view (#/measurement/{id}): an uploaded record read like a result - its facts,
// time histories and orbits with keyphasor dots, and the run-up views (Bode, polar, cascade,
// full cascade, centreline) from the same answers under /measurements/{id}; for a run-up, a
// diagnosis candidate simulated through its speeds and drawn over its Bode and polar.

import {api} from '../api.js';
import {FINAL, card, errorBox, factItems, field, fmt, fmtTime, h, loading, select, shortId, show} from '../dom.js';
import {queryMaximum} from '../schema.js';
import {fmtIn, speed} from '../units.js';
import {defaultMaxFrequency, ORBIT_STATIONS} from './common.js';
import {jobHeader, orbitSection, timeSection} from './result.js';
import {runupSection} from './runup.js';

export async function measurementView(root, {args: [id]}, ctx) {
  const {signal} = ctx;
  show(root, loading('Loading the measurement…'));
  const [m, maxPoints] = await Promise.all([api(`/measurements/${id}`, {signal}), queryMaximum('/channels', 'max_points')]);
  const src = `/measurements/${id}`;
  const probes = m.channels.filter((c) => /\.(x|y)$/.test(c));
  const stations = ORBIT_STATIONS.filter((s) => probes.includes(`${s}.x`) && probes.includes(`${s}.y`));
  const fastest = Math.max(Math.abs(m.omega_L || 0), Math.abs(m.omega_H || 0));
  const runup = runupSection(src, probes, stations, signal, {name: m.name,
    maxFrequencyHz: defaultMaxFrequency(fastest, fastest), speedRatio: m.omega_H / m.omega_L});
  show(root,
    card(null, h('div', {class: 'job-title'}, h('h1', {}, m.name), h('span', {class: 'mono hint'}, m.id)),
      h('dl', {class: 'facts'}, factItems([['ω_L', fmtIn(speed(), m.omega_L)], ['ω_H', fmtIn(speed(), m.omega_H)],
        ['sample rate', `${fmt(m.sample_rate)} Hz`], ['duration', `${fmt(m.duration_s, 4)} s`],
        ['format', m.source?.format ?? '—'], ['uploaded', fmtTime(m.created_at)],
        ['channels', m.channels.join(', ')]])),
      h('div', {class: 'actions'}, h('a', {class: 'btn', href: '#/diagnosis'}, 'Diagnose it…'))),
    timeSection(src, probes, null, maxPoints, signal),
    stations.length ? orbitSection(src, stations, signal) : null,
    m.source?.speed === 'varying' ? await simulatedRunupCard(id, runup, ctx) : null,
    runup);
}

/** "Simulated run-up of a diagnosis": a finished diagnosis's candidate run through this
 * record's speeds (POST .../runup-simulation), its job's progress, then its Bode and polar
 * drawn over the record's. */
async function simulatedRunupCard(id, runup, ctx) {
  const {signal} = ctx;
  const listed = await api('/diagnoses?limit=200', {signal});
  const finished = listed.items.filter((d) => d.status === 'succeeded' && d.ranking?.best);
  if (!finished.length) {
    return card('Simulated run-up of a diagnosis', h('p', {class: 'hint'}, 'No finished diagnosis yet: diagnose a ' +
      'constant-speed record of this machine first.'));
  }
  const choice = select(finished.map((d) => [d.id, `${shortId(d.id)} · best: ${d.ranking.best.label} ` +
    `(${fmtTime(d.created_at)})`]), finished[0].id, {id: 'runup-diagnosis'});
  const rank = h('input', {id: 'runup-candidate', type: 'number', min: 1, step: 1, value: 1});
  const button = h('button', {class: 'btn btn-primary', id: 'runup-simulate', type: 'button'}, 'Simulate the run-up');
  const progress = h('div', {id: 'runup-job'});
  button.addEventListener('click', async () => {
    button.disabled = true;
    try {
      const job = await api(`/measurements/${id}/runup-simulation`, {method: 'POST', signal,
        body: {diagnosis_id: choice.value, candidate: Number(rank.value)}});
      const header = jobHeader(job);
      show(progress, header.el);
      ctx.poll(async () => {
        const j = await api(`/simulations/${job.id}`, {signal});
        header.update(j);
        if (!FINAL.has(j.status)) return true;
        if (j.status === 'succeeded') runup.overlay(`/simulations/${j.id}`, `simulated: ${j.name}`);
        button.disabled = false;
        return false;
      }, 1000);
    } catch (e) {
      show(progress, errorBox(e));
      button.disabled = false;
    }
  });
  return card('Simulated run-up of a diagnosis',
    h('div', {class: 'controls'}, field('diagnosis', choice), field('candidate rank', rank, '', '1 = the best match'),
      button),
    h('p', {class: 'hint'}, 'The candidate keeps its faults and imbalance; its speeds become this record\'s. Its Bode ' +
      'and polar are drawn over this record\'s below.'), progress);
}
