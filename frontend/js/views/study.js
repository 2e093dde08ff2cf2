// Study view: a batch of simulations and sweeps with its progress, the table and scatter of
// its points, and links to each part.

import {api} from '../api.js';
import {pointsView} from './points.js';
import {FINAL, card, empty, fmtTime, h, loading, progressBar, setProgress, shortId, show, statusBadge} from '../dom.js';

export async function studyView(root, {args: [id]}, ctx) {
  show(root, loading('Loading the study…'));
  const study = await api(`/studies/${id}`, {signal: ctx.signal});
  const bar = progressBar(study.progress, {id: 'study-progress'});
  const status = h('span');
  const counts = h('p', {class: 'hint'});
  const sweeps = h('div');
  const jobs = h('div', {class: 'point-grid'});
  const points = h('div', {id: 'study-points'});
  show(root, h('section', {class: 'card'},
    h('div', {class: 'job-title'}, h('h1', {}, study.name), h('span', {class: 'mono hint'}, study.id), status),
    h('p', {class: 'hint'}, `created ${fmtTime(study.created_at)}`), bar, counts),
  points, card('Sweeps', sweeps), card('Simulations', jobs));
  // the table is read once now and once more when the study ends (each read pages through it)
  let tableFinal = FINAL.has(study.status);
  pointsView(points, 'study', id, ctx);
  ctx.poll(async () => {
    const s = await api(`/studies/${id}`, {signal: ctx.signal});
    show(status, statusBadge(s.status));
    setProgress(bar, s.progress, s.status);
    const c = s.counts || {};
    counts.textContent = `${c.succeeded || 0} of ${s.n_items} done, ${c.running || 0} running, ${c.queued || 0} queued, ` +
      `${c.failed || 0} failed${s.error ? ` · ${s.error}` : ''}`;
    show(sweeps, s.sweeps.length ? h('ul', {}, s.sweeps.map((sw) => h('li', {}, h('a', {href: `#/sweep/${sw}`}, `sweep ${shortId(sw)}`))))
      : empty('No sweep in this study.'));
    show(jobs, s.jobs.length ? s.jobs.map((j) => h('a', {class: 'chip mono', href: `#/result/${j}`}, shortId(j)))
      : empty('No simulation yet.'));
    if (!tableFinal && FINAL.has(s.status)) {
      tableFinal = true;
      pointsView(points, 'study', id, ctx);
    }
    return !FINAL.has(s.status);
  }, 2000);
}
