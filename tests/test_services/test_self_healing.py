"""Self-healing queues: a job whose message the broker lost is sent
again from the store's record: while no job runs, after ``DUALROTOR_REQUEUE_AFTER`` (both
deployments), and at once when the broker's data was reset (the marker gone: a Redis key, a
row in the embedded broker's file); a lost worker's job is queued again within
``DUALROTOR_STALE_AFTER`` + ``DUALROTOR_RECOVERY_INTERVAL``; the claim keeps every job run
and stored once.  Real API, worker, Redis and PostgreSQL processes (a private redis-server
for the wipe)."""

from __future__ import annotations

import os
import sqlite3
import subprocess
import time

import httpx
import pytest
import redis

from deployments import ApiServer, Deployment, ServiceEnv, create_postgres_database, drop_postgres_database, \
    embedded_env, free_port, wait_until
from services import dispatch, embedded_broker
from services.store import RUNNING, SUCCEEDED
from services.submission import submit_simulation
from sqlalchemy.exc import OperationalError
from sim_core.presets import build_scenario

SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 2000.0}


def drop_queued_messages(senv: ServiceEnv) -> int:
    """Lose the broker's queued messages, as a broker that forgot them would."""
    if senv.kind == "embedded":
        conn = sqlite3.connect(senv.data_dir / "broker.sqlite")
        with conn:
            n = conn.execute("DELETE FROM kombu_message").rowcount
        conn.close()
        return n
    client = redis.Redis.from_url(senv.variables["REDIS_URL"])
    n = client.delete("interactive", "batch")
    client.close()
    return n


def test_a_job_whose_message_was_lost_runs_once_when_workers_are_idle(service_env, monkeypatch):
    d = Deployment(service_env, monkeypatch, DUALROTOR_REQUEUE_AFTER="3", DUALROTOR_RECOVERY_INTERVAL="1")
    api = ApiServer(service_env, **d.extra_env).wait_ready()
    try:
        r = httpx.post(f"{api.url}/api/v1/simulations", json={"preset": "paper", "overrides": SHORT}, timeout=30)
        job_id = r.json()["id"]
        assert drop_queued_messages(service_env) >= 1
        d.worker("w")
        t0 = time.monotonic()
        done = d.wait_final(job_id, timeout=90)
        assert done.status == SUCCEEDED and done.attempts == 1 and d.n_results(job_id) == 1
        assert "while none runs: sending them again" in api.log()
        print(f"\nlost message recovered in {time.monotonic() - t0:.1f} s ({service_env.kind})")
    finally:
        api.stop_checked()
        d.close()


