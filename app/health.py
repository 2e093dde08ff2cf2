"""Health of the parts of a deployment: the database, the broker and the workers.

The checks run side by side in daemon threads with one deadline (:data:`DEADLINE_S`); a part
that has not answered by then reads ``timeout``, so the health route always answers within
about that time, even when a host does not answer at all.  A check still hanging from an
earlier call is waited for again rather than started twice, so a dead host costs one thread
per part, and daemon threads never hold up the server's exit.

Workers: with Redis they are counted by a Celery broadcast (``stats``, which also gives
each worker's pool).  The embedded broker (kombu's SQLAlchemy transport) cannot broadcast,
and in that deployment every worker runs on this machine, so they are counted in the
process table instead: Celery worker main processes of this project whose data directory is
this service's, and their pool processes (their children; a solo pool is the main process).
"""

from __future__ import annotations

import os
import pathlib
import socket
import sqlite3
import threading
import time
from typing import Any, Callable

from sqlalchemy import text

from services.settings import Settings
from services.store import get_store

#: seconds the health route waits for all checks together
DEADLINE_S = 1.8
#: seconds a Celery ping collects replies
PING_TIMEOUT_S = 0.8

_running: dict[str, tuple[threading.Thread, dict[str, Any]]] = {}
_running_lock = threading.Lock()


def _timed(check: Callable[[], dict[str, Any]]) -> Callable[[], dict[str, Any]]:
    def run() -> dict[str, Any]:
        t0 = time.perf_counter()
        try:
            out = check()
        except Exception as exc:  # a check reports, it never raises
            out = {"status": "error", "detail": f"{type(exc).__name__}: {exc}"[:500]}
        out.setdefault("status", "ok")
        out["latency_ms"] = round(1000 * (time.perf_counter() - t0), 1)
        return out
    return run


def check_database() -> dict[str, Any]:
    with get_store().engine.connect() as conn:
        conn.execute(text("SELECT 1"))
    return {"status": "ok"}


def check_broker(settings: Settings) -> dict[str, Any]:
    if settings.redis_url:
        import redis

        client = redis.Redis.from_url(settings.redis_url, socket_connect_timeout=1.0, socket_timeout=1.0)
        try:
            client.ping()
        finally:
            client.close()
        return {"status": "ok", "detail": "redis"}
    path = settings.broker_url.removeprefix("sqlite:///")
    if not os.path.exists(path):
        return {"status": "ok", "detail": "embedded SQLite broker (not created yet: no message sent so far)"}
    conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1.0)
    try:
        conn.execute("SELECT 1").fetchone()
    finally:
        conn.close()
    return {"status": "ok", "detail": "embedded SQLite broker"}


def _ping_workers() -> dict[str, Any]:
    from services.dispatch import sending_app

    replies = sending_app().control.inspect(timeout=PING_TIMEOUT_S).stats() or {}
    names = sorted(replies)
    pools = [stats.get("pool") or {} for stats in replies.values()]
    processes = sum(len(pool.get("processes") or []) or pool.get("max-concurrency", 1) for pool in pools)
    return {"status": "ok" if names else "error", "count": len(names), "processes": processes, "names": names,
            "method": "celery stats", "detail": None if names else "no worker answered"}


def _data_dir_of(environ: dict[str, str]) -> pathlib.Path:
    if environ.get("DUALROTOR_DATA_DIR"):
        return pathlib.Path(environ["DUALROTOR_DATA_DIR"])
    base = environ.get("XDG_DATA_HOME") or os.path.join(environ.get("HOME", "~"), ".local", "share")
    return pathlib.Path(base) / "dualrotor"


def _local_workers(settings: Settings) -> dict[str, Any]:
    proc = pathlib.Path("/proc")
    if not proc.is_dir():
        return {"status": "unknown", "count": None, "method": "process table",
                "detail": "no /proc on this system: workers of the embedded broker cannot be counted"}
    mine = settings.data_dir.resolve()
    found: dict[int, tuple[int, str]] = {}
    for entry in proc.iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
            if b"celery" not in b" ".join(argv) or b"worker.celery_app" not in argv or b"worker" not in argv:
                continue
            environ = dict(item.split("=", 1) for item in
                           (entry / "environ").read_bytes().decode(errors="replace").split("\0") if "=" in item)
            if _data_dir_of(environ).resolve() != mine:
                continue
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue                    # gone meanwhile, or not ours to read
        name = f"pid {entry.name}"
        if b"-n" in argv[:-1]:
            name = argv[argv.index(b"-n") + 1].decode(errors="replace").replace("%h", socket.gethostname())
        found[int(entry.name)] = (ppid, name)
    # pool processes are children of their worker's main process (a solo pool has none)
    main = {pid: name for pid, (ppid, name) in found.items() if ppid not in found}
    children = [ppid for ppid, _ in found.values() if ppid in main]
    processes = sum(children.count(pid) or 1 for pid in main)
    return {"status": "ok" if main else "error", "count": len(main), "processes": processes,
            "names": sorted(main.values()),
            "method": "process table (the embedded broker cannot broadcast)",
            "detail": None if main else "no worker process runs for this data directory"}


def check_workers(settings: Settings) -> dict[str, Any]:
    return _ping_workers() if settings.redis_url else _local_workers(settings)


def _start(name: str, check: Callable[[], dict[str, Any]]) -> tuple[threading.Thread, dict[str, Any]]:
    """The thread running this part's check: the one still running, or a new one."""
    with _running_lock:
        current = _running.get(name)
        if current is not None and current[0].is_alive():
            return current
        outcome: dict[str, Any] = {}
        thread = threading.Thread(target=lambda: outcome.update(_timed(check)()), daemon=True,
                                  name=f"health-{name}")
        thread.start()
        _running[name] = (thread, outcome)
        return thread, outcome


def health(settings: Settings) -> dict[str, Any]:
    checks = {"database": check_database, "broker": lambda: check_broker(settings),
              "workers": lambda: check_workers(settings)}
    started = {name: _start(name, check) for name, check in checks.items()}
    deadline = time.monotonic() + DEADLINE_S
    parts = {}
    for name, (thread, outcome) in started.items():
        thread.join(max(0.0, deadline - time.monotonic()))
        parts[name] = dict(outcome) if not thread.is_alive() else {
            "status": "timeout", "detail": f"no answer within {DEADLINE_S} s", "latency_ms": DEADLINE_S * 1000}
    parts["workers"].setdefault("method", "celery stats" if settings.redis_url else "process table")
    if parts["broker"]["status"] != "ok" and parts["workers"]["status"] != "ok":
        parts["workers"]["status"] = "unknown"
    ok = all(p["status"] == "ok" for p in parts.values())
    from sim_core import VERSION

    return {"status": "ok" if ok else "degraded", "version": VERSION,
            "deployment": "redis" if settings.redis_url else "embedded", "auth": bool(settings.tokens),
            "api": {"status": "ok"}, **parts}
