"""Supervision: ``serve`` starts its worker again when it dies
(backoff, a log line, the health route's ``workers.supervisor``), the restarted worker takes
its predecessor's jobs back at once, the counts never show more jobs running than the
concurrency, and the worker ends with ``serve`` however ``serve`` ends.  Real processes on
both deployments."""

from __future__ import annotations

import os
import signal
import time

import httpx
import pytest

from deployments import ApiServer, Deployment, pool_children, wait_until
from services.store import RUNNING, SUCCEEDED
from services.submission import submit_simulation
from sim_core.presets import build_scenario

def supervised_worker_pid(api: ApiServer) -> int:
    def pid():
        sup = httpx.get(f"{api.url}/api/v1/health", timeout=10).json()["workers"].get("supervisor") or {}
        return sup.get("running") and sup.get("pid")
    return wait_until(pid, 60, what="the supervised worker")


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.fixture
def deployment(service_env, monkeypatch):
    d = Deployment(service_env, monkeypatch)
    yield d
    d.close()


def test_a_killed_worker_is_restarted_and_its_jobs_run_again_at_once(deployment):
    api = ApiServer(deployment.senv, with_worker=True).wait_ready()
    try:
        first = supervised_worker_pid(api)
        children = wait_until(lambda: pool_children(first), 60, what="pool processes")
        scenario = build_scenario(preset="loose_rub", overrides={"simulation.duration": 6.0,
                                                                 "simulation.discard": 0.1,
                                                                 "simulation.sample_rate": 2000.0,
                                                                 "simulation.step": 1e-5})   # a few s
        job, _ = submit_simulation(deployment.store, scenario)
        wait_until(lambda: (j := deployment.job(job.id)).status == RUNNING and j.progress > 0.02, 120,
                   what="the job running")
        os.kill(first, signal.SIGKILL)
        t_kill = time.monotonic()
        # the pool processes die with their main process: no orphan keeps the job
        wait_until(lambda: not any(alive(c) for c in children), 10, what="the pool processes to die")
        wait_until(lambda: (j := deployment.job(job.id)).attempts == 2 and j.status == RUNNING and j,
                           60, interval=0.1, what="the job running again")
        recovered_s = time.monotonic() - t_kill
        print(f"\nrecovery after kill -9 of the worker main: {recovered_s:.1f} s ({deployment.senv.kind})")
        assert recovered_s < 30, recovered_s
        assert deployment.wait_final(job.id, 120).status == SUCCEEDED and deployment.n_results(job.id) == 1
        health = httpx.get(f"{api.url}/api/v1/health", timeout=10).json()["workers"]["supervisor"]
        assert health["restarts"] == 1 and health["last_exit_code"] == -signal.SIGKILL and health["pid"] != first
        assert "exited with code -9; starting it again" in api.log()
    finally:
        api.stop_checked()


def test_counts_never_show_more_running_than_the_concurrency(deployment):
    """Four jobs on a worker of one pool process killed while running one: at every look
    the store holds at most one running job."""
    api = ApiServer(deployment.senv, with_worker=True).wait_ready()
    try:
        first = supervised_worker_pid(api)
        jobs = [submit_simulation(deployment.store, build_scenario(preset="paper", overrides={
            "simulation.duration": 3.0, "simulation.discard": 0.1, "simulation.sample_rate": 2000.0,
            "operating.omega_L": 200.0 + i}))[0] for i in range(4)]
        wait_until(lambda: deployment.store.counts().get(RUNNING, 0) == 1, 120, what="one running")
        os.kill(first, signal.SIGKILL)
        end = time.monotonic() + 240
        most = 0
        while time.monotonic() < end:
            counts = deployment.store.counts()
            most = max(most, counts.get(RUNNING, 0))
            if counts.get(SUCCEEDED, 0) == 4:
                break
            time.sleep(0.1)
        assert most == 1 and all(deployment.n_results(j.id) == 1 for j in jobs), (most, counts)
    finally:
        api.stop_checked()


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL], ids=["TERM", "INT", "KILL"])
def test_the_worker_ends_with_serve_however_serve_ends(service_env, sig):
    api = ApiServer(service_env, with_worker=True).wait_ready()
    worker = supervised_worker_pid(api)
    children = wait_until(lambda: pool_children(worker), 60, what="pool processes")
    t0 = time.monotonic()
    os.kill(api.pid, sig)                   # the serve process alone, as systemd or docker stop does
    api.proc.wait(15)
    wait_until(lambda: not alive(worker) and not any(alive(c) for c in children), 15, interval=0.1,
               what="the worker to end with serve")
    took = time.monotonic() - t0
    api.stop()
    assert took < 10, took
    if sig != signal.SIGKILL:
        assert "stopping the worker" in api.log()