class PrivateRedis:
    """A redis-server of the test's own (no persistence), to kill and start empty again."""

    def __init__(self, tmp):
        self.port, self.dir = free_port(), tmp
        self.proc = None
        self.start()

    def start(self) -> None:
        self.proc = subprocess.Popen(["redis-server", "--port", str(self.port), "--bind", "127.0.0.1",
                                      "--save", "", "--appendonly", "no", "--dir", str(self.dir)],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        client = redis.Redis(port=self.port)
        wait_until(lambda: _pings(client), 20, what="redis up")
        client.close()

    def kill(self) -> None:
        self.proc.kill()
        self.proc.wait(10)


def _pings(client) -> bool:
    try:
        return client.ping()
    except redis.ConnectionError:
        return False


@pytest.fixture
def wiped_broker_env(tmp_path):
    broker = PrivateRedis(tmp_path)
    url, name = create_postgres_database()
    yield ServiceEnv("redis+postgres", tmp_path / "data", {"REDIS_URL": f"redis://127.0.0.1:{broker.port}/0",
                                                           "DATABASE_URL": url}), broker
    broker.kill()
    drop_postgres_database(name)


def wipe_embedded_broker(senv: ServiceEnv):
    """Delete the embedded broker's file (and its journal) under the running processes."""
    for name in ("broker.sqlite", "broker.sqlite-journal"):
        try:
            os.remove(senv.data_dir / name)
        except FileNotFoundError:
            pass


def wiped_sweep_is_stored_once(senv: ServiceEnv, monkeypatch, wipe) -> float:
    """12 sweep points; ``wipe()`` while most are queued; the next recovery round sees the
    marker gone and sends them again; each point stored once.  The idle bound is an hour
    here, so only the marker can recover them.  Returns the seconds from the wipe to the
    last point."""
    d = Deployment(senv, monkeypatch, DUALROTOR_REQUEUE_AFTER="3600", DUALROTOR_RECOVERY_INTERVAL="2")
    api = ApiServer(senv, **d.extra_env).wait_ready()
    try:
        d.worker("w")
        r = httpx.post(f"{api.url}/api/v1/sweeps", json={
            "preset": "paper", "overrides": SHORT,
            "axes": [{"path": "operating.omega_L", "values": [200.0 + 5 * i for i in range(12)]}]}, timeout=30)
        sweep_id = r.json()["id"]

        def points():
            return httpx.get(f"{api.url}/api/v1/sweeps/{sweep_id}", timeout=30).json()["counts"]

        wait_until(lambda: points()[SUCCEEDED] >= 1, 120, what="the first point")
        assert points()[SUCCEEDED] < 12
        wipe()
        t0 = time.monotonic()
        wait_until(lambda: points()[SUCCEEDED] == 12, 180, what="every point after the wipe")
        took = time.monotonic() - t0
        job_ids = [p["job_id"] for p in httpx.get(f"{api.url}/api/v1/sweeps/{sweep_id}", timeout=30)
                   .json()["points"]]
        assert len(set(job_ids)) == 12 and all(d.n_results(j) == 1 for j in job_ids)
        assert "the broker's data was reset" in api.log()
        return took
    finally:
        api.stop_checked(forbidden=("internal error", "Traceback (most recent call last):\n  File \"/"))
        d.close()


def test_a_wiped_redis_strands_no_sweep_point(wiped_broker_env, monkeypatch):
    senv, broker = wiped_broker_env

    def wipe():
        broker.kill()
        broker.start()                         # empty: its queue and the marker are gone

    took = wiped_sweep_is_stored_once(senv, monkeypatch, wipe)
    print(f"\nwiped broker: 12 points done {took:.1f} s after Redis came back")


def test_a_deleted_embedded_broker_file_strands_no_sweep_point(tmp_path, monkeypatch):
    """The processes follow the new file (pooled connections would keep the unlinked one) and
    recovery finds the marker row gone."""
    senv = embedded_env(tmp_path)
    took = wiped_sweep_is_stored_once(senv, monkeypatch, lambda: wipe_embedded_broker(senv))
    print(f"\nwiped broker: 12 points done {took:.1f} s after the broker file was deleted")


def test_a_send_whose_queue_declaration_met_a_locked_broker_file_is_kept(tmp_path, monkeypatch):
    """kombu retries a failed queue declaration on a new connection and closes the channel the
    publish then goes on with (the CI failure of 2026-12-20: AttributeError in ``_open``); the
    message must still reach the broker file, once."""
    senv = embedded_env(tmp_path)
    d = Deployment(senv, monkeypatch)
    declare = embedded_broker.Channel._new_queue
    failures = []

    def locked_once(channel, queue, **kwargs):
        if not failures:
            failures.append(queue)
            raise OperationalError("INSERT INTO kombu_queue", {}, sqlite3.OperationalError("database is locked"))
        return declare(channel, queue, **kwargs)

    monkeypatch.setattr(embedded_broker.Channel, "_new_queue", locked_once)
    try:
        dispatch.send("simulate", "a-job-id", dispatch.INTERACTIVE)
        dispatch.send("simulate", "the-next-job-id", dispatch.INTERACTIVE)     # the same pooled producer
        conn = sqlite3.connect(senv.data_dir / "broker.sqlite")
        with conn:
            waiting = conn.execute("SELECT count(*) FROM kombu_message").fetchone()[0]
        conn.close()
        assert failures == [dispatch.INTERACTIVE] and waiting == 2
    finally:
        d.close()


def test_a_lost_worker_s_job_shows_running_only_briefly(service_env, monkeypatch):
    """Two workers nobody supervises, a long job on each; kill -9 of one: with the default
    settings its job is queued again within DUALROTOR_STALE_AFTER + DUALROTOR_RECOVERY_INTERVAL
    (5 s; the bound allows a second recovery round and 3 s for a loaded machine), so the
    counts show two jobs running beside one live process only that long; each stored once."""
    d = Deployment(service_env, monkeypatch)
    api = ApiServer(service_env).wait_ready()
    try:
        d.worker("a")
        d.worker("b")
        jobs = [submit_simulation(d.store, build_scenario(preset="loose_rub", overrides={
            **SHORT, "simulation.duration": 6.0, "simulation.step": 1e-5, "operating.omega_L": 200.0 + i}))[0]
            for i in range(2)]
        running = wait_until(lambda: all((j := d.job(job.id)).status == RUNNING and j.progress > 0.02
                                         for job in jobs) and [d.job(job.id) for job in jobs], 120,
                             what="both jobs running")
        lost = next(j for j in running if j.worker.startswith("a@"))
        d.workers[0].kill9()
        t0 = time.monotonic()
        # re-queued: a new delivery (task id), which the other worker may claim within the 0.1 s
        # poll once its own job is done, so the job can be running again before a look sees it queued
        wait_until(lambda: (j := d.job(lost.id)).status != RUNNING or j.task_id != lost.task_id, 60, interval=0.1,
                   what="the lost job re-queued")
        shown = time.monotonic() - t0
        print(f"\nlost worker ({service_env.kind}): its job showed running {shown:.1f} s after kill -9")
        assert shown < d.settings.stale_after + 2 * d.settings.recovery_interval + 3.0, shown
        done = [d.wait_final(job.id, 180) for job in jobs]
        assert all(j.status == SUCCEEDED and d.n_results(j.id) == 1 for j in done)
        again = next(j for j in done if j.id == lost.id)
        assert again.attempts == 2 and again.worker.startswith("b@")
    finally:
        api.stop_checked()
        d.close()
