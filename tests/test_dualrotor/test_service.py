"""``dualrotor serve``: the embedded default end to end, clean Ctrl-C, one-line start-up
errors, and jobs accounted for across a stop and a restart."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys

import httpx
import pytest

from services.store import QUEUED, RUNNING, SUCCEEDED
from deployments import ROOT, ApiServer, Deployment, embedded_env, free_port, wait_until
from sim_core.presets import build_scenario
from services.submission import submit_simulation

SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 4000.0}


def worker_pids(serve_pid: int) -> list[int]:
    """Processes of the Celery worker that ``serve`` (pid) started (named after it)."""
    out = subprocess.run(["pgrep", "-f", f"dualrotor-{serve_pid}@"], capture_output=True, text=True)
    return [int(p) for p in out.stdout.split()]


def serve_cli(env: dict[str, str], *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dualrotor.cli", "serve", *args], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_serve_embedded_runs_a_job_and_stops_cleanly_on_ctrl_c(tmp_path, monkeypatch):
    senv = embedded_env(tmp_path)
    api = ApiServer(senv, with_worker=True).wait_ready()
    try:
        banner = wait_until(lambda: "API docs:" in api.log() and api.log(), 10, what="the banner")
        assert f"dashboard: {api.url}/" in banner.replace("localhost", "127.0.0.1")
        assert f"{api.url}/docs" in banner.replace("localhost", "127.0.0.1")
        pids = wait_until(lambda: worker_pids(api.pid), 30, what="the worker process")
        d = Deployment(senv, monkeypatch)
        job, _ = submit_simulation(d.store, build_scenario("paper", overrides=SHORT))
        assert d.wait_final(job.id, timeout=120).status == SUCCEEDED
        assert (senv.data_dir / "dualrotor.sqlite").exists() and (senv.data_dir / "broker.sqlite").exists()
        d.close()
    finally:
        api.signal_group(signal.SIGINT)                 # Ctrl-C
        api.proc.wait(40)
    assert api.proc.returncode == 0, api.log()[-2000:]
    wait_until(lambda: not any(_alive(p) for p in pids), 10, what="the worker processes to exit")
    assert "Traceback" not in api.log()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie still answers kill(0); it has exited
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_serve_says_in_one_line_when_the_port_is_taken(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        out = serve_cli(embedded_env(tmp_path).env(), "--port", str(port), "--no-worker")
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and f"port {port} on 127.0.0.1 is already in use" in lines[0], out.stderr


def test_serve_says_in_one_line_when_the_data_dir_is_not_writable(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    senv = embedded_env(tmp_path)
    env = senv.env(DUALROTOR_DATA_DIR=str(blocker / "data"))
    out = serve_cli(env, "--port", str(free_port()), "--no-worker")
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "data directory" in lines[0] and "not writable" in lines[0], out.stderr


@pytest.mark.parametrize("args, message", [
    (["--port", "70000"], "--port: must be in 1..65535"),
    (["--concurrency", "0"], "--concurrency: must be > 0"),
])
def test_serve_rejects_bad_options_naming_them(tmp_path, args, message):
    out = serve_cli(embedded_env(tmp_path).env(), *args)
    assert out.returncode == 2 and message in out.stderr


@pytest.mark.parametrize("variables, message", [
    ({"DUALROTOR_TASK_TIME_LIMIT": "100", "DUALROTOR_TASK_SOFT_TIME_LIMIT": "90",
      "DUALROTOR_VISIBILITY_TIMEOUT": "50"}, "DUALROTOR_VISIBILITY_TIMEOUT must exceed DUALROTOR_TASK_TIME_LIMIT"),
    ({"DUALROTOR_CONCURRENCY": "many"}, "DUALROTOR_CONCURRENCY='many': Input should be a valid integer"),
])
def test_bad_setting_in_the_environment_is_one_line(tmp_path, variables, message):
    out = serve_cli(embedded_env(tmp_path).env(**variables), "--no-worker")
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [f"error: {message}"] or message in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr


def test_stop_and_restart_accounts_for_queued_running_and_finished_jobs(tmp_path, monkeypatch):
    senv = embedded_env(tmp_path)
    api = ApiServer(senv, with_worker=True).wait_ready()
    d = Deployment(senv, monkeypatch)
    try:
        finished, _ = submit_simulation(d.store, build_scenario("paper", overrides=SHORT))
        d.wait_final(finished.id)
        # the longest run the default limit allows (DUALROTOR_MAX_DURATION, 30 s): 8 s of loose_rub
        # once ran to its end between the poll below and the stop
        running, _ = submit_simulation(d.store, build_scenario(
            "loose_rub", overrides={**SHORT, "simulation.duration": 30.0, "simulation.sample_rate": 2000.0}))
        queued, _ = submit_simulation(d.store, build_scenario("paper", overrides={**SHORT, "operating.omega_L": 190.0}))
        wait_until(lambda: d.job(running.id).status == RUNNING and d.job(running.id).progress > 0.05, 60,
                   what="the long job to run")
        assert d.job(queued.id).status == QUEUED          # one worker process: it waits
        finished_before = d.job(finished.id)
        api.stop()                                        # Ctrl-C while one job runs
        assert api.proc.returncode == 0
        assert d.job(finished.id).status == SUCCEEDED
        assert d.job(running.id).status in (RUNNING, QUEUED)

        api = ApiServer(senv, port=api.port, with_worker=True).wait_ready()
        for job in (running, queued):
            assert d.wait_final(job.id, timeout=120).status == SUCCEEDED
        again = d.job(finished.id)
        assert again.attempts == 1 and again.finished_at == finished_before.finished_at   # not re-run
        assert d.job(running.id).attempts == 2                                           # re-run once
        for job in (finished, running, queued):
            assert d.n_results(job.id) == 1
        health = httpx.get(f"{api.url}/api/v1/health", timeout=5)
        assert health.status_code == 200
    finally:
        api.stop()
        d.close()
