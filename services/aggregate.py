"""A sweep's (or study's) state and aggregates, computed from the points finished so far.

Nothing here waits: an aggregate of a running sweep holds the finished points and leaves the
others ``None``, so a client can draw the impact-force curve while the sweep runs.  The
physics of each aggregate is in :mod:`sim_core.signatures`; this module only gathers points.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim_core.result import SimulationResult
from sim_core.json_safe import jsonable
from sim_core.signatures import ROTORS, STATIONS, impact_map, impact_vs_axis, max_displacement, waterfall

from .artifacts import get_artifacts
from .results import ArraysNotStored, read_result
from .store import FINAL, QUEUED, RUNNING, SUCCEEDED, Job, Store, Sweep, status_counts


#: impact-map quantity -> the fingerprint key of each rotor's value (``rub_{rotor}.<key>``)
IMPACT_KEYS = {"rms_force_N": "rms_force", "contact_fraction": "contact_fraction", "peak_force_N": "peak_force"}


def _progress(jobs: list[Job], n_expected: int) -> float:
    if n_expected == 0:
        return 1.0
    return float(sum(1.0 if j.status in FINAL else j.progress for j in jobs) / n_expected)


def combined_status(counts: dict[str, int], n_expected: int, expanded: bool) -> str:
    """queued until a point runs; running until every point is final; then succeeded, or
    failed when any point failed (the finished points stay readable)."""
    final = counts.get(SUCCEEDED, 0) + counts.get("failed", 0)
    if expanded and final >= n_expected:
        return "failed" if counts.get("failed", 0) else SUCCEEDED
    if counts.get(RUNNING, 0) or final:
        return RUNNING
    return QUEUED


def sweep_status(sweep: Sweep, counts: dict[str, int]) -> str:
    return "failed" if sweep.error else combined_status(counts, sweep.n_points, sweep.expanded)


def study_status(study, counts: dict[str, int]) -> str:
    """Before expansion a study expects its items; after, the jobs it made (a job once)."""
    expected = sum(counts.values()) if study.expanded else study.n_items
    return "failed" if study.error else combined_status(counts, expected, study.expanded)


def sweep_state(store: Store, sweep: Sweep) -> dict[str, Any]:
    points = store.sweep_points(sweep.id)
    jobs = [j for _, j in points]
    counts = status_counts(jobs)
    status = sweep_status(sweep, counts)
    return {
        "id": sweep.id, "name": sweep.name, "status": status, "error": sweep.error,
        "created_at": sweep.created_at, "study_id": sweep.study_id, "queue": sweep.queue,
        "axes": sweep.axes, "n_points": sweep.n_points, "counts": counts,
        "progress": _progress(jobs, sweep.n_points),
        "points": [{"index": p.index, "values": p.values, "job_id": j.id, "status": j.status,
                    "progress": j.progress, "error": j.error} for p, j in points],
    }


def _finished(store: Store, sweep: Sweep) -> tuple[list[Any], list[str]]:
    points = [(p, j) for p, j in store.sweep_points(sweep.id) if j.status == SUCCEEDED]
    return [p for p, _ in points], [j.id for _, j in points]


def _point_refs(points: list[Any], job_ids: list[str], summaries: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The finished points with their job, validity warnings (a plot marks flagged points) and
    ensemble size, from their results' summaries (``Store.summaries``)."""
    return [{"index": p.index, "values": p.values, "job_id": j, "warnings": summaries.get(j, {}).get("warnings", []),
             "ensemble_size": summaries.get(j, {}).get("ensemble_size") or 1}
            for p, j in zip(points, job_ids)]


def _spread(summaries: dict[str, dict[str, Any]], job_ids: list[str],
            keys: dict[str, str]) -> dict[str, list[dict[str, float] | None]]:
    """Series name -> per point the ensemble's ``{"mean", "std", "min", "max"}`` of the fingerprint
    key behind that series (``info.ensemble_fingerprint``, sim_core.ensemble); None where the point
    ran one member or a member has no value."""
    ensembles = {j: summaries.get(j, {}).get("ensemble_fingerprint") or {} for j in job_ids}
    return {name: [jsonable(ensembles[j].get(key)) for j in job_ids] for name, key in keys.items()}


