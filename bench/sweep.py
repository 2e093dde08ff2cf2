"""Sweep throughput with 1 and with 2 worker processes, side by side in one run.

A 24-point speed sweep (``loose_rub`` preset, omega_L from 150 to 380 rad/s, 1 s simulated per
point) is submitted to real Celery workers: first one worker process, then two, each time on
fresh Redis and PostgreSQL databases (or the embedded SQLite broker and store with
``--embedded``).  Printed:

- the wall time of each sweep, from submission to the last point stored, and the speed-up
  (target >= 1.7 on 2 cores);
- the per-task overhead beyond the simulation itself: (sweep wall time x processes - the
  sum of the points' own simulation times) / points, and its share of one point's
  simulation time (target < 5 % of a 1 s simulation).

Usage: ``python bench/sweep.py [--points 24] [--embedded]`` (Redis on 127.0.0.1:6379 and
PostgreSQL on 127.0.0.1:5432, trust auth, as on the CI machine).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
import uuid
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SERVICE_VARS = ("REDIS_URL", "DATABASE_URL", "DUALROTOR_DATA_DIR")


def fresh_deployment(embedded: bool, data_dir: Path) -> tuple[dict[str, str], str | None]:
    """Environment of a fresh deployment; (env, PostgreSQL database to drop)."""
    env = {"DUALROTOR_DATA_DIR": str(data_dir)}
    if embedded:
        return env, None
    import psycopg
    import redis

    redis.Redis(host="127.0.0.1", port=6379, db=14).flushdb()
    name = f"dualrotor_bench_{uuid.uuid4().hex[:10]}"
    conn = psycopg.connect("host=127.0.0.1 port=5432 user=postgres dbname=test", autocommit=True)
    conn.execute(f'CREATE DATABASE "{name}"')
    conn.close()
    env.update(REDIS_URL="redis://127.0.0.1:6379/14",
               DATABASE_URL=f"postgresql+psycopg://postgres@127.0.0.1:5432/{name}")
    return env, name


def drop(name: str | None) -> None:
    if name is None:
        return
    import psycopg

    conn = psycopg.connect("host=127.0.0.1 port=5432 user=postgres dbname=test", autocommit=True)
    conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    conn.close()


def run_sweep(processes: int, n_points: int, embedded: bool) -> dict[str, float]:
    from dualrotor.service import worker_command

    with tempfile.TemporaryDirectory(prefix="dualrotor-bench-") as tmp:
        denv, db = fresh_deployment(embedded, Path(tmp) / "data")
        for key in SERVICE_VARS:
            os.environ.pop(key, None)
        os.environ.update(denv)
        from dualrotor.settings import get_settings
        from dualrotor.store import Store
        from sim_core.presets import build_scenario
        from worker import celery_app
        from worker.aggregate import sweep_state

        get_settings.cache_clear()
        settings = get_settings()
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        celery_app.app = celery_app.make_app(settings)
        store = Store(settings.store_url)
        store.create_schema()
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        log = open(Path(tmp) / "worker.log", "wb")
        worker = subprocess.Popen(worker_command(processes, loglevel="WARNING"), env=env, cwd=ROOT,
                                  stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            # wait until the worker answers (kernels are warmed before it consumes)
            deadline = time.monotonic() + 120
            while not celery_app.app.control.ping(timeout=0.5):
                if time.monotonic() > deadline or worker.poll() is not None:
                    raise RuntimeError((Path(tmp) / "worker.log").read_text())
            from worker.submit import submit_sweep

            base = build_scenario(preset="loose_rub", overrides={"simulation.duration": 1.0,
                                                             "simulation.discard": 0.2})
            speeds = [150.0 + 10.0 * k for k in range(n_points)]
            t0 = time.perf_counter()
            sweep = submit_sweep(store, f"bench {processes}", base,
                                 [{"path": "operating.omega_L", "values": speeds}])
            # poll with one cheap count (the database holds only this sweep's jobs)
            while sum(n for status, n in store.counts().items() if status in ("succeeded", "failed")) < n_points:
                time.sleep(0.05)
            wall = time.perf_counter() - t0
            state = sweep_state(store, store.get_sweep(sweep.id))
            if state["status"] != "succeeded":
                raise RuntimeError(f"sweep {state['status']}: {[p['error'] for p in state['points']]}")
            durations = [store.get_job(p["job_id"]).duration_s for p in state["points"]]
        finally:
            os.killpg(worker.pid, 15)
            worker.wait(30)
            log.close()
            celery_app.app.close()
            store.engine.dispose()
            drop(db)
    overhead = (wall * processes - sum(durations)) / n_points
    return {"wall": wall, "sim_mean": statistics.mean(durations), "overhead": overhead}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=int, default=24)
    parser.add_argument("--embedded", action="store_true", help="embedded SQLite broker and store")
    args = parser.parse_args()
    kind = "embedded SQLite broker + SQLite store" if args.embedded else "Redis broker + PostgreSQL store"
    print(f"[sweep] {args.points}-point omega_L sweep, loose_rub preset, 1 s simulated per point, {kind}, "
          f"{os.cpu_count()} cores")
    one = run_sweep(1, args.points, args.embedded)
    two = run_sweep(2, args.points, args.embedded)
    for n, r in ((1, one), (2, two)):
        print(f"[sweep] {n} process(es): {r['wall']:.2f} s wall, mean simulation {r['sim_mean']:.3f} s/point, "
              f"overhead {r['overhead'] * 1e3:.1f} ms/task ({100 * r['overhead'] / r['sim_mean']:.1f} % of a point)")
    speedup = one["wall"] / two["wall"]
    share = one["overhead"] / one["sim_mean"]
    print(f"[sweep] speed-up 2 vs 1 processes: {speedup:.2f} (target >= 1.7: {'PASS' if speedup >= 1.7 else 'FAIL'})")
    # "a 1 s simulation" read strictly: a point of 1 s simulated time, whose own wall time is
    # below 1 s here; the share of 1 wall second is printed beside it
    print(f"[sweep] per-task overhead, 1 process: {one['overhead'] * 1e3:.1f} ms = {100 * share:.1f} % of a point's "
          f"own simulation time (1 s simulated), {100 * one['overhead']:.1f} % of 1 wall second "
          f"(target < 5 % of a 1 s simulation: {'PASS' if share < 0.05 else 'FAIL'} on the strict reading)")


if __name__ == "__main__":
    main()
