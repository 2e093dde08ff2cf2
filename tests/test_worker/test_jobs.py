"""The job system with real worker processes: Celery on the embedded SQLite broker and on the
machine's Redis, the store on SQLite and on a fresh PostgreSQL database.

Submissions go through ``services.submission`` in this process (the same code the API calls), with
the Celery app and the store of the deployment under test; the work happens in separate
``celery worker`` processes.
"""

from __future__ import annotations

import datetime as dt
import os
import signal
import socket
import threading
import time

import pytest
from services.store import FAILED, RUNNING, SUCCEEDED
from deployments import Deployment, wait_until
from sim_core.presets import build_scenario
from services import dispatch
from services.aggregate import impact, study_state, sweep_state
from services.recovery import recover
from services.artifacts import get_artifacts
from services.results import read_result
from services.submission import submit_simulation, submit_study, submit_sweep

SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 4000.0}


def short(preset: str = "paper", **overrides):
    return build_scenario(preset=preset, overrides={**SHORT, **overrides})


def long_running(**overrides):
    """A job of a few wall seconds here: long enough to be caught while running (a step of
    1e-5 s, a third of the default, since the integrator became ~3x faster)."""
    return short("loose_rub", **{"simulation.duration": 6.0, "simulation.sample_rate": 2000.0,
                                 "simulation.step": 1e-5, **overrides})


@pytest.fixture
def deployment(service_env, monkeypatch):
    d = Deployment(service_env, monkeypatch)
    yield d
    d.close()


@pytest.fixture
def redis_deployment(redis_postgres, monkeypatch):
    # short limits so a lost task comes back within the test: Redis redelivers after 26 s; the
    # soft limit now stops a run, and a 4-6 s job took over 14 s on the loaded 2-core machine
    d = Deployment(redis_postgres, monkeypatch, DUALROTOR_TASK_TIME_LIMIT="25", DUALROTOR_TASK_SOFT_TIME_LIMIT="24",
                   DUALROTOR_VISIBILITY_TIMEOUT="26")
    yield d
    d.close()


def test_simulation_is_computed_stored_and_deduplicated(deployment):
    deployment.worker("w1")
    scenario = short()
    job, created = submit_simulation(deployment.store, scenario)
    assert created and job.status == "queued"
    done = deployment.wait_final(job.id)
    assert done.status == SUCCEEDED, done.error
    assert done.progress == 1.0 and done.attempts == 1 and done.worker.startswith("w1@")
    assert done.started_at >= done.created_at and done.finished_at >= done.started_at
    assert done.duration_s > 0
    row = deployment.store.get_result(job.id, with_arrays=False)
    # the arrays are objects of the artifact store (a folder in the data dir), not in the row
    artifacts = get_artifacts(deployment.settings.artifacts_location)
    assert row.artifacts["storage"] == {"policy": "full"} and deployment.store.get_result(job.id).npz == b""
    assert artifacts.usage()[1] == row.size_bytes > 0
    result = read_result(deployment.store, artifacts, done, row)
    assert result.t.size == round((0.3 - 0.1) * 4000)
    assert result.scenario == scenario.model_dump(mode="json")        # reproducible from the store
    assert row.fingerprint["omega_L"] == scenario.operating.omega_L
    assert row.summary["channels"]["LP_turbine_disc.x"]["unit"] == "m"
    # the same scenario again: the stored job, no new computation
    again, created = submit_simulation(deployment.store, short())
    assert not created and again.id == job.id
    time.sleep(1.0)
    assert deployment.job(job.id).attempts == 1 and deployment.n_results(job.id) == 1
    # a different scenario is a different job
    other, created = submit_simulation(deployment.store, short(**{"operating.omega_L": 201.0}))
    assert created and other.id != job.id


def test_progress_reaches_the_store_at_least_every_two_seconds(deployment):
    deployment.worker("w1")
    job, _ = submit_simulation(deployment.store, long_running())
    seen: list[tuple[float, float, dt.datetime]] = []

    def watch():
        j = deployment.job(job.id)
        if j.status == RUNNING and (not seen or seen[-1][1] != j.progress):
            seen.append((time.monotonic(), j.progress, j.heartbeat_at))
        return j.status in (SUCCEEDED, FAILED)

    wait_until(watch, 120, interval=0.1, what="job to finish")
    assert deployment.job(job.id).status == SUCCEEDED
    progresses = [p for _, p, _ in seen]
    # 1.0 may show while the result is written (the simulation is done, the job not yet stored)
    assert len(seen) >= 3 and progresses == sorted(progresses) and progresses[-1] <= 1.0
    assert sum(0.0 < p < 1.0 for p in progresses) >= 2, progresses
    beats = [b for _, _, b in seen]
    gaps = [(b - a).total_seconds() for a, b in zip(beats, beats[1:])]
    assert max(gaps) <= 2.0, gaps


