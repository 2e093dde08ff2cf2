// Study view: a batch of simulations and sweeps with its progress; links to each part.

import {api} from '../api.js';
import {card, empty, fmtTime, h, loading, progressBar, setProgress, shortId, show, statusBadge} from '../dom.js';

export async function studyView(root, {args: [id]}, ctx) {
  show(root, loading('Loading the study…'));
  const study = await api(`/studies/${id}`, {signal: ctx.signal});
  const bar = progressBar(study.progress, {id: 'study-progress'});
  const status = h('span');
  const counts = h('p', {class: 'hint'});
  const sweeps = h('div');
  const jobs = h('div', {class: 'point-grid'});
  show(root, h('section', {class: 'card'},
    h('div', {class: 'job-title'}, h('h1', {}, study.name), h('span', {class: 'mono hint'}, study.id), status),
    h('p', {class: 'hint'}, `created ${fmtTime(study.created_at)}`), bar, counts),
  card('Sweeps', sweeps), card('Simulations', jobs));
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
    return s.status !== 'succeeded' && s.status !== 'failed';
  }, 2000);
}
