"""Memory of the largest accepted result, measured on real processes (issue 18, item 1).

Starts an API (``dualrotor serve --no-worker``) and a one-process Celery worker on the embedded
deployment in a temporary data dir, submits the largest scenario the limits accept
(``loose_rub`` over ``--duration`` s with no discard, at the sample rate that makes
samples x arrays = DUALROTOR_MAX_RESULT_VALUES), then prints:

- the worker's pool process: resident memory when idle, and its peak (VmHWM) over the run;
- the API: its peak above idle (after a warm-up run read through every answer) for one ``GET .../channels`` of every channel, and for four
  concurrent ``GET .../spectrum`` of different channels (the peak is reset between the two,
  by writing 5 to /proc/PID/clear_refs; Linux only).

    python bench/memory.py                   # 30 s simulated: the largest accepted result
    python bench/memory.py --duration 5      # quicker, same sample count per second

Targets: worker < 1 GB, one request < 300 MB above idle, four spectra < 600 MB above idle.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

import httpx

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from services.settings import Settings  # noqa: E402
from services.submission import RESULT_ARRAYS  # noqa: E402

MB = 2**20


def status_kb(pid: int, key: str) -> int:
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    raise KeyError(key)


def children(pid: int) -> list[int]:
    path = pathlib.Path(f"/proc/{pid}/task/{pid}/children")
    return [int(p) for p in path.read_text().split()] if path.exists() else []


def reset_peak(pid: int) -> None:
    pathlib.Path(f"/proc/{pid}/clear_refs").write_text("5")


def wait(predicate, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.5)
    raise TimeoutError(what)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=30.0, help="simulated time [s] (default 30)")
    parser.add_argument("--port", type=int, default=8765)
    args = parser.parse_args()

    limit = Settings().max_result_values
    rate = int(limit / RESULT_ARRAYS / args.duration)          # samples x arrays <= the limit
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="dualrotor-memory-"))
    env = {k: v for k, v in os.environ.items() if k not in ("REDIS_URL", "DATABASE_URL")}
    env.update(DUALROTOR_DATA_DIR=str(tmp), PYTHONPATH=str(ROOT))
    worker = subprocess.Popen([sys.executable, "-m", "celery", "-A", "worker.celery_app", "worker", "-c", "1",
                               "-Q", "interactive,batch", "--without-gossip", "--without-mingle",
                               "--loglevel", "WARNING"], env=env, cwd=ROOT, start_new_session=True,
                              stdout=open(tmp / "worker.log", "wb"), stderr=subprocess.STDOUT)
    api = subprocess.Popen([sys.executable, "-m", "dualrotor.cli", "serve", "--no-worker", "--port", str(args.port)],
                           env=env, cwd=ROOT, start_new_session=True,
                           stdout=open(tmp / "api.log", "wb"), stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{args.port}/api/v1"
    try:
        client = httpx.Client(base_url=base, timeout=600)

        def up():
            try:
                return client.get("/health").status_code == 200
            except httpx.HTTPError:
                return False

        wait(up, 120, "API up")
        pool = wait(lambda: children(worker.pid), 120, "worker pool process")[0]
        # warm-up: a small run read through every answer, so that "idle" is a warm API and
        # worker (numba kernels loaded, imports done), not a cold one
        small = {"preset": "loose_rub", "overrides": {"simulation.duration": 0.1, "simulation.discard": 0.0}}
        warm = client.post("/simulations", json=small).json()["id"]
        wait(lambda: client.get(f"/simulations/{warm}").json()["status"] == "succeeded", 600, "the warm-up run")
        for answer in ("channels", "spectrum", "full-spectrum", "orbit"):
            assert client.get(f"/simulations/{warm}/{answer}").status_code == 200, answer
        worker_idle = status_kb(pool, "VmRSS")
        body = {"preset": "loose_rub", "overrides": {"simulation.duration": args.duration,
                                                     "simulation.discard": 0.0, "simulation.sample_rate": rate}}
        r = client.post("/simulations", json=body)
        assert r.status_code in (200, 202), r.text
        job_id = r.json()["id"]
        t0 = time.monotonic()
        done = wait(lambda: (j := client.get(f"/simulations/{job_id}").json())["status"] in ("succeeded", "failed")
                    and j, 7200, "the simulation")
        assert done["status"] == "succeeded", done
        worker_peak = status_kb(pool, "VmHWM")
        result = client.get(f"/simulations/{job_id}/result").json()
        samples = round(args.duration * rate)
        print(f"largest accepted result: loose_rub, {args.duration:g} s at {rate} Hz = {samples:,} samples x "
              f"{RESULT_ARRAYS} arrays = {samples * RESULT_ARRAYS:,} values (limit {limit:,}); "
              f"{result['size_bytes'] / MB:.0f} MB stored, {time.monotonic() - t0:.0f} s to run and store")
        print(f"worker pool process: idle {worker_idle / 1024:.0f} MB, peak {worker_peak / 1024:.0f} MB "
              f"(target < 1024 MB)")

        api_idle = status_kb(api.pid, "VmRSS")
        reset_peak(api.pid)
        r = client.get(f"/simulations/{job_id}/channels", params={"max_points": 20000})
        assert r.status_code == 200, r.text
        one = status_kb(api.pid, "VmHWM") - api_idle
        print(f"API: idle {api_idle / 1024:.0f} MB; GET channels (all {RESULT_ARRAYS - 1}): "
              f"+{one / 1024:.0f} MB (target < 300 MB)")

        reset_peak(api.pid)
        names = ["LP_turbine_disc.x", "LP_turbine_disc.y", "HP_turbine_disc.x", "HP_turbine_disc.y"]
        with concurrent.futures.ThreadPoolExecutor(4) as pool_threads:
            answers = list(pool_threads.map(
                lambda n: client.get(f"/simulations/{job_id}/spectrum", params={"channel": n}), names))
        assert all(a.status_code == 200 for a in answers), [a.text[:200] for a in answers]
        four = status_kb(api.pid, "VmHWM") - api_idle
        print(f"API: four concurrent GET spectrum: +{four / 1024:.0f} MB (target < 600 MB)")
        return 0
    finally:
        for proc in (api, worker):
            try:
                os.killpg(proc.pid, signal.SIGTERM)
                proc.wait(30)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                os.killpg(proc.pid, signal.SIGKILL)


if __name__ == "__main__":
    sys.exit(main())
