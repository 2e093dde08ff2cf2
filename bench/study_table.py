"""A study of many short points end to end through Redis + PostgreSQL, then its table.

``dualrotor serve`` (API and a Celery worker of ``--concurrency`` processes) runs on fresh
Redis and PostgreSQL databases.  One study is submitted through the API: a two-axis sweep of
the ``rub`` preset (omega_L x HP rub gap, ``--points`` points, ``--duration`` s simulated per
point).  Printed:

- the wall time from submission to the last point final, and points per second;
- the database growth per point: ``pg_database_size`` after the study minus before, over
  the points (with ``--storage fingerprint`` the arrays are not kept, see ``storage`` in
  docs/api.md; without it the server's default policy applies);
- the artifact store's files and bytes per point (the folder ``artifacts/`` in the data dir:
  nothing with ``fingerprint``, every channel with ``full``);
- for each table format (json: every page of 1,000 rows; csv; parquet): the download time
  and size, and the API process's peak resident memory during the download above its
  resident memory before it (sampled from /proc every 10 ms), after one Parquet download that
  loads pyarrow into the API process;
- one point's channel read back by ``GET .../channels`` (or the 409 of a fingerprint-only
  point);
- the API process's resident memory at the end and its peak over the whole run (VmHWM).

Usage: ``python bench/study_table.py [--points 2000] [--duration 0.06] [--storage fingerprint]
[--concurrency 2] [--redis redis://127.0.0.1:6379/13]`` (PostgreSQL on 127.0.0.1:5432, trust
auth, as on the CI machine).

Measured 2026-12-20 on the shared 2-core machine (load average 10-13 from other jobs), on the
artifact-store code, with ``PYTHONPATH=$PWD nice -n 10 python bench/study_table.py --points 2000
--storage fingerprint --redis redis://127.0.0.1:6383/13`` and then ``--storage full``: 2,000
points (40 x 50), 0.06 s at 5 kHz, all succeeded:

- fingerprint: 510 s (3.9 points/s); database growth 24.2 MB = 12.1 kB per point; no
  artifacts; table json (2 pages) 9.1 s / 19.4 MB, csv 5.0 s / 7.9 MB, parquet 3.7 s / 3.3 MB;
  API peak during each download +18.9, +27.4, +0.4 MB; API resident 452 MB at the end, VmHWM
  452 MB over the run;
- full: 732 s (2.7 points/s); database growth 26.8 MB = 13.4 kB per point; artifacts 58,000
  files, 94.6 MB = 47.3 kB per point; json 10.8 s, csv 4.7 s, parquet 4.2 s; API peak +18.8,
  +27.4, +0.6 MB; API resident and VmHWM 464 MB; (100-point re-run with the channel check:
  a point's ``LP_turbine_disc.x``, 240 samples, served in 0.05 s).

Before the artifact store (2026-12-16, arrays in PostgreSQL, load 12-19): 1418 s, 70.4 kB
per point; json 4.6 s, csv 4.2 s, parquet 1.9 s.  The allocator keeps what earlier
downloads freed (so a later download can show +0); the bound on the rows held is the
tracemalloc test in tests/test_app/test_study_table.py.
"""

from __future__ import annotations

import argparse
import math
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parent.parent
ADMIN_DSN = "host=127.0.0.1 port=5432 user=postgres dbname=test"


def database_size(name: str) -> int:
    import psycopg

    with psycopg.connect(ADMIN_DSN, autocommit=True) as conn:
        return int(conn.execute("SELECT pg_database_size(%s)", (name,)).fetchone()[0])


