"""The durable store: studies, sweeps, jobs and results (SQLAlchemy 2, SQLite or PostgreSQL).

The store, not the broker, is the record of every job: its scenario, hash, status, progress,
timings, worker and error.  Result arrays live here (an NPZ file, Blosc-compressed: see
:class:`~services.tables.CompressedNpz`) and never travel through Celery; tasks pass job ids.  A job is unique
per scenario hash (canonical scenario JSON plus code version), so the same scenario is
computed once however often it is asked for.

Job life: ``queued`` -> ``running`` -> ``succeeded`` | ``failed``.  A worker *claims* a job
with one conditional UPDATE; a running job whose heartbeat is older than ``stale_after`` (its
worker died) or whose message comes back with the same task id (Celery redelivered it) can
be claimed again, so kill -9 of a worker re-runs its job and nothing runs twice at once.
"""

from __future__ import annotations

import datetime as dt
import math
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from sqlalchemy import JSON, create_engine, event, func, insert, inspect, select, text, union, update
from sqlalchemy.engine import Engine
from sqlalchemy.exc import DisconnectionError, IntegrityError, OperationalError, ProgrammingError
from sqlalchemy.orm import Session, sessionmaker

# the rows and the status names are part of the store's interface: callers import them from here
from .tables import (FAILED, FINAL, MAX_ATTEMPTS, QUEUED, RUNNING, SCHEMA_VERSION, STATUSES, SUCCEEDED, Base,
                     Diagnosis, Job, Measurement, Meta, Result, Study, StudyJob, Sweep, SweepPoint, new_id, now)


class StoreError(RuntimeError):
    """The store cannot be used (one line for the user)."""


def _sqlite_pragmas(dbapi_connection, _record) -> None:
    # WAL lets the API read while a worker writes; the busy timeout waits out short locks
    cur = dbapi_connection.cursor()
    cur.execute("PRAGMA journal_mode=WAL")
    cur.execute("PRAGMA busy_timeout=30000")
    cur.execute("PRAGMA foreign_keys=ON")
    cur.close()


#: a pooled connection left unused for longer than this [s] is pinged before it is used again,
#: so that a database restarted meanwhile costs a reconnection, not an error
PING_AFTER_IDLE_S = 1.0


def _ping_when_idle(engine: Engine) -> None:
    """SQLAlchemy's ``pool_pre_ping``, but only for connections idle > PING_AFTER_IDLE_S.

    A task's claim and its result write follow the previous task's within milliseconds; a
    ping before each would add a round trip to each (the database's latency, not ours, is
    most of a task's overhead: bench/sweep.py).  A restart in the second between two uses
    fails that use, which the task retries (transient) and the API answers with 503.
    """

    @event.listens_for(engine, "connect")
    @event.listens_for(engine, "checkin")
    def _mark(dbapi_connection, record) -> None:
        record.info["last_used"] = time.monotonic()

    @event.listens_for(engine, "checkout")
    def _ping(dbapi_connection, record, proxy) -> None:
        if time.monotonic() - record.info.get("last_used", -math.inf) <= PING_AFTER_IDLE_S:
            return
        try:
            engine.dialect.do_ping(dbapi_connection)
        except Exception as exc:   # the pool replaces the connection and checks out again
            raise DisconnectionError(str(exc)) from exc


def engine_url(url: str) -> str:
    """PostgreSQL through psycopg 3 unless a driver is named: it sends the result arrays as
    binary parameters (psycopg2 escapes them into a text literal three times their size)."""
    for prefix in ("postgresql://", "postgres://"):
        if url.startswith(prefix):
            return "postgresql+psycopg://" + url[len(prefix):]
    return url