def test_sweep_fans_out_over_workers_and_aggregates_while_running(deployment):
    deployment.worker("a", concurrency=1)
    deployment.worker("b", concurrency=1)
    base = short("rub", **{"simulation.duration": 0.6})
    speeds = [150.0, 175.0, 200.0, 225.0, 250.0, 275.0]
    sweep = submit_sweep(deployment.store, "speed sweep", base, [{"path": "operating.omega_L", "values": speeds}])
    partial = []

    def watch():
        s = deployment.store.get_sweep(sweep.id)
        state = sweep_state(deployment.store, s)
        agg = impact(deployment.store, s)
        if 0 < agg["n_finished"] < len(speeds):
            partial.append(agg)
        return state["status"] in (SUCCEEDED, FAILED) and state

    state = wait_until(watch, 180, interval=0.1, what="sweep to finish")
    assert state["status"] == SUCCEEDED and state["progress"] == 1.0
    assert [p["values"] for p in state["points"]] == [[v] for v in speeds]
    assert partial, "the aggregate was never seen with some points finished and some not"
    assert len(partial[0]["peak_force_N"]["L"]) == partial[0]["n_finished"]
    workers = {deployment.job(p["job_id"]).worker.split("@")[0] for p in state["points"]}
    assert workers == {"a", "b"}
    final = impact(deployment.store, deployment.store.get_sweep(sweep.id))
    assert final["n_finished"] == len(speeds)
    assert all(c in ("none", "partial", "full_annular") for c in final["rub_class"]["L"])
    scen = [deployment.job(p["job_id"]).scenario["operating"]["omega_L"] for p in state["points"]]
    assert scen == speeds


def test_interactive_job_overtakes_a_queued_study(deployment):
    deployment.worker("w1", concurrency=1)
    items = [{"kind": "simulation", "scenario": short(**{"operating.omega_L": 150.0 + k}).model_dump(mode="json")}
             for k in range(16)]
    study = submit_study(deployment.store, "overnight", items)
    wait_until(lambda: deployment.store.get_study(study.id).expanded, 60, what="study expansion")
    wait_until(lambda: study_state(deployment.store, deployment.store.get_study(study.id))["counts"][SUCCEEDED] >= 1,
               60, what="the study to start")
    t_submit = time.monotonic()
    job, _ = submit_simulation(deployment.store, short(**{"operating.omega_L": 123.0}))
    done = deployment.wait_final(job.id)
    waited = time.monotonic() - t_submit
    state = study_state(deployment.store, deployment.store.get_study(study.id))
    assert done.status == SUCCEEDED
    # it ran while most of the study was still queued, and started within seconds
    assert state["counts"]["queued"] >= 8, state["counts"]
    assert waited < 10.0, waited
    assert deployment.job(job.id).queue == "interactive"


def test_failed_validation_and_divergence_are_not_retried(deployment):
    deployment.worker("w1")
    diverging, _ = submit_simulation(deployment.store, short(**{"simulation.step": 2.5e-4,
                                                                "simulation.sample_rate": 4000.0}))
    # a scenario that no longer validates (stored by an older version, say)
    bad = short().model_dump(mode="json")
    bad["simulation"]["discard"] = 5.0
    invalid, _ = deployment.store.get_or_create_job(bad, "not-a-real-hash-" + os.urandom(4).hex(), "interactive")
    dispatch.sending_app().send_task("dualrotor.simulate", args=(invalid.id,), task_id=invalid.task_id,
                             queue="interactive")
    d = deployment.wait_final(diverging.id)
    v = deployment.wait_final(invalid.id)
    assert d.status == FAILED and "diverged at t =" in d.error, d.error
    assert v.status == FAILED and "simulation.discard" in v.error, v.error
    time.sleep(1.5)
    assert deployment.job(diverging.id).attempts == 1 and deployment.job(invalid.id).attempts == 1


def test_kill_9_worker_mid_simulation_redelivers_to_another_worker(redis_deployment):
    d = redis_deployment
    a = d.worker("a")
    job, _ = submit_simulation(d.store, long_running())
    wait_until(lambda: (j := d.job(job.id)).status == RUNNING and j.progress > 0.05, 60,
               what="the job to be running")
    a.kill9()
    assert d.job(job.id).status == RUNNING            # nobody knows yet
    d.worker("b")
    done = d.wait_final(job.id, timeout=120)
    assert done.status == SUCCEEDED, done.error
    assert done.worker.startswith("b@") and done.attempts == 2
    assert d.n_results(job.id) == 1


