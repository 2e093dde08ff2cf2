"""``dualrotor serve`` and ``dualrotor worker``: the processes of a running service.

``serve`` checks the data directory and the port first (a one-line error, not a traceback),
creates or migrates the store's schema, starts a real Celery worker process beside the API
(unless ``--no-worker``) and runs uvicorn.  Ctrl-C stops uvicorn, then the worker: a warm
shutdown first, a cold one after a grace period; acknowledged-late tasks that were running
are delivered again at the next start.
"""

from __future__ import annotations

import errno
import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

from services.settings import Settings
from services.store import get_store

#: the API application factory uvicorn imports
APP_FACTORY = "app.main:create_app"
#: the Celery app a worker process runs
WORKER_APP = "worker.celery_app"
#: seconds a stopping worker gets to finish (warm shutdown) before it is stopped cold
WORKER_GRACE_S = 10.0


class ServiceError(RuntimeError):
    """Something the user must fix before the service can start (one line)."""


def check_data_dir(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ServiceError(f"data directory {path} is not writable ({exc.strerror or exc}); "
                           "set DUALROTOR_DATA_DIR to a writable folder") from None


def check_port(host: str, port: int) -> None:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise ServiceError(f"port {port} on {host} is already in use; stop the other server "
                                   "or choose another with --port") from None
            raise ServiceError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None


def worker_command(concurrency: int, queues: str = "interactive,batch", loglevel: str = "INFO",
                   name: str | None = None) -> list[str]:
    cmd = [sys.executable, "-m", "celery", "-A", WORKER_APP, "worker", "-Q", queues,
           "-c", str(concurrency), "--loglevel", loglevel, "--without-gossip", "--without-mingle"]
    if name:
        cmd += ["-n", name]
    return cmd


def start_worker(settings: Settings, concurrency: int, log_path: Path | None) -> subprocess.Popen:
    out = open(log_path, "ab") if log_path is not None else None
    name = f"dualrotor-{os.getpid()}@{socket.gethostname()}"
    return subprocess.Popen(worker_command(concurrency, name=name), stdout=out or None,
                            stderr=subprocess.STDOUT if out else None, start_new_session=True)


def stop_worker(proc: subprocess.Popen, grace: float = WORKER_GRACE_S) -> None:
    """Warm shutdown (SIGTERM), then cold (SIGQUIT), then SIGKILL of the whole group."""
    if proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGQUIT, 5.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue


def serve(settings: Settings, host: str, port: int, with_worker: bool, concurrency: int | None) -> int:
    if settings.embedded or settings.database_url is None:
        check_data_dir(settings.data_dir)
    check_port(host, port)

    import uvicorn

    get_store().create_schema()
    worker = None
    if with_worker:
        log_path = settings.data_dir / "worker.log"
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        worker = start_worker(settings, concurrency or settings.concurrency, log_path)
    shown = "localhost" if host in ("0.0.0.0", "::") else host
    base = f"http://{shown}:{port}"
    print(f"dualrotor {'(embedded broker and SQLite store) ' if settings.embedded else ''}serving\n"
          f"  dashboard: {base}/\n  API docs:  {base}/docs\n"
          + (f"  worker log: {settings.data_dir / 'worker.log'}\n" if worker else "")
          + "  stop with Ctrl-C", flush=True)
    try:
        # the app by its import string: the launcher sits above the API and does not import it;
        # the factory reads the same settings from the environment
        uvicorn.Server(uvicorn.Config(APP_FACTORY, factory=True, host=host, port=port, log_level="warning")).run()
    except KeyboardInterrupt:       # uvicorn re-raises Ctrl-C after its own clean shutdown
        pass
    finally:
        if worker is not None:
            print("stopping the worker ...", file=sys.stderr, flush=True)
            stop_worker(worker)
    return 0


def run_worker(settings: Settings, concurrency: int | None, queues: str, loglevel: str) -> int:
    """Run a Celery worker in the foreground (the process is replaced by Celery)."""
    if settings.embedded:
        check_data_dir(settings.data_dir)
    get_store().create_schema()
    cmd = worker_command(concurrency or settings.concurrency, queues, loglevel)
    os.execv(cmd[0], cmd)
    return 0  # not reached

