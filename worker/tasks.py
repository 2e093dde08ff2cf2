"""Celery tasks: ``simulate`` (one job), ``sweep`` (fan a sweep out into jobs), ``study``
(fan a study out on the batch queue), ``diagnose`` (advance a diagnosis).  Tasks take ids;
everything else is in the store, and what they do is in :mod:`services` and :mod:`sim_core`.

A simulation that fails validation, diverges or hits the soft time limit ends ``failed`` with
its message and is not retried (it would fail again); a transient store or broker error is
retried with exponential backoff.  While a job runs, a thread writes its heartbeat and progress
every ``DUALROTOR_PROGRESS_INTERVAL`` (model set-up and result storage included), and the run
checks the soft time limit between chunks of steps, so a live job is never taken for a dead
one and a long one stops at its limit.
"""

from __future__ import annotations

import logging
import os
import threading
import time
import traceback

from celery.exceptions import SoftTimeLimitExceeded

from services.artifacts import get_artifacts
from services.diagnosis import POLL_S, advance, refresh_for_job
from services.dispatch import BATCH
from services.outages import TRANSIENT
from services.settings import get_settings
from services.store import Store, Study, Sweep, get_store
from services.results import replace_arrays, save_result
from services.submission import check_limits, check_steps, expand_study, expand_sweep
from sim_core.scenario import ScenarioError, parse_scenario
from sim_core.simulate import SimulationDiverged, prepare, simulate as run_simulation, simulate_and_fingerprint

from .celery_app import RETRY, app

log = logging.getLogger(__name__)


class JobTakenOver(RuntimeError):
    """The store gave this job to another delivery (this one was thought dead)."""


def _worker_name(task) -> str:
    return f"{task.request.hostname or 'local'}/pid {os.getpid()}"


def _not_claimed(store: Store, job_id: str, task_id: str, stale_after: float) -> str:
    """Why a delivery did not get its job (the rare path: a second read)."""
    if store.fail_exhausted(job_id, task_id, stale_after):
        return "failed"
    job = store.get_job(job_id)
    if job is None:
        return "missing"
    if job.status in ("succeeded", "failed"):
        return f"already {job.status}"
    return "skipped: running elsewhere"


@app.task(bind=True, name="dualrotor.simulate", **RETRY)
def simulate(self, job_id: str) -> str:
    """Run one job; returns its final status (or why it was skipped).  A job that ended
    refreshes the ranking of the diagnoses whose library holds it."""
    status = _run_job(self, job_id)
    if status in ("succeeded", "failed"):
        try:
            refresh_for_job(get_store(), job_id)
        except Exception:  # bookkeeping only: the diagnosis' follow-up task refreshes it too
            log.exception("job %s: refreshing its diagnoses failed", job_id)
    return status


class Heartbeat(threading.Thread):
    """Writes the job's heartbeat and its latest progress share every ``interval`` seconds
    while the task works on it; :meth:`check` (between chunks) raises when the store gave
    the job to another delivery or the soft time limit has passed."""

    def __init__(self, store: Store, job_id: str, task_id: str, interval: float, soft_limit_s: float):
        super().__init__(daemon=True, name=f"heartbeat-{job_id}")
        self.store, self.job_id, self.task_id, self.interval = store, job_id, task_id, interval
        self.deadline = time.monotonic() + soft_limit_s
        self.share = 0.0
        self.taken_over = False
        self.stopped = threading.Event()

    def run(self) -> None:
        while not self.stopped.wait(self.interval):
            try:
                if not self.store.heartbeat(self.job_id, self.task_id, self.share):
                    self.taken_over = True
                    return
            except Exception:  # a store outage: the next beat tries again
                log.warning("job %s: heartbeat not written", self.job_id, exc_info=True)

    def check(self, share: float) -> None:
        self.share = share
        if self.taken_over:
            raise JobTakenOver(self.job_id)
        if time.monotonic() > self.deadline:
            raise SoftTimeLimitExceeded()

    def __enter__(self) -> "Heartbeat":
        self.start()
        return self

    def __exit__(self, *_exc) -> None:
        self.stopped.set()


