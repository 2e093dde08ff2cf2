// The dashboard's entry: hash routing (a URL per view), the health indicator and the
// life cycle of views (each gets an AbortSignal, aborted when the user navigates away, and
// a poll() helper that never overlaps requests and stops with the view).

import {api, ApiError, isAbort, NetworkError} from './api.js';
import {errorBox, h, select, show} from './dom.js';
import {purgeAll} from './plots.js';
import {currentUnits, DISPLACEMENT_UNITS, PHASE_UNIT, setUnits, SPEED_UNITS} from './units.js';
import {campbellView} from './views/campbell.js';
import {compareView} from './views/compare.js';
import {diagnosisHomeView, diagnosisView} from './views/diagnosis.js';
import {jobsView} from './views/jobs.js';
import {measurementView} from './views/measurement.js';
import {resultView} from './views/result.js';
import {scenarioView} from './views/scenario.js';
import {studyView} from './views/study.js';
import {sweepView} from './views/sweep.js';

const ROUTES = [
  [/^\/scenario$/, 'scenario', scenarioView],
  [/^\/jobs$/, 'jobs', jobsView],
  [/^\/result\/([A-Za-z0-9_-]+)$/, 'jobs', resultView],
  [/^\/compare$/, 'compare', compareView],
  [/^\/sweep\/([A-Za-z0-9_-]+)$/, 'jobs', sweepView],
  [/^\/study\/([A-Za-z0-9_-]+)$/, 'jobs', studyView],
  [/^\/campbell$/, 'campbell', campbellView],
  [/^\/diagnosis$/, 'diagnosis', diagnosisHomeView],
  [/^\/diagnosis\/([A-Za-z0-9_-]+)$/, 'diagnosis', diagnosisView],
  [/^\/measurement\/([A-Za-z0-9_-]+)$/, 'diagnosis', measurementView],
];

const root = document.getElementById('view');
const banner = document.getElementById('banner');
let current = null;

/** Show or clear the page-wide banner (API down and the like). */
export function setBanner(text) {
  banner.hidden = !text;
  banner.textContent = text || '';
}

function parseHash() {
  const raw = location.hash.replace(/^#/, '') || '/scenario';
  const [path, query = ''] = raw.split('?');
  return {path: decodeURIComponent(path), params: new URLSearchParams(query)};
}

function makeContext(controller) {
  const {signal} = controller;
  return {
    signal,
    /**
     * Run `step` now and again `interval` ms after each run finishes, until it returns
     * false or the view goes away.  Failures show the banner and back off.
     */
    poll(step, interval = 1500) {
      let delay = interval;
      const run = async () => {
        if (signal.aborted) return;
        let again = true;
        try {
          again = (await step()) !== false;
          setBanner('');
          delay = interval;
        } catch (e) {
          if (isAbort(e) || signal.aborted) return;
          if (e instanceof NetworkError) setBanner(`${e.message}`);
          else setBanner(`${e.title || 'Error'}: ${e.message}`);
          delay = Math.min(delay * 2, 15000);
        }
        if (again && !signal.aborted) {
          const wait = document.hidden ? Math.max(delay, 5000) : delay;
          const timer = setTimeout(run, wait);
          signal.addEventListener('abort', () => clearTimeout(timer), {once: true});
        }
      };
      run();
    },
  };
}

async function route() {
  if (current) current.abort();
  purgeAll(root);
  setBanner('');
  const {path, params} = parseHash();
  const entry = ROUTES.map(([re, nav, view]) => [path.match(re), nav, view]).find(([m]) => m);
  for (const a of document.querySelectorAll('#nav a[data-view]')) {
    a.classList.toggle('active', !!entry && a.dataset.view === entry[1]);
  }
  const controller = new AbortController();
  current = controller;
  show(root);
  if (!entry) {
    show(root, errorBox({title: 'Not found', message: `No view at '${path}'.`}),
      h('p', {}, h('a', {href: '#/scenario'}, 'Go to the scenario view')));
    return;
  }
  const [match, , view] = entry;
  root.dataset.view = view.name;
  try {
    await view(root, {args: match.slice(1), params}, makeContext(controller));
  } catch (e) {
    if (isAbort(e) || controller.signal.aborted) return;
    if (!(e instanceof ApiError || e instanceof NetworkError)) console.error(e);   // a defect of the page
    show(root, errorBox(e, () => route()));
  }
}

async function health() {
  const el = document.getElementById('health');
  try {
    const hl = await api('/health');
    // what runs tasks side by side: pool processes, not worker nodes (one node runs -c of them)
    const processes = hl.workers?.processes;
    el.textContent = `${hl.status === 'ok' ? 'API ok' : 'degraded'} · ${processes ?? '?'} worker` +
      ` process${processes === 1 ? '' : 'es'}`;
    el.className = `health health-${hl.status}`;
    // without a token a server that sets tokens tells its status only
    el.title = hl.workers === undefined ? 'details need an API token' :
      `database ${hl.database.status}, broker ${hl.broker.status}, workers ${hl.workers.status}` +
      ` (${hl.workers.count ?? '?'} worker node${hl.workers.count === 1 ? '' : 's'})` +
      ` (${hl.deployment}, version ${hl.version}${hl.auth ? ', token required' : ''})`;
  } catch (e) {
    el.textContent = 'API unreachable';
    el.className = 'health health-down';
    el.title = e.message;
  }
  setTimeout(health, 20000);
}

/** The unit choice in the top bar: a change redraws the current view in the new units. */
function unitPicker() {
  const chosen = currentUnits();
  const options = (units) => Object.entries(units).map(([key, u]) => [key, u.label]);
  const displacement = select(options(DISPLACEMENT_UNITS), chosen.displacement,
    {id: 'unit-displacement', 'aria-label': 'displacement unit'});
  const speed = select(options(SPEED_UNITS), chosen.speed, {id: 'unit-speed', 'aria-label': 'speed unit'});
  const change = () => { setUnits({displacement: displacement.value, speed: speed.value}); route(); };
  displacement.addEventListener('change', change);
  speed.addEventListener('change', change);
  show(document.getElementById('units'), h('label', {}, 'displacement ', displacement), h('label', {}, 'speed ', speed),
    h('span', {class: 'units-fixed'}, `phase ${PHASE_UNIT} · force N · frequency Hz`));
}

window.addEventListener('hashchange', route);
window.addEventListener('load', () => {
  if (!window.Plotly) setBanner('plotly.js did not load from /static/plotly.min.js: plots cannot be drawn.');
});
unitPicker();
route();
health();
