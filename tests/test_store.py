"""The store on SQLite and on a fresh PostgreSQL database: claiming jobs, compressed arrays,
the schema version."""

from __future__ import annotations

import datetime as dt
import time

import numpy as np
import pytest
from services.store import (FAILED, MAX_ATTEMPTS, QUEUED, RUNNING, SCHEMA_VERSION, SUCCEEDED, Job, Meta, Result,
                             Store, new_id, now)
from deployments import create_postgres_database, drop_postgres_database
from sim_core.result import SimulationResult
from sqlalchemy import select, update


@pytest.fixture(params=["sqlite", "postgresql"])
def store(request, tmp_path):
    if request.param == "sqlite":
        url, name = f"sqlite:///{tmp_path / 'store.sqlite'}", None
    else:
        url, name = create_postgres_database()
    st = Store(url)
    st.create_schema()
    yield st
    st.engine.dispose()
    if name:
        drop_postgres_database(name)


def add_job(store: Store, status: str = QUEUED, **values) -> str:
    job_id = new_id()
    with store.session() as s:
        s.add(Job(id=job_id, scenario_hash=job_id, name="test", scenario={"name": "test"}, status=status,
                  queue="interactive", task_id=new_id(), **values))
    return job_id


def small_result() -> SimulationResult:
    t = np.arange(4000) / 4000.0
    channels = {"LP_turbine_disc.x": 1e-5 * np.sin(200.0 * t), "rub_L.contacts": np.zeros_like(t)}
    scenario = {"name": "test", "operating": {"omega_L": 200.0, "omega_H": 240.0},
                "simulation": {"sample_rate": 4000.0}}
    return SimulationResult(t=t, channels=channels, scenario=scenario, info={})


def test_claim_takes_a_queued_job_once(store):
    job_id = add_job(store)
    job = store.claim(job_id, "task-1", "w1", stale_after=60.0)
    assert job.status == RUNNING and job.attempts == 1 and job.worker == "w1" and job.task_id == "task-1"
    # another delivery while the first one's heartbeat is fresh: refused
    assert store.claim(job_id, "task-2", "w2", stale_after=60.0) is None
    # the same delivery again (Celery redelivered it to a new process): taken, counted
    assert store.claim(job_id, "task-1", "w3", stale_after=60.0).attempts == 2


def test_claim_takes_over_a_stale_job(store):
    job_id = add_job(store, RUNNING, heartbeat_at=now() - dt.timedelta(seconds=120), attempts=1)
    job = store.claim(job_id, "task-2", "w2", stale_after=60.0)
    assert job is not None and job.status == RUNNING
    assert job.task_id == "task-2" and job.attempts == 2 and job.worker == "w2"


def test_claim_refuses_finished_and_missing_jobs(store):
    for status in (SUCCEEDED, FAILED):
        assert store.claim(add_job(store, status), "task", "w", stale_after=60.0) is None
    assert store.claim("no-such-job", "task", "w", stale_after=60.0) is None


def test_a_job_whose_workers_keep_dying_is_failed_not_rerun(store):
    stale = now() - dt.timedelta(seconds=120)
    job_id = add_job(store, RUNNING, heartbeat_at=stale, attempts=MAX_ATTEMPTS)
    assert store.claim(job_id, "task-9", "w", stale_after=60.0) is None
    assert store.fail_exhausted(job_id, "task-9", stale_after=60.0)
    job = store.get_job(job_id)
    assert job.status == FAILED and f"worker lost {MAX_ATTEMPTS} times" in job.error
    # while such a job is running elsewhere with a fresh heartbeat it is left alone
    running = add_job(store, RUNNING, heartbeat_at=now(), attempts=MAX_ATTEMPTS)
    assert not store.fail_exhausted(running, "task-9", stale_after=60.0)
    assert store.get_job(running).status == RUNNING


def test_result_arrays_are_stored_compressed_and_read_back_exactly(store):
    job_id = add_job(store)
    store.claim(job_id, "task", "w", stale_after=60.0)
    result = small_result()
    npz = result.to_npz_bytes(compressed=False)
    assert store.finish(job_id, "task", npz, {"a": 1.0}, {"b": 2.0}, 0.5)
    assert not store.finish(job_id, "task", npz, {"a": 1.0}, {"b": 2.0}, 0.5)    # stored once
    with store.engine.connect() as conn:
        stored = bytes(conn.exec_driver_sql("SELECT npz FROM results").scalar_one())
    # the zeros and the exponent bytes compress; the ZIP signature is gone
    assert len(stored) < 0.8 * len(npz) and not stored.startswith(b"PK")
    row = store.get_result(job_id)
    assert row.npz == npz and row.size_bytes == len(npz)
    assert (row.fingerprint, row.summary) == ({"a": 1.0}, {"b": 2.0})
    back = SimulationResult.from_npz(row.npz)
    np.testing.assert_array_equal(back.channels["LP_turbine_disc.x"], result.channels["LP_turbine_disc.x"])
    job = store.get_job(job_id)
    assert job.status == SUCCEEDED and job.progress == 1.0 and job.duration_s == 0.5


def test_plain_npz_of_schema_version_1_is_read_and_the_version_moves_on(store):
    job_id = add_job(store, SUCCEEDED)
    npz = small_result().to_npz_bytes(compressed=False)
    # a row as schema version 1 wrote it: the plain file, no compression
    with store.engine.begin() as conn:
        conn.execute(Result.__table__.insert().values(job_id=job_id, npz=b"", fingerprint={}, summary={},
                                                      size_bytes=len(npz), created_at=now()))
        conn.exec_driver_sql("UPDATE results SET npz = %s" if store.engine.dialect.name == "postgresql"
                             else "UPDATE results SET npz = ?", (npz,))
    with store.session() as s:
        s.execute(update(Meta).where(Meta.key == "schema_version").values(value="1"))
    assert store.get_result(job_id).npz == npz
    store.create_schema()
    with store.session() as s:
        assert s.scalar(select(Meta.value).where(Meta.key == "schema_version")) == str(SCHEMA_VERSION)


def test_a_pooled_connection_the_database_dropped_is_replaced(monkeypatch):
    import psycopg
    from services import store as store_module
    from deployments import POSTGRES_ADMIN_DSN
    from sqlalchemy.exc import OperationalError

    monkeypatch.setattr(store_module, "PING_AFTER_IDLE_S", 0.2)
    url, name = create_postgres_database()
    st = Store(url)
    try:
        st.create_schema()
        job_id = add_job(st)

        def drop_the_pooled_connection() -> None:
            with st.engine.connect() as conn:
                pid = conn.exec_driver_sql("SELECT pg_backend_pid()").scalar_one()
            with psycopg.connect(POSTGRES_ADMIN_DSN, autocommit=True) as admin:
                admin.execute("SELECT pg_terminate_backend(%s)", (pid,))

        # idle for longer than PING_AFTER_IDLE_S: pinged, found dead, replaced
        drop_the_pooled_connection()
        time.sleep(0.3)
        assert st.get_job(job_id).status == QUEUED
        # used again within it: not pinged, so that use fails (tasks retry it, the API says
        # 503), and the pool has replaced the connection for the next one
        drop_the_pooled_connection()
        with pytest.raises(OperationalError):
            st.get_job(job_id)
        assert st.get_job(job_id).status == QUEUED
    finally:
        st.engine.dispose()
        drop_postgres_database(name)
