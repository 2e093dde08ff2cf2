"""Diagnoses on the service: fit the imbalance with healthy runs (one after the other, each a
cached job on the batch queue), then run the hypothesis library as a study on the batch
queue; the ranking is computed on read from the finished jobs' fingerprints, so it is
visible (and refines) while the study runs.

Nothing here blocks a worker: :func:`advance` looks at the state once and submits what the
finished runs allow; the ``dualrotor.diagnose`` task calls it and, while a calibration run
is still going, sends itself again after ``POLL_S`` seconds (and touches ``updated_at`` as a
heartbeat).  A lost task message is re-sent by :func:`diagnosis_state` (the read) once the
diagnosis has not moved for ``STALE_S``.  Concurrent deliveries are harmless: the calibration
runs are cached jobs, state changes are compare-and-set on ``version``, and a lost race at
the library step leaves at most an orphan study whose jobs are all cached.

Stages (``state["stage"]``): ``calibrating`` -> ``library`` (``study_id`` set), or ``failed``
(a calibration run failed; ``error`` says why).
"""

from __future__ import annotations

import datetime as dt
import logging
from typing import Any

from kombu.exceptions import OperationalError as BrokerError
from redis.exceptions import ConnectionError as RedisConnectionError
from sqlalchemy.exc import DBAPIError, OperationalError

from dualrotor.store import FAILED, SUCCEEDED, Diagnosis, Store, get_store, now
from sim_core import diagnosis as dg
from sim_core.scenario import ScenarioError, parse_scenario

from .aggregate import study_state
from .celery_app import BATCH, app
from .submit import _send, submit_simulations, submit_study

log = logging.getLogger(__name__)

POLL_S = 1.0
STALE_S = 60.0
#: as worker.tasks: transient store/broker errors are retried with backoff
RETRY = {"autoretry_for": (OperationalError, DBAPIError, BrokerError, RedisConnectionError, ConnectionError),
         "retry_backoff": 2, "retry_backoff_max": 120, "retry_jitter": True, "max_retries": 10}


def _base(measurement, spec: dict[str, Any]) -> dict[str, Any]:
    return dg.base_scenario(measurement.omega_L, measurement.omega_H, spec.get("simulation"))


def _calibration_scenario(base: dict[str, Any], e: tuple[float, float], k: int):
    return parse_scenario(dg.with_imbalance(base, e[0], e[1], name=f"diagnosis calibration {k}"))


def submit_diagnosis(store: Store, measurement, grid: dict[str, Any] | None = None,
                     simulation: dict[str, Any] | None = None) -> Diagnosis:
    """Record a diagnosis of a stored measurement, queue its first calibration run and the
    task that follows it up.  ``grid`` and ``simulation`` as :func:`sim_core.diagnosis.parse_grid`
    and :func:`~sim_core.diagnosis.base_scenario` take them (validated here: ScenarioError)."""
    grid = dg.parse_grid(grid)
    spec = {"grid": grid, "simulation": dict(simulation or {})}
    base = _base(measurement, spec)
    dg.calibration_keys(measurement.fingerprint)
    e0 = dg.imbalance_step(measurement.fingerprint, [])
    job, _ = submit_simulations(store, [_calibration_scenario(base, e0, 0)], BATCH)[0]
    state = {"stage": "calibrating", "calibration": [{"e_L": e0[0], "e_H": e0[1], "job_id": job.id}],
             "n_hypotheses": len(dg.hypotheses(grid))}
    diagnosis = store.add_diagnosis(measurement.id, spec, state)
    _send("diagnose", diagnosis.id, BATCH)
    return diagnosis