def status_bytes(pid: int, field: str) -> int:
    """``field`` (VmRSS, VmHWM) of /proc/<pid>/status [bytes]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"no {field} for process {pid}")


def resident_bytes(pid: int) -> int:
    return status_bytes(pid, "VmRSS")


def folder_bytes(folder: Path) -> tuple[int, int]:
    """(files, bytes) under ``folder`` (nothing yet: (0, 0))."""
    sizes = [f.stat().st_size for f in folder.rglob("*") if f.is_file()] if folder.exists() else []
    return len(sizes), sum(sizes)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def peak_during(pid: int, action) -> tuple[float, int, int]:
    """(seconds, bytes downloaded, peak RSS above the RSS before) of ``action()``."""
    before = resident_bytes(pid)
    peak = [before]
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            peak[0] = max(peak[0], resident_bytes(pid))
            time.sleep(0.01)

    thread = threading.Thread(target=sample, daemon=True)
    thread.start()
    start = time.perf_counter()
    size = action()
    elapsed = time.perf_counter() - start
    done.set()
    thread.join()
    return elapsed, size, peak[0] - before


def download(client: httpx.Client, path: str, fmt: str) -> int:
    if fmt == "json":
        size, offset, total = 0, 0, None
        while total is None or offset < total:
            r = client.get(path, params={"format": "json", "offset": offset, "limit": 1000})
            r.raise_for_status()
            page = r.json()
            total, offset, size = page["total"], offset + len(page["rows"]), size + len(r.content)
        return size
    size = 0
    with client.stream("GET", path, params={"format": fmt}) as r:
        r.raise_for_status()
        for chunk in r.iter_bytes():
            size += len(chunk)
    return size


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--points", type=int, default=2000)
    parser.add_argument("--duration", type=float, default=0.06, help="simulated time per point [s]")
    parser.add_argument("--sample-rate", type=float, default=5000.0, help="stored sample rate [Hz]")
    parser.add_argument("--storage", default=None, help="the study's storage policy (top-level request field)")
    parser.add_argument("--concurrency", type=int, default=2, help="worker processes")
    parser.add_argument("--redis", default="redis://127.0.0.1:6379/13", help="Redis URL (the database is emptied)")
    args = parser.parse_args()

    import psycopg
    import redis

    redis.Redis.from_url(args.redis).flushdb()
    db = f"dualrotor_bench_{uuid.uuid4().hex[:10]}"
    with psycopg.connect(ADMIN_DSN, autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{db}"')
    port = free_port()
    n1 = max(1, round(math.sqrt(args.points / 1.25)))
    n2 = math.ceil(args.points / n1)
    axes = [{"path": "operating.omega_L", "values": [150.0 + 100.0 * i / max(n1 - 1, 1) for i in range(n1)]},
            {"path": "faults.rub.gap_H", "values": [5e-6 + 3e-5 * j / max(n2 - 1, 1) for j in range(n2)]}]
    with tempfile.TemporaryDirectory(prefix="dualrotor-bench-") as tmp:
        env = {k: v for k, v in os.environ.items() if not k.startswith("DUALROTOR_")
               and k not in ("REDIS_URL", "DATABASE_URL")}
        env.update(PYTHONPATH=str(ROOT), REDIS_URL=args.redis, DUALROTOR_DATA_DIR=str(Path(tmp) / "data"),
                   DATABASE_URL=f"postgresql+psycopg://postgres@127.0.0.1:5432/{db}",
                   DUALROTOR_MAX_STUDY_ITEMS=str(n1 * n2), DUALROTOR_MAX_SWEEP_POINTS=str(n1 * n2))
        log = open(Path(tmp) / "serve.log", "wb")
        server = subprocess.Popen([sys.executable, "-m", "dualrotor.cli", "serve", "--port", str(port),
                                   "--concurrency", str(args.concurrency)], env=env, cwd=ROOT, stdout=log,
                                  stderr=subprocess.STDOUT, start_new_session=True)
        base = f"http://127.0.0.1:{port}/api/v1"
        try:
            with httpx.Client(base_url=base, timeout=600) as client:
                deadline = time.monotonic() + 120
                while True:
                    try:
                        if client.get("/health").json()["workers"]["status"] == "ok":
                            break
                    except (httpx.HTTPError, KeyError, ValueError):
                        pass
                    if time.monotonic() > deadline or server.poll() is not None:
                        raise RuntimeError((Path(tmp) / "serve.log").read_text())
                    time.sleep(0.5)
                size_before = database_size(db)
                item = {"kind": "sweep", "preset": "rub", "axes": axes,
                        "overrides": {"simulation.duration": args.duration, "simulation.discard": args.duration / 5,
                                      "simulation.sample_rate": args.sample_rate}}
                body = {"name": "bench study table", "items": [item]}
                if args.storage:
                    body["storage"] = args.storage
                start = time.perf_counter()
                r = client.post("/studies", json=body)
                if r.status_code != 202:
                    raise RuntimeError(f"study refused: {r.status_code} {r.text[:2000]}")
                study_id = r.json()["id"]
                while True:
                    state = client.get(f"/studies/{study_id}").json()
                    c = state["counts"]
                    print(f"\r{time.perf_counter() - start:7.1f} s  {c.get('succeeded', 0) + c.get('failed', 0)}"
                          f" / {n1 * n2} points final", end="", file=sys.stderr, flush=True)
                    if state["status"] in ("succeeded", "failed"):
                        break
                    time.sleep(2.0)
                wall = time.perf_counter() - start
                print(file=sys.stderr)
                growth = database_size(db) - size_before
                artifact_files, artifact_bytes = folder_bytes(Path(tmp) / "data" / "artifacts")
                n = n1 * n2
                print(f"study: {n} points ({n1} x {n2}), {args.duration} s simulated at {args.sample_rate:g} Hz, "
                      f"storage {args.storage or 'server default'}, {args.concurrency} worker processes")
                print(f"  status {state['status']} ({c.get('failed', 0)} failed); wall time {wall:.1f} s "
                      f"({n / wall:.1f} points/s)")
                print(f"  database growth {growth / 1e6:.1f} MB = {growth / n / 1e3:.1f} kB per point")
                print(f"  artifact store {artifact_files} files, {artifact_bytes / 1e6:.1f} MB = "
                      f"{artifact_bytes / n / 1e3:.1f} kB per point")
                path = f"/studies/{study_id}/table"
                # the first Parquet answer imports pyarrow in the API process (~2 s, ~80 MB once)
                download(client, f"/sweeps/{state['sweeps'][0]}/table", "parquet")
                for fmt in ("json", "csv", "parquet"):
                    seconds, size, peak = peak_during(server.pid, lambda: download(client, path, fmt))
                    print(f"  table {fmt:>7}: {seconds:6.2f} s, {size / 1e6:6.1f} MB, "
                          f"API peak memory +{peak / 1e6:.1f} MB")
                point = state["jobs"][0]
                begin = time.perf_counter()
                served = client.get(f"/simulations/{point}/channels", params={"names": "LP_turbine_disc.x"})
                if served.status_code == 200:
                    print(f"  a point's channel LP_turbine_disc.x served: {served.json()['n_samples']} samples in "
                          f"{time.perf_counter() - begin:.3f} s")
                else:
                    print(f"  a point's channels answer {served.status_code}: {served.json()['detail'][:120]}")
                print(f"  API process resident {resident_bytes(server.pid) / 1e6:.0f} MB, "
                      f"peak over the whole run (VmHWM) {status_bytes(server.pid, 'VmHWM') / 1e6:.0f} MB")
        finally:
            server.terminate()
            try:
                server.wait(60)
            except subprocess.TimeoutExpired:
                os.killpg(server.pid, 9)
            log.close()
            with psycopg.connect(ADMIN_DSN, autocommit=True) as conn:
                conn.execute(f'DROP DATABASE IF EXISTS "{db}" WITH (FORCE)')


if __name__ == "__main__":
    main()
