// Jobs view: simulations, sweeps and studies with status and live progress bars.  Polls
// (never overlapping requests) and updates rows in place, keyed by id, so selections and
// scrolling survive the updates.

import {api} from '../api.js';
import {empty, errorBox, fmtDuration, fmtTime, h, loading, progressBar, select, setProgress, shortId, show, statusBadge} from '../dom.js';

const PAGE = 25;

function table(headers) {
  const tbody = h('tbody');
  return {tbody, el: h('table', {class: 'table'}, h('thead', {}, h('tr', {}, headers.map((t) => h('th', {}, t)))), tbody)};
}

/** Keep one <tr> per id: build it once (build(item) -> {tr, update(item)}), update it on each poll. */
function keyedRows(tbody, rows, items, build) {
  const seen = new Set();
  for (const item of items) {
    seen.add(item.id);
    let row = rows.get(item.id);
    if (!row) { row = build(item); rows.set(item.id, row); }
    row.update(item);
    tbody.append(row.tr);       // moves it into order
  }
  for (const [id, row] of rows) if (!seen.has(id)) { row.tr.remove(); rows.delete(id); }
}

function pager(state, total, onChange) {
  const from = total ? state.offset + 1 : 0;
  const to = Math.min(state.offset + PAGE, total);
  return h('div', {class: 'pager'},
    h('button', {type: 'button', class: 'btn btn-small', disabled: state.offset === 0,
      onclick: () => { state.offset = Math.max(0, state.offset - PAGE); onChange(); }}, '‹ newer'),
    h('span', {}, `${from}–${to} of ${total}`),
    h('button', {type: 'button', class: 'btn btn-small', disabled: to >= total,
      onclick: () => { state.offset += PAGE; onChange(); }}, 'older ›'));
}