def advance(store: Store, diagnosis_id: str) -> str:
    """One step of a diagnosis: ``waiting`` (a calibration run is not done), or the stage."""
    d = store.require(Diagnosis, diagnosis_id)
    stage = d.state["stage"]
    if stage != "calibrating":
        return stage
    measurement = store.get_measurement(d.measurement_id, with_arrays=False)
    runs = d.state["calibration"]
    job = store.get_job(runs[-1]["job_id"])
    if job is None or job.status == FAILED:
        reason = job.error if job is not None else "its job is missing"
        store.update_diagnosis(d.id, d.version, state=dict(d.state, stage="failed"),
                               error=f"calibration run {len(runs) - 1} failed: {reason}")
        return "failed"
    fps = store.fingerprints([r["job_id"] for r in runs]) if job.status == SUCCEEDED else {}
    if job.status != SUCCEEDED or any(r["job_id"] not in fps for r in runs):
        if now() - d.updated_at > dt.timedelta(seconds=STALE_S / 4):
            store.update_diagnosis(d.id, d.version)      # heartbeat: a follow-up chain is alive
        return "waiting"
    history = [((r["e_L"], r["e_H"]), fps[r["job_id"]]) for r in runs]
    e_next = dg.imbalance_step(measurement.fingerprint, history)
    base = _base(measurement, d.spec)
    if len(runs) < dg.CALIBRATION_RUNS:
        job, _ = submit_simulations(store, [_calibration_scenario(base, e_next, len(runs))], BATCH)[0]
        state = dict(d.state, calibration=runs + [{"e_L": e_next[0], "e_H": e_next[1], "job_id": job.id}])
        store.update_diagnosis(d.id, d.version, state=state)      # lost race: the other delivery did it
        return "waiting"
    grid = d.spec["grid"]
    hypotheses = dg.hypotheses(grid)
    items = [{"kind": "simulation", "scenario": dg.hypothesis_scenario(base, h, e_next, grid["pedestal"])}
             for h in hypotheses]
    study = submit_study(store, f"diagnosis {d.id} of {measurement.name}"[:200], items)
    state = dict(d.state, stage="library", e_fit=list(e_next), hypotheses=[h.to_dict() for h in hypotheses])
    # a second delivery that got here too leaves an orphan study whose jobs are all cached
    store.update_diagnosis(d.id, d.version, state=state, study_id=study.id)
    return "library"


@app.task(bind=True, name="dualrotor.diagnose", **RETRY)
def diagnose(self, diagnosis_id: str) -> str:
    """Advance a diagnosis; while a calibration run is going, check again in POLL_S seconds."""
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


def _hypothesis(entry: dict[str, Any]) -> dg.Hypothesis:
    return dg.Hypothesis(entry["family"], tuple((k, float(v)) for k, v in entry["params"].items()))


def diagnosis_state(store: Store, d: Diagnosis, top: int = dg.TOP) -> dict[str, Any]:
    """Status, progress and the ranking so far (all finished hypotheses, the best ``top``
    with their job ids for the overlay)."""
    measurement = store.get_measurement(d.measurement_id, with_arrays=False)
    stage = d.state["stage"]
    runs = d.state["calibration"]
    n_hyp = d.state.get("n_hypotheses", 0)
    calibration_jobs = {j.id: j for j in (store.get_job(r["job_id"]) for r in runs) if j is not None}
    out: dict[str, Any] = {
        "id": d.id, "measurement_id": d.measurement_id, "study_id": d.study_id, "stage": stage,
        "error": d.error, "created_at": d.created_at, "updated_at": d.updated_at, "spec": d.spec,
        "calibration": [dict(r, status=calibration_jobs[r["job_id"]].status if r["job_id"] in calibration_jobs
                             else "missing") for r in runs],
        "n_hypotheses": n_hyp,
    }
    done_runs = sum(1 for j in calibration_jobs.values() if j.status in (SUCCEEDED, FAILED))
    total = dg.CALIBRATION_RUNS + n_hyp
    if stage == "failed":
        out.update(status="failed", progress=done_runs / total, ranking=None)
        return out
    if stage == "calibrating":
        if (now() - d.updated_at) > dt.timedelta(seconds=STALE_S):
            _send("diagnose", d.id, BATCH)          # the follow-up message may have been lost
            store.update_diagnosis(d.id, d.version)
        out.update(status="running" if done_runs or any(j.status == "running" for j in calibration_jobs.values())
                   else "queued", progress=done_runs / total, ranking=None)
        return out
    study = store.get_study(d.study_id)
    sstate = study_state(store, study)
    jobs = store.study_job_map(d.study_id)
    hypotheses = [_hypothesis(h) for h in d.state["hypotheses"]]
    ids = [jobs[i].id if i in jobs else None for i in range(len(hypotheses))]
    fps = store.fingerprints([jobs[i].id for i in range(len(hypotheses)) if i in jobs and jobs[i].status == SUCCEEDED])
    entries = [(h, fps.get(j) if j else None) for h, j in zip(hypotheses, ids)]
    extra = [{"job_id": j, "status": jobs[i].status if i in jobs else "queued"} for i, j in enumerate(ids)]
    ranking = dg.rank(measurement.fingerprint, entries, d.spec["grid"], tuple(d.state["e_fit"]), n_hyp, extra)
    failed = [{"label": h.label, "job_id": j, "error": jobs[i].error} for i, (h, j) in enumerate(zip(hypotheses, ids))
              if i in jobs and jobs[i].status == FAILED]
    status = sstate["status"]
    if status == "failed" and ranking["n_finished"]:
        status = "succeeded"        # diverged hypotheses are listed; the others are ranked
    out.update(status=status, progress=(dg.CALIBRATION_RUNS + sstate["progress"] * n_hyp) / total,
               ranking=ranking, failed_hypotheses=failed, top=top)
    return out
