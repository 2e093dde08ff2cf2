"""Diagnoses on the service: fit the imbalance with healthy runs (one after the other, each a
cached job on the batch queue), then run the hypothesis library as a study on the batch
queue and rank its finished runs against the measurement.

Nothing here blocks a worker: :func:`advance` looks at the state once, submits what the
finished runs allow and stores the ranking when it changed; the ``dualrotor.diagnose`` task
calls it and, while a calibration run or the library is still going, sends itself again
after ``POLL_S`` seconds (storing is the heartbeat); a library job that ends refreshes the
ranking at once (:func:`refresh_for_job`).  Reads (:func:`diagnosis_state`) only
read: a lost follow-up message is re-sent by :func:`stale_diagnoses` in the recovery loop
once the diagnosis has not moved for ``STALE_S``.  Concurrent deliveries are harmless: the
calibration runs are cached jobs, state changes are compare-and-set on ``version``, and a
lost race at the library step leaves at most an orphan study whose jobs are all cached.

Stages (``state["stage"]``): ``calibrating`` -> ``library`` (``study_id`` set; ``state["library"]``
holds the status, progress and ranking last stored, ``settled`` once the study is final), or
``failed`` (a calibration run failed; ``error`` says why).
"""

from __future__ import annotations

import datetime as dt
import logging
from typing import Any

from sim_core import diagnosis as dg
from sim_core.scenario import parse_scenario
from sim_core.json_safe import jsonable

from . import dispatch
from .aggregate import study_state
from .dispatch import BATCH
from .store import FAILED, SUCCEEDED, Diagnosis, Store, now
from .submission import submit_simulations, submit_study

log = logging.getLogger(__name__)

#: seconds between two looks of the follow-up task at a diagnosis in progress
POLL_S = 1.0
#: a diagnosis in progress that has not moved for this long has lost its follow-up [s]
STALE_S = 60.0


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
    dispatch.send("diagnose", diagnosis.id, BATCH)
    return diagnosis


def advance(store: Store, diagnosis_id: str) -> str:
    """One step of a diagnosis: ``waiting`` (a calibration run or the library is not done:
    look again), or the final stage (``library`` once its study is final, ``failed``)."""
    d = store.require(Diagnosis, diagnosis_id)
    stage = d.state["stage"]
    if stage == "library":
        return _refresh_library(store, d)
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
    return "waiting"


def _refresh_library(store: Store, d: Diagnosis) -> str:
    """Store the library's status, progress and ranking when they changed; ``library`` once
    the study is final (and that last state stored), else ``waiting``."""
    if d.state.get("settled"):
        return "library"
    library = _library_state(store, d)
    settled = library["study_status"] in ("succeeded", "failed")
    if library != d.state.get("library") or settled:
        store.update_diagnosis(d.id, d.version, state=dict(d.state, library=library, settled=settled))
    elif now() - d.updated_at > dt.timedelta(seconds=STALE_S / 4):
        store.update_diagnosis(d.id, d.version)      # heartbeat: a follow-up chain is alive
    return "library" if settled else "waiting"


def _hypothesis(entry: dict[str, Any]) -> dg.Hypothesis:
    return dg.Hypothesis(entry["family"], tuple((k, float(v)) for k, v in entry["params"].items()))


def _library_state(store: Store, d: Diagnosis) -> dict[str, Any]:
    """Status, progress and ranking of the library study's finished hypotheses."""
    measurement = store.get_measurement(d.measurement_id, with_arrays=False)
    n_hyp = d.state.get("n_hypotheses", 0)
    sstate = study_state(store, store.get_study(d.study_id))
    jobs = store.study_job_map(d.study_id)
    hypotheses = [_hypothesis(h) for h in d.state["hypotheses"]]
    ids = [jobs[i].id if i in jobs else None for i in range(len(hypotheses))]
    finished = [jobs[i].id for i in range(len(hypotheses)) if i in jobs and jobs[i].status == SUCCEEDED]
    fps, summaries = store.fingerprints(finished), store.summaries(finished)
    # an ensemble's members, as the ranking reads them (a result stored without them: its fingerprint)
    simulated = {j: summaries.get(j, {}).get("member_fingerprints") or fp for j, fp in fps.items()}
    entries = [(h, simulated.get(j) if j else None) for h, j in zip(hypotheses, ids)]
    extra = [{"job_id": j, "status": jobs[i].status if i in jobs else "queued",
              "warnings": summaries.get(j, {}).get("warnings", []) if j else []}
             for i, j in enumerate(ids)]
    ranking = dg.rank(measurement.fingerprint, entries, d.spec["grid"], tuple(d.state["e_fit"]), n_hyp, extra)
    failed = [{"label": h.label, "job_id": j, "error": jobs[i].error} for i, (h, j) in enumerate(zip(hypotheses, ids))
              if i in jobs and jobs[i].status == FAILED]
    status = sstate["status"]
    if status == "failed" and ranking["n_finished"]:
        status = "succeeded"        # diverged hypotheses are listed; the others are ranked
    total = dg.CALIBRATION_RUNS + n_hyp
    return jsonable({"study_status": sstate["status"], "status": status,
                     "progress": (dg.CALIBRATION_RUNS + sstate["progress"] * n_hyp) / total,
                     "ranking": ranking, "failed_hypotheses": failed})


def refresh_for_job(store: Store, job_id: str) -> None:
    """Store the ranking of every diagnosis in progress whose library holds ``job_id`` (the
    worker calls it when the job ends), so that the stored ranking follows the finished runs
    without waiting for the follow-up task behind the library's own simulations."""
    for d in store.diagnoses_of_job(job_id):
        if d.state["stage"] == "library" and not d.state.get("settled"):
            _refresh_library(store, d)


def stale_diagnoses(store: Store) -> int:
    """Send the follow-up task again for every diagnosis in progress that has not moved for
    ``STALE_S`` (its message was lost); returns how many were sent."""
    stale = store.diagnoses_not_updated_since(now() - dt.timedelta(seconds=STALE_S))
    sent = 0
    for d in stale:
        if d.state["stage"] == "calibrating" or (d.state["stage"] == "library" and not d.state.get("settled")):
            dispatch.send("diagnose", d.id, BATCH)
            store.update_diagnosis(d.id, d.version)
            sent += 1
    return sent


def diagnosis_state(store: Store, d: Diagnosis, top: int = dg.TOP) -> dict[str, Any]:
    """Status, progress and the ranking last stored (all finished hypotheses, the best
    ``top`` with their job ids for the overlay); reads the store, computes nothing heavy."""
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
    library = d.state.get("library")
    if stage == "calibrating" or library is None:       # calibrating, or the library's first look is due
        running = done_runs or any(j.status == "running" for j in calibration_jobs.values())
        out.update(status="running" if running or stage == "library" else "queued",
                   progress=done_runs / total, ranking=None)
        return out
    out.update(status=library["status"], progress=library["progress"], ranking=library["ranking"],
               failed_hypotheses=library["failed_hypotheses"], top=top)
    return out
