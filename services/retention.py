"""Retention: deleting a simulation, sweep or study with its arrays, and what uses the space.

A job is shared by every sweep and study whose scenario it computes (one job per scenario
hash), so deleting a sweep or study deletes the jobs (rows, results, arrays) that nothing else
holds; a running job is left as a plain simulation (its worker still writes its result).  A
job a diagnosis ran as a calibration run (listed in the diagnosis' ``state``) is kept as well:
the diagnosis reads its result.
"""

from __future__ import annotations

from typing import Any

from sqlalchemy import delete, func, select, text

from .artifacts import ArtifactStore
from .results import delete_arrays
from .store import (RUNNING, Diagnosis, Job, Measurement, Meta, Result, Store, Study, StudyJob, Sweep,
                    SweepPoint)


class InUse(RuntimeError):
    """The row is held by another (one line for the user, answered 409)."""


def _calibration_runs(s, job_ids: set[str]) -> dict[str, str]:
    """{job id: diagnosis id} for the jobs of ``job_ids`` a diagnosis ran as calibration runs."""
    held: dict[str, str] = {}
    for diagnosis_id, state in s.execute(select(Diagnosis.id, Diagnosis.state)):
        for run in (state or {}).get("calibration", []):
            if run.get("job_id") in job_ids:
                held.setdefault(run["job_id"], diagnosis_id)
    return held


def _delete_jobs(store: Store, artifacts: ArtifactStore, job_ids: set[str]) -> int:
    """Delete the jobs of ``job_ids`` that no sweep point, study or diagnosis holds and that
    are not running: arrays first (a row without arrays would answer nothing), then the rows."""
    if not job_ids:
        return 0
    with store.session() as s:
        held = set(s.scalars(select(SweepPoint.job_id).where(SweepPoint.job_id.in_(job_ids))))
        held |= set(s.scalars(select(StudyJob.job_id).where(StudyJob.job_id.in_(job_ids))))
        held |= set(s.scalars(select(Job.id).where(Job.id.in_(job_ids), Job.status == RUNNING)))
        held |= set(_calibration_runs(s, job_ids))
        free = sorted(job_ids - held)
        results = {r.job_id: r for r in s.execute(select(Result.job_id, Result.artifacts)
                                                  .where(Result.job_id.in_(free)))}
    for job_id, row in results.items():
        delete_arrays(artifacts, job_id, row)
    with store.session() as s:
        s.execute(delete(Result).where(Result.job_id.in_(free)))
        s.execute(delete(Job).where(Job.id.in_(free)))
    return len(free)


def delete_simulation(store: Store, artifacts: ArtifactStore, job_id: str) -> int | None:
    """Delete a job with its result and arrays (returns 1); None when there is none; InUse
    when a sweep, a study, a diagnosis (a calibration run) or a running worker holds it."""
    job = store.get_job(job_id)
    if job is None:
        return None
    with store.session() as s:
        sweep = s.scalar(select(SweepPoint.sweep_id).where(SweepPoint.job_id == job_id).limit(1))
        study = s.scalar(select(StudyJob.study_id).where(StudyJob.job_id == job_id).limit(1))
        diagnosis = _calibration_runs(s, {job_id}).get(job_id)
    if sweep is not None:
        raise InUse(f"simulation {job_id} is a point of sweep {sweep}; delete the sweep")
    if study is not None:
        raise InUse(f"simulation {job_id} belongs to study {study}; delete the study")
    if diagnosis is not None:
        raise InUse(f"simulation {job_id} is a calibration run of diagnosis {diagnosis}")
    if job.status == RUNNING:
        raise InUse(f"simulation {job_id} is running; delete it once it has finished")
    return _delete_jobs(store, artifacts, {job_id})


def _delete_sweeps(store: Store, artifacts: ArtifactStore, sweep_ids: list[str]) -> int:
    with store.session() as s:
        job_ids = set(s.scalars(select(SweepPoint.job_id).where(SweepPoint.sweep_id.in_(sweep_ids))))
        s.execute(delete(SweepPoint).where(SweepPoint.sweep_id.in_(sweep_ids)))
        s.execute(delete(Sweep).where(Sweep.id.in_(sweep_ids)))
    return _delete_jobs(store, artifacts, job_ids)