def impact(store: Store, sweep: Sweep) -> dict[str, Any]:
    """RMS rub force, contact fraction, peak force and rub class per rotor at every finished point;
    on a 2-axis sweep also as (axis1 x axis2) grids with ``None`` where a point is not done."""
    points, job_ids = _finished(store, sweep)
    fps, summaries = store.fingerprints(job_ids), store.summaries(job_ids)
    items = [fps[j] for j in job_ids]
    curve = impact_vs_axis(items, np.arange(len(items), dtype=float))
    out: dict[str, Any] = {
        "axes": sweep.axes, "n_points": sweep.n_points, "n_finished": len(items),
        "points": _point_refs(points, job_ids, summaries),
        "rms_force_N": {r: jsonable(curve.rms_force[r]) for r in ROTORS},
        "peak_force_N": {r: jsonable(curve.peak_force[r]) for r in ROTORS},
        "contact_fraction": {r: jsonable(curve.contact_fraction[r]) for r in ROTORS},
        "rub_class": {r: list(curve.rub_class[r]) for r in ROTORS},
        "spread": {quantity: _spread(summaries, job_ids, {r: f"rub_{r}.{key}" for r in ROTORS})
                   for quantity, key in IMPACT_KEYS.items()},
    }
    if len(sweep.axes) == 2:
        n1, n2 = len(sweep.axes[0]["values"]), len(sweep.axes[1]["values"])
        grid = impact_map(items, np.arange(n1, dtype=float), np.arange(n2, dtype=float), [p.index for p in points])
        out["grid"] = {"rms_force_N": {r: jsonable(grid.rms_force[r]) for r in ROTORS},
                       "peak_force_N": {r: jsonable(grid.peak_force[r]) for r in ROTORS},
                       "contact_fraction": {r: jsonable(grid.contact_fraction[r]) for r in ROTORS},
                       "rub_class": {r: jsonable(grid.rub_class[r]) for r in ROTORS}}
    return out


def max_displacements(store: Store, sweep: Sweep, direction: str = "x") -> dict[str, Any]:
    """Max |x| (or |y|) of each station at every finished point [m]."""
    points, job_ids = _finished(store, sweep)
    fps, summaries = store.fingerprints(job_ids), store.summaries(job_ids)
    md = max_displacement([fps[j] for j in job_ids], np.arange(len(job_ids), dtype=float), STATIONS, direction)
    return {"axes": sweep.axes, "n_points": sweep.n_points, "n_finished": len(job_ids), "direction": direction,
            "unit": "m", "points": _point_refs(points, job_ids, summaries),
            "values": {s: jsonable(v) for s, v in md.values.items()},
            "spread": _spread(summaries, job_ids, {s: f"{s}.{direction}.max_abs" for s in md.values})}


def _with_channel(store: Store, points: list[Any], job_ids: list[str], channel: str
                  ) -> tuple[list[Any], list[str], list[SimulationResult]]:
    """The points whose result keeps ``channel`` (a point stored with storage=fingerprint has
    none), with that channel read (``t`` and it only)."""
    artifacts = get_artifacts()
    kept = []
    for point, job_id in zip(points, job_ids):
        job, row = store.get_job(job_id), store.get_result(job_id, with_arrays=False)
        try:
            kept.append((point, job_id, read_result(store, artifacts, job, row, [channel])))
        except (ArraysNotStored, KeyError):
            continue
    return [p for p, _, _ in kept], [j for _, j, _ in kept], [r for _, _, r in kept]


def sweep_waterfall(store: Store, sweep: Sweep, channel: str, max_frequency_hz: float) -> dict[str, Any]:
    """Amplitude spectra of ``channel`` at every finished point that keeps its arrays, on one
    frequency grid."""
    points, job_ids, results = _with_channel(store, *_finished(store, sweep), channel)
    if not job_ids:
        return {"channel": channel, "axes": sweep.axes, "n_points": sweep.n_points, "n_finished": 0,
                "points": [], "frequency_hz": [], "amplitude": [], "unit": "m"}
    wf = waterfall(results, np.arange(len(results), dtype=float), channel, max_frequency_hz)
    return {"channel": channel, "axes": sweep.axes, "n_points": sweep.n_points, "n_finished": len(job_ids),
            "points": _point_refs(points, job_ids, store.summaries(job_ids)),
            "frequency_hz": wf.frequency_hz.tolist(), "amplitude": wf.amplitude.tolist(), "unit": "m",
            "window": wf.window}


def study_state(store: Store, study) -> dict[str, Any]:
    jobs = store.study_jobs(study.id)
    counts = status_counts(jobs)
    n_jobs = max(len(jobs), 1) if study.expanded else study.n_items
    status = study_status(study, counts)
    sweeps, _ = store.list_sweeps(limit=10_000, study_id=study.id)
    return {"id": study.id, "name": study.name, "status": status, "error": study.error,
            "created_at": study.created_at, "n_items": study.n_items, "n_jobs": len(jobs), "counts": counts,
            "progress": _progress(jobs, n_jobs), "sweeps": [s.id for s in sweeps],
            "jobs": [j.id for j in jobs], "flagged": _flagged(store, jobs)}


def _flagged(store: Store, jobs: list[Job]) -> dict[str, list[dict[str, Any]]]:
    """job id -> validity warnings, for the finished jobs that have any."""
    warnings = store.result_warnings([j.id for j in jobs if j.status == SUCCEEDED])
    return {job_id: w for job_id, w in warnings.items() if w}