def test_killed_pool_process_is_requeued_at_once(redis_deployment):
    d = redis_deployment
    w = d.worker("a")
    job, _ = submit_simulation(d.store, long_running())
    running = wait_until(lambda: (j := d.job(job.id)).status == RUNNING and j.progress > 0.05 and j, 60,
                         what="the job to be running")
    child_pid = int(running.worker.rsplit("pid ", 1)[1])
    assert child_pid != w.pid
    os.kill(child_pid, signal.SIGKILL)
    done = d.wait_final(job.id, timeout=60)
    assert done.status == SUCCEEDED and done.attempts == 2 and d.n_results(job.id) == 1
    assert int(done.worker.rsplit("pid ", 1)[1]) != child_pid


def test_embedded_broker_job_of_a_killed_worker_is_recovered_from_the_store(tmp_path, monkeypatch):
    from deployments import embedded_env

    d = Deployment(embedded_env(tmp_path), monkeypatch, DUALROTOR_STALE_AFTER="2", DUALROTOR_PROGRESS_INTERVAL="0.5")
    try:
        a = d.worker("a")
        job, _ = submit_simulation(d.store, long_running())
        wait_until(lambda: (j := d.job(job.id)).status == RUNNING and j.progress > 0.05, 60, what="running")
        a.kill9()
        d.worker("b")
        time.sleep(2.5)                                   # heartbeat now stale
        assert recover(d.store, d.settings) == 1
        done = d.wait_final(job.id, timeout=60)
        assert done.status == SUCCEEDED and done.worker.startswith("b@") and d.n_results(job.id) == 1
    finally:
        d.close()


class RefusingProxy:
    """A TCP proxy to PostgreSQL that drops every connection until ``open()``: a real
    transient database outage for the worker, while the test itself talks to the database."""

    def __init__(self, target: tuple[str, int]):
        self.target = target
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.refusing = True
        self.refused = 0
        threading.Thread(target=self._serve, daemon=True).start()

    def open(self) -> None:
        self.refusing = False

    def _serve(self) -> None:
        while True:
            try:
                client, _ = self.sock.accept()
            except OSError:
                return
            if self.refusing:
                self.refused += 1
                client.close()
                continue
            upstream = socket.create_connection(self.target)
            for src, dst in ((client, upstream), (upstream, client)):
                threading.Thread(target=self._pipe, args=(src, dst), daemon=True).start()

    @staticmethod
    def _pipe(src: socket.socket, dst: socket.socket) -> None:
        try:
            while data := src.recv(65536):
                dst.sendall(data)
        except OSError:
            pass
        finally:
            for s in (src, dst):
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass

    def close(self) -> None:
        self.sock.close()


def test_transient_database_outage_is_retried_with_backoff(redis_deployment):
    d = redis_deployment
    proxy = RefusingProxy(("127.0.0.1", 5432))
    try:
        url = d.settings.store_url.replace("127.0.0.1:5432", f"127.0.0.1:{proxy.port}")
        w = d.worker("a", DATABASE_URL=url)
        job, _ = submit_simulation(d.store, short())
        wait_until(lambda: "Retry in" in w.log(), 60, what="a retry to be scheduled")
        assert d.job(job.id).status == "queued"
        proxy.open()
        done = d.wait_final(job.id, timeout=120)
        assert done.status == SUCCEEDED and done.attempts == 1 and d.n_results(job.id) == 1
        assert proxy.refused >= 1
    finally:
        proxy.close()


def test_job_whose_message_never_reached_the_broker_is_sent_by_recovery(redis_deployment, monkeypatch):
    d = redis_deployment
    d.worker("a")
    live_app = dispatch.sending_app()
    dead = dispatch.make_app(d.settings.model_copy(update={"redis_url": "redis://127.0.0.1:1/0"}))
    dead.conf.broker_connection_max_retries = 0
    dead.conf.task_publish_retry = False
    monkeypatch.setattr(dispatch, "_sending_app", dead)
    with pytest.raises(Exception):
        submit_simulation(d.store, short(**{"operating.omega_L": 177.0}))
    job = d.store.get_job(d.store.unsent_jobs(0.0)[0].id)
    assert job.status == "queued" and job.sent_at is None
    monkeypatch.setattr(dispatch, "_sending_app", live_app)
    wait_until(lambda: job.id in {j.id for j in d.store.unsent_jobs(5.0)}, 10, what="the grace period")
    assert recover(d.store, d.settings) == 1
    done = d.wait_final(job.id)
    assert done.status == SUCCEEDED and d.n_results(job.id) == 1
    assert d.job(job.id).sent_at is not None
