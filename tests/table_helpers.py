"""A small study written straight into a store (no simulation is needed to read a table):
two simulations and a three-point sweep, with synthetic fingerprints; two of the sweep's points
ran as 3-member ensembles (a synthetic spread of every numeric value)."""

from __future__ import annotations

import uuid

from deployments import ApiServer, embedded_env
from sqlalchemy import insert

from services.settings import Settings
from services.store import SUCCEEDED, Job, Result, Store
from sim_core.presets import preset_dict
from sim_core.signatures.fingerprint import FINGERPRINT_KEYS, FINGERPRINT_TEXT_KEYS

GAPS = [1e-5, 2e-5, 3e-5]
#: the artifact manifest of a result that keeps no arrays (storage policy "fingerprint")
FINGERPRINT_ONLY = {"store": "folder", "storage": {"policy": "fingerprint"}, "sample_rate": None, "n_samples": 0,
                    "t0": None, "bytes": {}, "info": {}}


def synthetic_fingerprint(seed: float) -> dict:
    """Every fingerprint key: a number derived from the seed, or a label for the text keys."""
    return {key: (f"label{seed:g}" if key in FINGERPRINT_TEXT_KEYS else seed * (i + 1))
            for i, key in enumerate(FINGERPRINT_KEYS)}


def synthetic_spread(fingerprint: dict) -> dict:
    """An ensemble fingerprint around ``fingerprint`` (taken as member 1): for every numeric
    value v, mean 1.05 v, std 0.1 v, min 0.8 v and max 1.3 v (asymmetric, so bars above and
    below differ)."""
    return {key: {"mean": 1.05 * v, "std": 0.1 * v, "min": 0.8 * v, "max": 1.3 * v}
            for key, v in fingerprint.items() if key not in FINGERPRINT_TEXT_KEYS}


def add_job(store: Store, scenario: dict, fingerprint: dict | None, warnings: list | None = None,
            ensemble: dict | None = None) -> str:
    """A job (succeeded with a result when it has a ``fingerprint``, else queued); ``ensemble``:
    the result's ensemble fingerprint (3 members).  The summary has the fields a result's
    answer needs (a click in a plot opens the result view), no channel: its channel answers
    are the 409 of a fingerprint-only result."""
    job_id = uuid.uuid4().hex
    summary = {"scenario": "t", "channels": {}, "rub": {}, "wall_time_s": None, "steps": None, "step_s": None,
               "method": None, "transient": None, "reduction": None, "warnings": warnings or []}
    if ensemble is not None:
        summary.update(ensemble_size=3, ensemble_fingerprint=ensemble)
    with store.session() as s:
        s.execute(insert(Job).values(id=job_id, scenario_hash=job_id, name="t", scenario=scenario, queue="batch",
                                     status=SUCCEEDED if fingerprint else "queued"))
        if fingerprint:
            # stored as a study stores its points: fingerprint and summary, no arrays
            s.execute(insert(Result).values(job_id=job_id, npz=b"", fingerprint=fingerprint, size_bytes=0,
                                            summary=summary, artifacts=FINGERPRINT_ONLY))
    return job_id


def make_study(store: Store) -> dict:
    """Two simulations (healthy at omega_H = 240 rad/s, rub at 250 rad/s; the second not run
    yet) and a sweep of the HP rub gap over three points."""
    paper = preset_dict("paper")
    healthy = {**paper, "operating": {**paper["operating"], "omega_H": 240.0}}
    rubbing = {**paper, "operating": {**paper["operating"], "omega_H": 250.0},
               "faults": {**paper["faults"], "rub": {**paper["faults"]["rub"], "enabled": True}}}
    items = [{"kind": "simulation", "scenario": healthy}, {"kind": "simulation", "scenario": rubbing},
             {"kind": "sweep", "name": "gaps", "base": rubbing, "axes": [{"path": "faults.rub.gap_H", "values": GAPS}]}]
    row = store.add_study("table study", {"items": items}, 5)
    jobs = [add_job(store, healthy, synthetic_fingerprint(1.0),
                    [{"code": "short_window", "message": "kept window under a beat", "time_s": None, "channel": None}]), add_job(store, rubbing, None)]
    store.add_study_jobs(row.id, [(0, jobs[0]), (1, jobs[1])])
    sweep = store.add_sweep("gaps", rubbing, items[2]["axes"], "batch", study_id=row.id, study_index=2)
    # the first two points ran as ensembles; the last is not flagged
    points = [add_job(store, rubbing, synthetic_fingerprint(10.0 + i),
                      [{"code": "few_revolutions", "message": "under 5 revolutions", "time_s": None, "channel": None}]
                      if i < 2 else [], synthetic_spread(synthetic_fingerprint(10.0 + i)) if i < 2 else None)
              for i in range(3)]
    store.add_sweep_points(sweep.id, [(i, [g], j) for i, (g, j) in enumerate(zip(GAPS, points))])
    return {"id": row.id, "sweep": sweep.id, "jobs": jobs + points}


def served_study(data_root):
    """A live API (embedded deployment, no worker) whose store holds :func:`make_study`;
    yields (base URL, the study's ids)."""
    senv = embedded_env(data_root)
    senv.data_dir.mkdir(parents=True)
    store = Store(Settings(data_dir=senv.data_dir).store_url)
    store.create_schema()
    study = make_study(store)
    store.engine.dispose()
    api = ApiServer(senv).wait_ready()
    yield api.url, study
    api.stop_checked(forbidden=("internal error",))
