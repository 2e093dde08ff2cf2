"""Sweep throughput with 1 and with 2 worker processes, side by side in one run.

A 24-point speed sweep (``loose_rub`` preset, omega_L from 150 to 380 rad/s, 1 s simulated per
point) is submitted to real Celery workers: first one worker process, then two, each time on
fresh Redis and PostgreSQL databases (or the embedded SQLite broker and store with
``--embedded``).  Printed:

- the wall time of each sweep, from submission to the last point stored, and the speed-up
  (target >= 1.7 on 2 cores);
- the per-task overhead beyond the simulation itself: (sweep wall time x processes - the
  sum of the points' own simulation times) / points, and its share of one point's
  simulation time (target < 5 % of a 1 s simulation), split into the time in the task
  beyond the simulation, the wait between tasks and the sweep's start.

The pair of runs is repeated (``--repeat``, default 3) and the medians are judged: the
database and the broker share the two cores with the workers, and one checkpoint or
autovacuum of PostgreSQL during a run shows as a stall of a few hundred ms.

Usage: ``python bench/sweep.py [--points 24] [--repeat 3] [--embedded]`` (Redis on
127.0.0.1:6379 and PostgreSQL on 127.0.0.1:5432, trust auth, as on the CI machine).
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
        from services import dispatch
        from services.aggregate import sweep_state
        from services.settings import get_settings
        from services.store import FINAL, Store, now
        from sim_core.presets import build_scenario

        get_settings.cache_clear()
        settings = get_settings()
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        dispatch._sending_app = dispatch.make_app(settings)
        store = Store(settings.store_url)
        store.create_schema()
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        log = open(Path(tmp) / "worker.log", "wb")
        worker = subprocess.Popen(worker_command(processes, loglevel="WARNING"), env=env, cwd=ROOT,
                                  stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            from services.submission import submit_sweep

            def run(name: str, base, speeds: list[float], before: int, deadline_s: float):
                sweep = submit_sweep(store, name, base, [{"path": "operating.omega_L", "values": speeds}])
                deadline = time.monotonic() + deadline_s
                # poll with one cheap count (the database holds only the bench's jobs)
                while sum(n for status, n in store.counts().items() if status in FINAL) < before + len(speeds):
                    if time.monotonic() > deadline or worker.poll() is not None:
                        raise RuntimeError(f"{name} not done: {(Path(tmp) / 'worker.log').read_text()}")
                    time.sleep(0.05)
                return sweep

            # a short sweep first, one point per process: it waits for the worker to start
            # (kernels are warmed before it consumes; the embedded broker has no remote
            # control to ping), and what a worker does once in its life (connections, lazy
            # imports, first allocations) is not per-task overhead
            run("warm-up", build_scenario(preset="paper", overrides={"simulation.duration": 0.2,
                                                                     "simulation.discard": 0.1}),
                [200.0 + k for k in range(processes)], 0, deadline_s=180.0)
            base = build_scenario(preset="loose_rub", overrides={"simulation.duration": 1.0,
                                                             "simulation.discard": 0.2})
            submitted_at = now()
            sweep = run(f"bench {processes}", base, [150.0 + 10.0 * k for k in range(n_points)], processes,
                        deadline_s=60.0 * n_points)
            state = sweep_state(store, store.get_sweep(sweep.id))
            if state["status"] != "succeeded":
                raise RuntimeError(f"sweep {state['status']}: {[p['error'] for p in state['points']]}")
            jobs = [store.get_job(p["job_id"]) for p in state["points"]]
        finally:
            os.killpg(worker.pid, 15)
            worker.wait(30)
            log.close()
            dispatch.sending_app().close()
            store.engine.dispose()
            drop(db)
    return measure(jobs, processes, submitted_at)


def measure(jobs: list, processes: int, submitted_at) -> dict[str, float]:
    """The sweep's figures from the store's timestamps (one machine: one clock).

    - ``wall``: submission to the last point stored;
    - ``overhead``: (wall x processes - the points' own simulation times) / points: all that
      is not simulation, the sweep's expansion and the idle tail included;
    - ``in_task``: claim to the result write, beyond the simulation (reading the scenario,
      packing the arrays, the signatures);
    - ``between``: the result write (``finished_at`` is stamped as it is issued) and Celery's
      ack and delivery, up to the next claim by the same process; ``worst_gap`` the longest;
    - ``first``: submission to the first claim (the sweep task making and sending the jobs).
    """
    durations = [job.duration_s for job in jobs]
    wall = (max(j.finished_at for j in jobs) - submitted_at).total_seconds()
    by_process: dict[str, list] = {}
    for job in sorted(jobs, key=lambda j: j.started_at):
        by_process.setdefault(job.worker, []).append(job)
    between = [(b.started_at - a.finished_at).total_seconds()
               for run in by_process.values() for a, b in zip(run, run[1:])]
    return {"wall": wall, "sim_mean": statistics.mean(durations),
            "overhead": (wall * processes - sum(durations)) / len(jobs),
            "in_task": statistics.mean((j.finished_at - j.started_at).total_seconds() - j.duration_s for j in jobs),
            "between": statistics.mean(between) if between else 0.0, "worst_gap": max(between, default=0.0),
            "first": (min(j.started_at for j in jobs) - submitted_at).total_seconds()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--points", type=int, default=24)
    parser.add_argument("--repeat", type=int, default=3, help="pairs of runs (1 then 2 processes); medians reported")
    parser.add_argument("--embedded", action="store_true", help="embedded SQLite broker and store")
    args = parser.parse_args()
    kind = "embedded SQLite broker + SQLite store" if args.embedded else "Redis broker + PostgreSQL store"
    print(f"[sweep] {args.points}-point omega_L sweep, loose_rub preset, 1 s simulated per point, {kind}, "
          f"{os.cpu_count()} cores, {args.repeat} pair(s) of runs")
    speedups, shares = [], []
    for rep in range(1, args.repeat + 1):
        one = run_sweep(1, args.points, args.embedded)
        two = run_sweep(2, args.points, args.embedded)
        for n, r in ((1, one), (2, two)):
            print(f"[sweep] #{rep} {n} process(es): {r['wall']:.2f} s wall, simulation {r['sim_mean']:.3f} s/point, "
                  f"overhead {r['overhead'] * 1e3:.1f} ms/point ({100 * r['overhead'] / r['sim_mean']:.1f} %): "
                  f"{r['in_task'] * 1e3:.1f} ms in the task + {r['between'] * 1e3:.1f} ms between tasks "
                  f"(worst {r['worst_gap'] * 1e3:.0f} ms), {r['first'] * 1e3:.0f} ms to the first start")
        speedups.append(one["wall"] / two["wall"])
        shares.append(one["overhead"] / one["sim_mean"])
        print(f"[sweep] #{rep} speed-up {speedups[-1]:.2f}, overhead {100 * shares[-1]:.1f} % of a point "
              f"({one['overhead'] * 1e3:.1f} ms, {100 * one['overhead']:.1f} % of 1 wall second)")
    speedup, share = statistics.median(speedups), statistics.median(shares)
    print(f"[sweep] speed-up 2 vs 1 processes, median: {speedup:.2f} (target >= 1.7: "
          f"{'PASS' if speedup >= 1.7 else 'FAIL'})")
    # "a 1 s simulation" read strictly: 5 % of a point of 1 s simulated time, whose own wall
    # time is below 1 s here (the share of 1 wall second is printed per run above)
    print(f"[sweep] overhead per point, 1 process, median: {100 * share:.1f} % of the point's own simulation time "
          f"(target < 5 % of a 1 s simulation: {'PASS' if share < 0.05 else 'FAIL'})")


if __name__ == "__main__":
    main()