class Store:
    """Engine and sessions of one process (re-created after fork: see :func:`get_store`)."""

    def __init__(self, url: str):
        url = engine_url(url)
        self.url = url
        kwargs: dict[str, Any] = {}
        if url.startswith("sqlite"):
            kwargs["connect_args"] = {"timeout": 30, "check_same_thread": False}
        self.engine: Engine = create_engine(url, **kwargs)
        _ping_when_idle(self.engine)
        if url.startswith("sqlite"):
            event.listen(self.engine, "connect", _sqlite_pragmas)
        self.sessions = sessionmaker(self.engine, expire_on_commit=False)
        # a single statement is atomic on its own: without BEGIN and COMMIT it costs one
        # round trip to the database instead of three (every task claims and heartbeats)
        self.statement_sessions = sessionmaker(self.engine.execution_options(isolation_level="AUTOCOMMIT"),
                                               expire_on_commit=False)

    def create_schema(self) -> None:
        """Create missing tables and columns and record the schema version; refuse a newer schema."""
        try:
            Base.metadata.create_all(self.engine)
        except (IntegrityError, ProgrammingError, OperationalError):
            # several processes starting at once (API and workers) race to create the tables;
            # the loser finds them made
            Base.metadata.create_all(self.engine)
        self._add_missing_columns()
        with self.session() as s:
            if self.engine.dialect.name == "postgresql":
                # the arrays arrive compressed (CompressedNpz); PostgreSQL's pglz attempt on
                # them would cost ~40 ms per result for nothing
                for table in ("results", "measurements"):
                    s.execute(text(f"ALTER TABLE {table} ALTER COLUMN npz SET STORAGE EXTERNAL"))
            row = s.get(Meta, "schema_version")
            if row is None:
                s.add(Meta(key="schema_version", value=str(SCHEMA_VERSION)))
            elif int(row.value) > SCHEMA_VERSION:
                raise StoreError(f"the database holds schema version {row.value}, newer than this "
                                 f"dualrotor ({SCHEMA_VERSION}); upgrade dualrotor")
            elif int(row.value) < SCHEMA_VERSION:
                # 1 -> 2 changes nothing in place: older rows stay plain NPZ and are read as such;
                # 2 -> 3 added columns (above): older results keep their NPZ, read from the row
                row.value = str(SCHEMA_VERSION)

    #: columns added after a table was first created: (table, column), created NULL for old rows
    ADDED_COLUMNS = (("results", "artifacts"), ("jobs", "storage"), ("sweeps", "storage"))

    def _add_missing_columns(self) -> None:
        for _attempt in range(2):
            present = {(t, c["name"]) for t in {t for t, _ in self.ADDED_COLUMNS}
                       for c in inspect(self.engine).get_columns(t)}
            missing = [(t, c) for t, c in self.ADDED_COLUMNS if (t, c) not in present]
            try:
                with self.engine.begin() as conn:
                    for table, column in missing:
                        kind = JSON().compile(dialect=self.engine.dialect)
                        conn.execute(text(f"ALTER TABLE {table} ADD COLUMN {column} {kind}"))
                return
            except (OperationalError, ProgrammingError):
                continue        # another process starting at the same time added it first

    @contextmanager
    def session(self) -> Iterator[Session]:
        """A transaction: committed at the end of the block, rolled back on an exception."""
        with self.sessions() as s:
            with s.begin():
                yield s

    @contextmanager
    def statement(self) -> Iterator[Session]:
        """For one data-changing statement, which commits itself (autocommit)."""
        with self.statement_sessions() as s:
            yield s

    # ---------------------------------------------------------------- jobs
    def get_or_create_jobs(self, items: list[tuple[dict[str, Any], str]], queue: str,
                           storage: dict[str, Any] | None = None) -> list[tuple[Job, bool]]:
        """The job of each (scenario, hash), created ``queued`` where new, keeping its result
        under the ``storage`` policy (services.results; None = full); [(job, created)].

        One transaction for the lot (a sweep's points); a concurrent request that creates
        one of the jobs first makes this retry, finding it.
        """
        hashes = [h for _, h in items]
        for _attempt in range(3):
            try:
                with self.session() as s:
                    found = {j.scenario_hash: j for j in s.scalars(select(Job).where(Job.scenario_hash.in_(hashes)))}
                    out, new = [], {}
                    for scenario, h in items:
                        if h in found:
                            out.append((found[h], False))
                        elif h in new:
                            out.append((new[h], False))
                        else:
                            new[h] = Job(id=new_id(), scenario_hash=h, name=str(scenario.get("name", ""))[:200],
                                         scenario=scenario, status=QUEUED, queue=queue, task_id=new_id(),
                                         storage=storage)
                            out.append((new[h], True))
                    s.add_all(new.values())
                return out
            except IntegrityError:      # another request created one of them in between
                continue
        raise StoreError("could not create jobs: the scenario hashes keep colliding with concurrent requests")

    def get_or_create_job(self, scenario: dict[str, Any], scenario_hash: str, queue: str) -> tuple[Job, bool]:
        return self.get_or_create_jobs([(scenario, scenario_hash)], queue)[0]

    def get_job(self, job_id: str) -> Job | None:
        with self.session() as s:
            return s.get(Job, job_id)

    def requeue(self, job_id: str, queue: str | None = None) -> str:
        """Give a queued or stale job a fresh task id before it is sent again; returns the id."""
        task_id = new_id()
        values: dict[str, Any] = {"task_id": task_id, "status": QUEUED, "queued_at": now(), "sent_at": None}
        if queue is not None:
            values["queue"] = queue
        with self.statement() as s:
            s.execute(update(Job).where(Job.id == job_id, Job.status.in_((QUEUED, RUNNING))).values(**values))
        return task_id

    def mark_sent(self, job_ids: list[str]) -> None:
        with self.statement() as s:
            s.execute(update(Job).where(Job.id.in_(job_ids), Job.sent_at.is_(None)).values(sent_at=now()))

    def unsent_jobs(self, older_than: float) -> list[Job]:
        """Queued jobs whose message never reached the broker (it was down when they were made)."""
        before = now() - dt.timedelta(seconds=older_than)
        with self.session() as s:
            return list(s.scalars(select(Job).where(Job.status == QUEUED, Job.sent_at.is_(None),
                                                    Job.queued_at < before)))

    def queued_before(self, older_than: float) -> list[Job]:
        """Jobs queued (or last sent again) more than ``older_than`` seconds ago."""
        before = now() - dt.timedelta(seconds=older_than)
        with self.session() as s:
            return list(s.scalars(select(Job).where(Job.status == QUEUED, Job.queued_at < before)))

    @staticmethod
    def _claimable(task_id: str, stale_after: float):
        """Queued, or running for a delivery thought dead (stale heartbeat) or for this one."""
        stale = now() - dt.timedelta(seconds=stale_after)
        return (Job.status == QUEUED) | ((Job.status == RUNNING)
                                         & ((Job.heartbeat_at < stale) | (Job.task_id == task_id)))

    def claim(self, job_id: str, task_id: str, worker: str, stale_after: float) -> Job | None:
        """Mark the job running for this delivery, if nobody else is running it and it has
        attempts left; one round trip (UPDATE ... RETURNING), as every task starts with it."""
        t = now()
        with self.statement() as s:
            return s.scalars(
                update(Job)
                .where(Job.id == job_id, self._claimable(task_id, stale_after), Job.attempts < MAX_ATTEMPTS)
                .values(status=RUNNING, task_id=task_id, worker=worker, attempts=Job.attempts + 1,
                        started_at=t, heartbeat_at=t, progress=0.0, error=None)
                .returning(Job)
                .execution_options(synchronize_session=False)).one_or_none()

    def fail_exhausted(self, job_id: str, task_id: str, stale_after: float) -> bool:
        """Fail a job this delivery could have claimed but for its attempts (its workers kept
        dying while running it: a poison job); False when it is not such a job."""
        with self.statement() as s:
            res = s.execute(
                update(Job)
                .where(Job.id == job_id, self._claimable(task_id, stale_after), Job.attempts >= MAX_ATTEMPTS)
                .values(status=FAILED, finished_at=now(),
                        error=f"worker lost {MAX_ATTEMPTS} times while running this job; not retried"))
            return res.rowcount == 1

    def heartbeat(self, job_id: str, task_id: str, progress: float) -> bool:
        """Record progress; False when the job is no longer this delivery's."""
        with self.statement() as s:
            res = s.execute(update(Job).where(Job.id == job_id, Job.task_id == task_id, Job.status == RUNNING)
                            .values(progress=progress, heartbeat_at=now()))
            return res.rowcount == 1

    def fail(self, job_id: str, task_id: str | None, error: str) -> None:
        cond = [Job.id == job_id, Job.status.in_((QUEUED, RUNNING))]
        if task_id is not None:
            cond.append(Job.task_id == task_id)
        with self.statement() as s:
            s.execute(update(Job).where(*cond).values(status=FAILED, error=error[:20000], finished_at=now()))

    def finish(self, job_id: str, task_id: str, npz: bytes, fingerprint: dict[str, Any],
               summary: dict[str, Any], duration_s: float, artifacts: dict[str, Any] | None = None) -> bool:
        """Store the result once and mark the job succeeded; False if it was already stored.
        ``artifacts``: the manifest of its arrays in the artifact store (``npz`` then empty).

        Plain statements, no unit of work: this runs once per task.  On PostgreSQL the INSERT
        is a data-modifying CTE of the UPDATE: one atomic statement, one round trip instead of
        four (BEGIN, INSERT, UPDATE, COMMIT); SQLite runs the two in a transaction.
        """
        size = len(npz) + sum((artifacts or {}).get("bytes", {}).values())
        stored = insert(Result).values(job_id=job_id, npz=npz, fingerprint=fingerprint, summary=summary,
                                       size_bytes=size, artifacts=artifacts)
        succeeded = (update(Job).values(status=SUCCEEDED, progress=1.0, finished_at=now(), duration_s=duration_s,
                                        error=None)
                     .execution_options(synchronize_session=False))
        try:
            if self.engine.dialect.name == "postgresql":
                cte = stored.returning(Result.job_id).cte("stored")
                with self.statement() as s:
                    s.execute(succeeded.where(Job.id == select(cte.c.job_id).scalar_subquery()).add_cte(cte))
            else:
                with self.session() as s:
                    s.execute(stored)
                    s.execute(succeeded.where(Job.id == job_id))
            return True
        except IntegrityError:
            with self.statement() as s:
                s.execute(update(Job).where(Job.id == job_id, Job.status != SUCCEEDED)
                          .values(status=SUCCEEDED, progress=1.0, finished_at=now()))
            return False

    def stale_jobs(self, stale_after: float, include_running: bool = False) -> list[Job]:
        """Running jobs whose heartbeat stopped (or all running ones) and all queued jobs."""
        stale = now() - dt.timedelta(seconds=stale_after)
        running = (Job.status == RUNNING) if include_running else \
            ((Job.status == RUNNING) & ((Job.heartbeat_at < stale) | Job.heartbeat_at.is_(None)))
        with self.session() as s:
            return list(s.scalars(select(Job).where((Job.status == QUEUED) | running)))

    def stale_running(self, stale_after: float) -> list[Job]:
        stale = now() - dt.timedelta(seconds=stale_after)
        with self.session() as s:
            return list(s.scalars(select(Job).where(Job.status == RUNNING, Job.heartbeat_at < stale)))

    def running_on(self, node: str) -> list[Job]:
        """Running jobs claimed by pool processes of the worker named ``node``."""
        with self.session() as s:
            return list(s.scalars(select(Job).where(Job.status == RUNNING, Job.worker.startswith(f"{node}/",
                                                                                               autoescape=True))))

    def list_jobs(self, status: str | None = None, limit: int = 50, offset: int = 0) -> tuple[list[Job], int]:
        cond = [] if status is None else [Job.status == status]
        with self.session() as s:
            total = s.scalar(select(func.count()).select_from(Job).where(*cond)) or 0
            rows = s.scalars(select(Job).where(*cond).order_by(Job.created_at.desc(), Job.id)
                             .limit(limit).offset(offset))
            return list(rows), int(total)

    def get_result(self, job_id: str, with_arrays: bool = True) -> Result | None:
        with self.session() as s:
            if with_arrays:
                return s.get(Result, job_id)
            columns = [c for c in Result.__table__.columns if c.name != "npz"]
            row = s.execute(select(*columns).where(Result.job_id == job_id)).first()
            return None if row is None else Result(npz=b"", **row._asdict())

    def set_job_storage(self, job_id: str, storage: dict[str, Any]) -> None:
        with self.statement() as s:
            s.execute(update(Job).where(Job.id == job_id).values(storage=storage))

    def set_result_arrays(self, job_id: str, artifacts: dict[str, Any]) -> None:
        """Record recomputed arrays of a stored result (their manifest)."""
        with self.statement() as s:
            s.execute(update(Result).where(Result.job_id == job_id)
                      .values(artifacts=artifacts, npz=b"", size_bytes=sum(artifacts["bytes"].values())))

    def fingerprints(self, job_ids: list[str]) -> dict[str, dict[str, Any]]:
        with self.session() as s:
            rows = s.execute(select(Result.job_id, Result.fingerprint).where(Result.job_id.in_(job_ids)))
            return {r.job_id: r.fingerprint for r in rows}

    def result_warnings(self, job_ids: list[str]) -> dict[str, list[dict[str, Any]]]:
        """The validity warnings of each result (none for one stored before they were checked)."""
        return {job_id: summary.get("warnings", []) for job_id, summary in self.summaries(job_ids).items()}

    def summaries(self, job_ids: list[str]) -> dict[str, dict[str, Any]]:
        """The summary of each result (SimulationResult.summary: warnings, ensemble fingerprint, ...)."""
        with self.session() as s:
            rows = s.execute(select(Result.job_id, Result.summary).where(Result.job_id.in_(job_ids)))
            return {r.job_id: r.summary or {} for r in rows}

    # ---------------------------------------------------------------- sweeps and studies
    def add_sweep(self, name: str, base: dict[str, Any], axes: list[dict[str, Any]], queue: str,
                  study_id: str | None = None, study_index: int | None = None,
                  storage: dict[str, Any] | None = None) -> Sweep:
        n = 1
        for axis in axes:
            n *= len(axis["values"])
        with self.session() as s:
            sweep = Sweep(id=new_id(), name=name[:200], base=base, axes=axes, n_points=n, queue=queue,
                          study_id=study_id, study_index=study_index, storage=storage)
            s.add(sweep)
        return sweep

    def get_sweep(self, sweep_id: str) -> Sweep | None:
        with self.session() as s:
            return s.get(Sweep, sweep_id)

    def add_sweep_points(self, sweep_id: str, points: list[tuple[int, list[Any], str]]) -> None:
        """Record (index, axis values, job id) points not yet recorded, and mark the sweep expanded."""
        with self.session() as s:
            known = set(s.scalars(select(SweepPoint.index).where(SweepPoint.sweep_id == sweep_id)))
            s.add_all(SweepPoint(sweep_id=sweep_id, index=i, values=v, job_id=j)
                      for i, v, j in points if i not in known)
            s.execute(update(Sweep).where(Sweep.id == sweep_id).values(expanded=True))

    def sweep_points(self, sweep_id: str) -> list[tuple[SweepPoint, Job]]:
        with self.session() as s:
            rows = s.execute(select(SweepPoint, Job).join(Job, Job.id == SweepPoint.job_id)
                             .where(SweepPoint.sweep_id == sweep_id).order_by(SweepPoint.index))
            return [(p, j) for p, j in rows]

    def set_error(self, model: type[Sweep] | type[Study], row_id: str, error: str) -> None:
        with self.session() as s:
            s.execute(update(model).where(model.id == row_id).values(error=error[:20000], expanded=True))

    def require(self, model: type[Any], row_id: str) -> Any:
        """The row of ``model`` with this id; LookupError (a stale task message) if there is none."""
        with self.session() as s:
            row = s.get(model, row_id)
        if row is None:
            raise LookupError(f"no {model.__name__.lower()} {row_id}")
        return row

    def unexpanded(self, model: type[Sweep] | type[Study]) -> list[Any]:
        with self.session() as s:
            return list(s.scalars(select(model).where(model.expanded.is_(False))))

    def list_sweeps(self, limit: int = 50, offset: int = 0, study_id: str | None = None) -> tuple[list[Sweep], int]:
        cond = [] if study_id is None else [Sweep.study_id == study_id]
        with self.session() as s:
            total = s.scalar(select(func.count()).select_from(Sweep).where(*cond)) or 0
            rows = s.scalars(select(Sweep).where(*cond).order_by(Sweep.created_at.desc(), Sweep.id)
                             .limit(limit).offset(offset))
            return list(rows), int(total)

    def add_study(self, name: str, spec: dict[str, Any], n_items: int) -> Study:
        with self.session() as s:
            study = Study(id=new_id(), name=name[:200], spec=spec, n_items=n_items)
            s.add(study)
        return study

    def get_study(self, study_id: str) -> Study | None:
        with self.session() as s:
            return s.get(Study, study_id)

    def add_study_jobs(self, study_id: str, items: list[tuple[int, str]]) -> None:
        with self.session() as s:
            known = set(s.scalars(select(StudyJob.index).where(StudyJob.study_id == study_id)))
            s.add_all(StudyJob(study_id=study_id, index=i, job_id=j) for i, j in items if i not in known)

    def mark_study_expanded(self, study_id: str) -> None:
        with self.session() as s:
            s.execute(update(Study).where(Study.id == study_id).values(expanded=True))

    def study_jobs(self, study_id: str) -> list[Job]:
        """Every job of a study: its simulations and its sweeps' points (a job once)."""
        with self.session() as s:
            direct = select(StudyJob.job_id).where(StudyJob.study_id == study_id)
            swept = (select(SweepPoint.job_id).join(Sweep, Sweep.id == SweepPoint.sweep_id)
                     .where(Sweep.study_id == study_id))
            return list(s.scalars(select(Job).where(Job.id.in_(direct.union(swept)))))

    def list_studies(self, limit: int = 50, offset: int = 0) -> tuple[list[Study], int]:
        with self.session() as s:
            total = s.scalar(select(func.count()).select_from(Study)) or 0
            rows = s.scalars(select(Study).order_by(Study.created_at.desc(), Study.id).limit(limit).offset(offset))
            return list(rows), int(total)

    def sweep_status_counts(self) -> dict[str, dict[str, int]]:
        """Job counts by status of every expanded sweep's points, in one query."""
        query = (select(SweepPoint.sweep_id, Job.status, func.count()).join(Job, Job.id == SweepPoint.job_id)
                 .group_by(SweepPoint.sweep_id, Job.status))
        with self.session() as s:
            return _nest(s.execute(query))

    def study_status_counts(self) -> dict[str, dict[str, int]]:
        """Job counts by status of every study (its simulations and sweep points, a job once),
        in one query."""
        direct = select(StudyJob.study_id.label("study_id"), StudyJob.job_id.label("job_id"))
        swept = (select(Sweep.study_id.label("study_id"), SweepPoint.job_id.label("job_id"))
                 .join(Sweep, Sweep.id == SweepPoint.sweep_id).where(Sweep.study_id.is_not(None)))
        members = union(direct, swept).subquery()
        query = (select(members.c.study_id, Job.status, func.count()).join(Job, Job.id == members.c.job_id)
                 .group_by(members.c.study_id, Job.status))
        with self.session() as s:
            return _nest(s.execute(query))

    # ---------------------------------------------------------------- measurements and diagnoses
    def add_measurement(self, name: str, npz: bytes, fingerprint: dict[str, Any], omega_L: float, omega_H: float,
                        sample_rate: float, n_samples: int, channels: list[str],
                        source: dict[str, Any]) -> Measurement:
        with self.session() as s:
            row = Measurement(id=new_id(), name=name, npz=npz, fingerprint=fingerprint, omega_L=omega_L,
                              omega_H=omega_H, sample_rate=sample_rate, n_samples=n_samples, channels=channels,
                              source=source, size_bytes=len(npz), created_at=now())
            s.add(row)
        return row

    def get_measurement(self, measurement_id: str, with_arrays: bool = True) -> Measurement | None:
        with self.session() as s:
            if with_arrays:
                return s.get(Measurement, measurement_id)
            columns = [c for c in Measurement.__table__.columns if c.name != "npz"]
            row = s.execute(select(*columns).where(Measurement.id == measurement_id)).first()
            return None if row is None else Measurement(npz=b"", **row._asdict())

    def list_measurements(self, limit: int = 50, offset: int = 0) -> tuple[list[Measurement], int]:
        """Measurements, newest first, without their arrays."""
        columns = [c for c in Measurement.__table__.columns if c.name != "npz"]
        with self.session() as s:
            total = s.scalar(select(func.count()).select_from(Measurement)) or 0
            rows = s.execute(select(*columns).order_by(Measurement.created_at.desc(), Measurement.id)
                             .limit(limit).offset(offset))
            return [Measurement(npz=b"", **r._asdict()) for r in rows], int(total)

    def add_diagnosis(self, measurement_id: str, spec: dict[str, Any], state: dict[str, Any]) -> Diagnosis:
        with self.session() as s:
            row = Diagnosis(id=new_id(), measurement_id=measurement_id, spec=spec, state=state, version=0,
                            created_at=now(), updated_at=now())
            s.add(row)
        return row

    def get_diagnosis(self, diagnosis_id: str) -> Diagnosis | None:
        with self.session() as s:
            return s.get(Diagnosis, diagnosis_id)

    def update_diagnosis(self, diagnosis_id: str, version: int, **values: Any) -> bool:
        """Set ``values`` if the row is still at ``version`` (then one version later); False if
        another delivery changed it first."""
        with self.session() as s:
            res = s.execute(update(Diagnosis).where(Diagnosis.id == diagnosis_id, Diagnosis.version == version)
                            .values(version=version + 1, updated_at=now(), **values))
            return res.rowcount == 1

    def diagnoses_of_job(self, job_id: str) -> list[Diagnosis]:
        """The diagnoses whose library study holds this job."""
        with self.session() as s:
            return list(s.scalars(select(Diagnosis).join(StudyJob, StudyJob.study_id == Diagnosis.study_id)
                                  .where(StudyJob.job_id == job_id)))

    def diagnoses_not_updated_since(self, cutoff: dt.datetime) -> list[Diagnosis]:
        with self.session() as s:
            return list(s.scalars(select(Diagnosis).where(Diagnosis.updated_at < cutoff)))

    def list_diagnoses(self, limit: int = 50, offset: int = 0,
                       measurement_id: str | None = None) -> tuple[list[Diagnosis], int]:
        cond = [] if measurement_id is None else [Diagnosis.measurement_id == measurement_id]
        with self.session() as s:
            total = s.scalar(select(func.count()).select_from(Diagnosis).where(*cond)) or 0
            rows = s.scalars(select(Diagnosis).where(*cond).order_by(Diagnosis.created_at.desc(), Diagnosis.id)
                             .limit(limit).offset(offset))
            return list(rows), int(total)

    def study_job_map(self, study_id: str) -> dict[int, Job]:
        """Item index -> job of a study's simulation items (as expanded so far)."""
        with self.session() as s:
            rows = s.execute(select(StudyJob.index, Job).join(Job, Job.id == StudyJob.job_id)
                             .where(StudyJob.study_id == study_id))
            return {int(i): j for i, j in rows}

    def counts(self) -> dict[str, int]:
        with self.session() as s:
            rows = s.execute(select(Job.status, func.count()).group_by(Job.status))
            return {status: int(n) for status, n in rows}


def _nest(rows) -> dict[str, dict[str, int]]:
    """(owner id, status, count) rows as owner id -> counts of every status."""
    out: dict[str, dict[str, int]] = {}
    for owner, status, n in rows:
        out.setdefault(owner, dict.fromkeys(STATUSES, 0))[status] = int(n)
    return out


def status_counts(jobs: list[Job]) -> dict[str, int]:
    out = dict.fromkeys(STATUSES, 0)
    for j in jobs:
        out[j.status] += 1
    return out


_stores: dict[tuple[int, str], Store] = {}


def get_store(url: str | None = None) -> Store:
    """This process's store for ``url`` (default: the settings' store URL).

    Keyed by process id: a forked worker child opens its own connections instead of
    sharing the parent's sockets.
    """
    if url is None:
        from .settings import get_settings

        settings = get_settings()
        url = settings.store_url
        if url.startswith("sqlite:///"):
            os.makedirs(settings.data_dir, exist_ok=True)
    key = (os.getpid(), url)
    store = _stores.get(key)
    if store is None:
        store = _stores[key] = Store(url)
    return store