def delete_sweep(store: Store, artifacts: ArtifactStore, sweep_id: str) -> int | None:
    """Delete a sweep, its points and the jobs only it held; the number of jobs deleted, None
    when there is no such sweep; InUse when it is part of a study."""
    sweep = store.get_sweep(sweep_id)
    if sweep is None:
        return None
    if sweep.study_id is not None:
        raise InUse(f"sweep {sweep_id} is part of study {sweep.study_id}; delete the study")
    return _delete_sweeps(store, artifacts, [sweep_id])


def delete_study(store: Store, artifacts: ArtifactStore, study_id: str) -> int | None:
    """Delete a study, its sweeps and the jobs only it held; the number of jobs deleted, None
    when there is no such study; InUse when it is a diagnosis' library."""
    if store.get_study(study_id) is None:
        return None
    with store.session() as s:
        diagnosis = s.scalar(select(Diagnosis.id).where(Diagnosis.study_id == study_id).limit(1))
        if diagnosis is not None:
            raise InUse(f"study {study_id} is the library of diagnosis {diagnosis}")
        sweeps = list(s.scalars(select(Sweep.id).where(Sweep.study_id == study_id)))
        job_ids = set(s.scalars(select(StudyJob.job_id).where(StudyJob.study_id == study_id)))
        s.execute(delete(StudyJob).where(StudyJob.study_id == study_id))
    n = _delete_sweeps(store, artifacts, sweeps) if sweeps else 0
    n += _delete_jobs(store, artifacts, job_ids)
    with store.session() as s:
        s.execute(delete(Study).where(Study.id == study_id))
    return n


TABLES = (Job, Result, Sweep, SweepPoint, Study, StudyJob, Measurement, Diagnosis, Meta)


def _table_bytes(store: Store) -> dict[str, int | None]:
    """Bytes each table takes in the database (with its indexes and out-of-line values);
    None where the database cannot tell (an SQLite built without the dbstat table)."""
    names = [t.__tablename__ for t in TABLES]
    with store.session() as s:
        if store.engine.dialect.name == "postgresql":
            return {n: int(s.scalar(text("SELECT pg_total_relation_size(:t)"), {"t": n})) for n in names}
        try:
            rows = dict(s.execute(text("SELECT name, SUM(pgsize) FROM dbstat GROUP BY name")).all())
        except Exception:       # no dbstat in this SQLite build
            return dict.fromkeys(names)
        indexes = s.execute(text("SELECT name, tbl_name FROM sqlite_master WHERE type = 'index'")).all()
    out = {n: int(rows.get(n, 0)) for n in names}
    for index, table in indexes:
        if table in out:
            out[table] += int(rows.get(index, 0))
    return out


def store_stats(store: Store, artifacts: ArtifactStore) -> dict[str, Any]:
    """Rows and bytes per table, results and their array bytes per storage policy, and the
    artifact store's objects and bytes."""
    sizes = _table_bytes(store)
    with store.session() as s:
        rows = {t.__tablename__: int(s.scalar(select(func.count()).select_from(t)) or 0) for t in TABLES}
        manifests = s.execute(select(Result.artifacts, Result.size_bytes)).all()
    policies: dict[str, dict[str, int]] = {}
    for manifest, size in manifests:
        policy = "in database (before schema 3)" if manifest is None else manifest["storage"]["policy"]
        entry = policies.setdefault(policy, {"results": 0, "array_bytes": 0})
        entry["results"] += 1
        entry["array_bytes"] += int(size or 0)
    objects, artifact_bytes = artifacts.usage()
    return {"database": {"url": store.engine.url.render_as_string(hide_password=True),
                         "tables": {n: {"rows": rows[n], "bytes": sizes[n]} for n in rows},
                         "bytes": None if None in sizes.values() else sum(sizes.values())},
            "results_by_storage": policies,
            "artifacts": {"kind": artifacts.kind, "objects": objects, "bytes": artifact_bytes}}