export async function jobsView(root, {params}, ctx) {
  const status = params.get('status') || '';
  const selected = new Set((params.get('selected') || '').split(',').filter(Boolean));
  const filter = select([['', 'any status'], 'queued', 'running', 'succeeded', 'failed'], status, {id: 'status-filter'});
  filter.addEventListener('change', () => { location.hash = `#/jobs${filter.value ? `?status=${filter.value}` : ''}`; });
  const compareButton = h('button', {type: 'button', class: 'btn primary', id: 'compare-selected', disabled: true},
    'Compare selected');
  const selectedCount = h('span', {class: 'hint'});
  const syncCompare = () => {
    compareButton.disabled = selected.size < 2;
    selectedCount.textContent = selected.size ? `${selected.size} selected` : 'tick two or more succeeded simulations';
  };
  compareButton.addEventListener('click', () => { location.hash = `#/compare?ids=${[...selected].join(',')}`; });
  syncCompare();

  const sections = {
    simulations: {title: 'Simulations', path: '/simulations', offset: 0, rows: new Map(),
      table: table(['', 'name', 'id', 'status', 'progress', 'created', 'run time', 'error'])},
    sweeps: {title: 'Sweeps', path: '/sweeps', offset: 0, rows: new Map(),
      table: table(['name', 'id', 'axes', 'status', 'progress', 'points', 'created'])},
    studies: {title: 'Studies', path: '/studies', offset: 0, rows: new Map(),
      table: table(['name', 'id', 'status', 'progress', 'jobs', 'created'])},
  };
  for (const s of Object.values(sections)) {
    s.body = h('div', {class: 'table-wrap'}, loading(`Loading ${s.title.toLowerCase()}…`));
    s.pager = h('div');
    s.card = h('section', {class: 'card', id: `jobs-${s.path.slice(1)}`},
      h('header', {class: 'card-head'}, h('h2', {}, s.title), s.pager), s.body);
  }

  const buildSimulation = (job) => {
    const box = h('input', {type: 'checkbox', 'aria-label': `select ${job.name} ${shortId(job.id)}`, 'data-id': job.id,
      checked: selected.has(job.id)});
    box.addEventListener('change', () => { if (box.checked) selected.add(job.id); else selected.delete(job.id); syncCompare(); });
    const bar = progressBar(job.progress, {'data-job': job.id});
    const cells = {status: h('td'), created: h('td'), duration: h('td'), error: h('td', {class: 'error-cell'})};
    const tr = h('tr', {'data-id': job.id}, h('td', {}, box),
      h('td', {}, h('a', {href: `#/result/${job.id}`}, job.name)), h('td', {class: 'mono'}, shortId(job.id)),
      cells.status, h('td', {}, bar), cells.created, cells.duration, cells.error);
    return {tr, update(j) {
      box.disabled = j.status !== 'succeeded';
      show(cells.status, statusBadge(j.status));
      setProgress(bar, j.progress, j.status);
      cells.created.textContent = fmtTime(j.created_at);
      cells.duration.textContent = fmtDuration(j.duration_s);
      cells.error.textContent = j.error ? j.error.split('\n')[0].slice(0, 120) : '';
      cells.error.title = j.error || '';
    }};
  };
  const buildSweep = (sw) => {
    const bar = progressBar(sw.progress, {'data-sweep': sw.id});
    const cells = {status: h('td'), points: h('td')};
    const axes = sw.axes.map((a) => `${a.path} × ${a.values.length}`).join(', ');
    const tr = h('tr', {'data-id': sw.id}, h('td', {}, h('a', {href: `#/sweep/${sw.id}`}, sw.name)),
      h('td', {class: 'mono'}, shortId(sw.id)), h('td', {}, axes), cells.status, h('td', {}, bar), cells.points,
      h('td', {}, fmtTime(sw.created_at)));
    return {tr, update(s) {
      show(cells.status, statusBadge(s.status));
      setProgress(bar, s.progress, s.status);
      const c = s.counts || {};
      cells.points.textContent = `${c.succeeded || 0}/${s.n_points} done${c.failed ? `, ${c.failed} failed` : ''}`;
    }};
  };
  const buildStudy = (st) => {
    const bar = progressBar(st.progress, {'data-study': st.id});
    const cells = {status: h('td'), jobs: h('td')};
    const tr = h('tr', {'data-id': st.id}, h('td', {}, h('a', {href: `#/study/${st.id}`}, st.name)),
      h('td', {class: 'mono'}, shortId(st.id)), cells.status, h('td', {}, bar), cells.jobs, h('td', {}, fmtTime(st.created_at)));
    return {tr, update(s) {
      show(cells.status, statusBadge(s.status));
      setProgress(bar, s.progress, s.status);
      const c = s.counts || {};
      cells.jobs.textContent = `${c.succeeded || 0}/${s.n_items} done${c.failed ? `, ${c.failed} failed` : ''}`;
    }};
  };
  const builders = {simulations: buildSimulation, sweeps: buildSweep, studies: buildStudy};
  const emptyText = {
    simulations: ['No simulations', status ? ` with status ${status}` : ' yet: ', status ? '' : h('a', {href: '#/scenario'}, 'run one')],
    sweeps: ['No sweeps', status ? ` with status ${status}` : ' yet (the scenario view starts one)'],
    studies: ['No studies', status ? ` with status ${status}` : ' yet (POST /api/v1/studies queues a batch)'],
  };

  show(root,
    h('div', {class: 'view-head'}, h('h1', {}, 'Jobs'),
      h('div', {class: 'toolbar'}, h('label', {}, 'status ', filter), compareButton, selectedCount)),
    sections.simulations.card, sections.sweeps.card, sections.studies.card);

  let refreshNow = null;
  async function refresh() {
    let active = false;
    await Promise.all(Object.entries(sections).map(async ([key, s]) => {
      const query = new URLSearchParams({limit: PAGE, offset: s.offset});
      if (status) query.set('status', status);
      let page;
      try {
        page = await api(`${s.path}?${query}`, {signal: ctx.signal});
      } catch (e) {
        if (e?.name === 'AbortError') throw e;
        show(s.body, errorBox(e));
        s.rows.clear();
        throw e;
      }
      show(s.pager, pager(s, page.total, () => refreshNow?.()));
      if (!page.items.length) {
        s.rows.clear();
        show(s.body, empty(...emptyText[key]));
        return;
      }
      if (!s.body.contains(s.table.el)) show(s.body, s.table.el);
      keyedRows(s.table.tbody, s.rows, page.items, builders[key]);
      if (page.items.some((i) => i.status === 'queued' || i.status === 'running')) active = true;
    }));
    return active;
  }
  // every 1.5 s while something runs; every 6 s otherwise (new jobs from others appear)
  let quiet = 0;
  let active = true;
  ctx.poll(async () => {
    if (!active && quiet++ % 4) return true;
    active = await refresh();
    return true;
  }, 1500);
  refreshNow = () => refresh().catch(() => {});
}
