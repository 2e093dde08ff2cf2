"""Work bounded by design: the number of RK4 steps is a service limit
(``DUALROTOR_MAX_STEPS``, a 422 naming ``simulation.step``, CLI exit 2); the driver loop runs
in chunks of at most ``CHUNK_STEPS`` steps, so a running job writes its heartbeat by wall
time, the soft time limit stops it between chunks, and a live job is never run twice.
Real worker and API processes on both deployments."""

from __future__ import annotations

import datetime as dt
import math
import subprocess
import sys
import time

import httpx
import numpy as np
import pytest

from deployments import ROOT, ApiServer, Deployment, wait_until
from services.store import FAILED, RUNNING
from services.submission import submit_simulation
from sim_core import simulate as simulate_module
from sim_core.presets import build_scenario
from sim_core.simulate import planned_steps, prepare, run

TINY_STEP = {"simulation.step": 1e-9, "simulation.duration": 25, "simulation.discard": 0.1,
             "simulation.sample_rate": 1000}


@pytest.fixture
def deployment(service_env, monkeypatch):
    # the API re-queues a job 4 s without a heartbeat, looking every second: a live job
    # whose heartbeat stopped would be run twice within the test
    d = Deployment(service_env, monkeypatch, DUALROTOR_STALE_AFTER="4", DUALROTOR_PROGRESS_INTERVAL="0.5",
                   DUALROTOR_RECOVERY_INTERVAL="1", DUALROTOR_TASK_SOFT_TIME_LIMIT="8",
                   DUALROTOR_TASK_TIME_LIMIT="60")
    yield d
    d.close()


def test_chunks_of_a_few_steps_give_the_same_run(monkeypatch):
    """Chunks of 4 steps, shorter than a sample interval (chunks without a sample, the discard's
    end inside a chunk), give the one-call run's samples to rounding (each chunk restarts the
    time at t0 + k h instead of summing h), with progress after each chunk."""
    scenario = build_scenario(preset="loose_rub", overrides={"simulation.duration": 0.02, "simulation.discard": 0.005,
                                                              "simulation.sample_rate": 1000.0})
    prep = prepare(scenario)
    steps = planned_steps(0.02, 1000.0, prep.step)
    assert 1.0 / (1000.0 * prep.step) > 8
    whole = run(prep)
    shares = []
    monkeypatch.setattr(simulate_module, "CHUNK_STEPS", 4)
    pieces = run(prep, shares.append)
    assert len(shares) == math.ceil(steps / 4) and shares == sorted(shares) and shares[-1] == 1.0
    assert whole.t.size == pieces.t.size == 15
    for name, values in whole.channels.items():
        scale = max(np.abs(values).max(), 1e-12)
        np.testing.assert_allclose(pieces.channels[name], values, rtol=0, atol=1e-9 * scale, err_msg=name)


def test_too_many_steps_is_a_422_naming_the_step_and_cli_exit_2(service_env):
    api = ApiServer(service_env).wait_ready()
    try:
        r = httpx.post(f"{api.url}/api/v1/simulations", json={"preset": "paper", "overrides": TINY_STEP}, timeout=30)
        assert r.status_code == 422, r.text
        (error,) = r.json()["detail"]
        assert error["loc"][-1] == "simulation.step" and "DUALROTOR_MAX_STEPS" in error["msg"]
    finally:
        api.stop_checked()
    cli = subprocess.run([sys.executable, "-m", "dualrotor.cli", "simulate", "--quiet"]
                         + [f"--set={k}={v}" for k, v in TINY_STEP.items()],
                         cwd=ROOT, env=service_env.env(), capture_output=True, text=True, timeout=120)
    assert cli.returncode == 2 and "simulation.step" in cli.stderr and "Traceback" not in cli.stderr, cli.stderr


def test_a_long_run_beats_by_wall_time_runs_once_and_stops_at_the_soft_limit(deployment):
    """A run of well over 8 s (7.5e6 steps of 4e-6 s; 2.5e6 steps of 1e-5 s once ran to its end in
    under 8 s) on a worker with a soft limit of 8 s: while it runs its
    heartbeat is never older than a few progress intervals, the API's recovery (stale after
    4 s) does not take it over, and it fails with the limit's message well before the hard
    limit (60 s), after one attempt."""
    api = ApiServer(deployment.senv, **deployment.extra_env).wait_ready()
    deployment.worker("w")
    try:
        scenario = build_scenario(preset="loose_rub", overrides={"simulation.duration": 30.0,
                                                                 "simulation.discard": 0.1,
                                                                 "simulation.sample_rate": 2000.0,
                                                                 "simulation.step": 4e-6})
        job, _ = submit_simulation(deployment.store, scenario)
        wait_until(lambda: deployment.job(job.id).status == RUNNING, 60, what="running")
        t_claimed = time.monotonic()
        ages, shares = [], []
        while (j := deployment.job(job.id)).status == RUNNING and time.monotonic() - t_claimed < 30:
            now = dt.datetime.now(dt.timezone.utc).replace(tzinfo=None)
            ages.append((now - j.heartbeat_at.replace(tzinfo=None)).total_seconds())
            shares.append(j.progress)
            time.sleep(0.3)
        done = deployment.wait_final(job.id, timeout=30)
        elapsed = time.monotonic() - t_claimed
        assert done.status == FAILED and "soft time limit of 8.0 s" in done.error, done.error
        assert done.attempts == 1, "the live job was taken for a dead one and run again"
        assert elapsed < 20, f"stopped {elapsed:.1f} s after its claim; the soft limit is 8 s"
        # 0.5 s interval; a loaded 2-core machine may delay a beat by a second or two
        assert max(ages) < 3.0, ages
        assert shares[-1] > shares[0] and shares == sorted(shares)
    finally:
        api.stop_checked()