def _run_job(task, job_id: str) -> str:
    settings = get_settings()
    store = get_store()
    task_id = task.request.id
    job = store.claim(job_id, task_id, _worker_name(task), settings.stale_after)
    if job is None:
        return _not_claimed(store, job_id, task_id, settings.stale_after)
    try:
        with Heartbeat(store, job_id, task_id, settings.progress_interval, settings.task_soft_time_limit) as beat:
            scenario = parse_scenario(job.scenario)
            check_limits(scenario, settings)
            t0 = time.perf_counter()
            prep = prepare(scenario)
            check_steps(prep.step, scenario, settings)
            result, result_fingerprint = simulate_and_fingerprint(scenario, beat.check, prepared=prep)
            duration = time.perf_counter() - t0
            save_result(store, get_artifacts(), job, task_id, result, result_fingerprint, result.summary(), duration)
    except JobTakenOver:
        return "skipped: taken over"
    except ScenarioError as exc:
        store.fail(job_id, task_id, f"invalid scenario: {exc}")
        return "failed"
    except SimulationDiverged as exc:
        store.fail(job_id, task_id, str(exc))
        return "failed"
    except SoftTimeLimitExceeded:
        store.fail(job_id, task_id, f"stopped at the soft time limit of {settings.task_soft_time_limit} s "
                                    "(DUALROTOR_TASK_SOFT_TIME_LIMIT)")
        return "failed"
    except TRANSIENT:
        raise
    except Exception as exc:  # a defect: record it on the job instead of retrying forever
        log.exception("job %s failed", job_id)
        store.fail(job_id, task_id, f"internal error: {type(exc).__name__}: {exc}\n"
                                    + "".join(traceback.format_exception(exc)[-3:]))
        return "failed"
    return "succeeded"


@app.task(bind=True, name="dualrotor.sweep", **RETRY)
def sweep(self, sweep_id: str) -> int:
    """Create one job per point of a sweep (found or new) and queue the new ones."""
    store = get_store()
    try:
        return expand_sweep(store, sweep_id)
    except ScenarioError as exc:       # the API validated every point; this is a stale message
        store.set_error(Sweep, sweep_id, str(exc))
        return 0
    except LookupError:
        return 0


@app.task(bind=True, name="dualrotor.study", **RETRY)
def study(self, study_id: str) -> None:
    """Expand a study's simulations and sweeps into jobs on the batch queue."""
    store = get_store()
    try:
        expand_study(store, study_id)
    except ScenarioError as exc:
        store.set_error(Study, study_id, str(exc))
    except LookupError:
        pass


@app.task(bind=True, name="dualrotor.diagnose", **RETRY)
def diagnose(self, diagnosis_id: str) -> str:
    """Advance a diagnosis; while a calibration run or the library is going, look again in
    POLL_S seconds."""
    store = get_store()
    try:
        stage = advance(store, diagnosis_id)
    except LookupError:
        return "missing"
    except ScenarioError as exc:
        d = store.get_diagnosis(diagnosis_id)
        store.update_diagnosis(diagnosis_id, d.version, state=dict(d.state, stage="failed"), error=str(exc))
        return "failed"
    if stage == "waiting":
        self.apply_async(args=(diagnosis_id,), countdown=POLL_S, queue=BATCH)
    return stage


@app.task(bind=True, name="dualrotor.recompute_arrays", **RETRY)
def recompute_arrays(self, job_id: str) -> str:
    """Run a stored result's scenario again and keep its arrays under the job's (new) storage
    policy; the fingerprint stays as stored (the run is reproducible)."""
    store = get_store()
    job = store.get_job(job_id)
    if job is None or store.get_result(job_id, with_arrays=False) is None:
        return "missing"
    try:
        result = run_simulation(parse_scenario(job.scenario))
    except (ScenarioError, SimulationDiverged) as exc:  # it ran before: the code changed since
        log.error("job %s: recomputing its arrays failed: %s", job_id, exc)
        return "failed"
    replace_arrays(store, get_artifacts(), job, result)
    return "stored"
