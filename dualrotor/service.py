"""``dualrotor serve`` and ``dualrotor worker``: the processes of a running service.

``serve`` checks the data directory and the port first (a one-line error, not a traceback),
creates or migrates the store's schema, starts a real Celery worker process beside the API
(unless ``--no-worker``) and runs uvicorn.  A supervisor thread starts the worker again when it
dies (after a backoff that doubles up to :data:`RESTART_MAX_S`), says so on stderr and in the
health route; the worker ends when ``serve`` ends however it ends (:mod:`worker.lifeline`).
Ctrl-C and SIGTERM stop uvicorn, then the worker: a warm shutdown first, a cold one after a
grace period; the jobs that were running are run again by the next start (the store's
recovery).
"""

from __future__ import annotations

import errno
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from services import supervision
from services.settings import Settings
from services.store import get_store

#: the API application factory uvicorn imports
APP_FACTORY = "app.main:create_app"
#: the Celery app a worker process runs
WORKER_APP = "worker.celery_app"
#: seconds a stopping worker gets to finish (warm shutdown) before it is stopped cold
WORKER_GRACE_S = 3.0
#: seconds before the first restart of a dead worker, doubled per quick death up to the max
RESTART_FIRST_S, RESTART_MAX_S = 1.0, 30.0
#: a worker that lived this long [s] is restarted after RESTART_FIRST_S again
RESTART_RESET_S = 60.0
#: seconds uvicorn gives open requests at shutdown
HTTP_GRACE_S = 2.0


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
    """The worker of this ``serve``: named by its pid (a restarted worker takes over the jobs
    its predecessor of the same name was running) and told to end with it."""
    out = open(log_path, "ab") if log_path is not None else None
    name = f"dualrotor-{os.getpid()}@{socket.gethostname()}"
    env = dict(os.environ, **{supervision.SUPERVISOR_ENV: str(os.getpid())})
    return subprocess.Popen(worker_command(concurrency, name=name), stdout=out or None, env=env,
                            stderr=subprocess.STDOUT if out else None, start_new_session=True)


class WorkerSupervisor(threading.Thread):
    """Starts the worker, and again each time it dies, with a backoff."""

    def __init__(self, settings: Settings, concurrency: int, log_path: Path):
        super().__init__(daemon=True, name="worker-supervisor")
        self.settings, self.concurrency, self.log_path = settings, concurrency, log_path
        self.stopping = threading.Event()
        self.lock = threading.Lock()
        self.proc = self._start()

    def _start(self) -> subprocess.Popen:
        proc = start_worker(self.settings, self.concurrency, self.log_path)
        supervision.update(pid=proc.pid, running=True, next_start_in_s=None)
        return proc

    def run(self) -> None:
        backoff = RESTART_FIRST_S
        while not self.stopping.is_set():
            started = time.monotonic()
            code = self.proc.wait()
            if self.stopping.is_set():
                return
            backoff = RESTART_FIRST_S if time.monotonic() - started > RESTART_RESET_S else backoff
            supervision.update(running=False, last_exit_code=code, last_exit_at=time.time(),
                               next_start_in_s=backoff)
            print(f"the worker (pid {self.proc.pid}) exited with code {code}; starting it again in "
                  f"{backoff:g} s", file=sys.stderr, flush=True)
            if self.stopping.wait(backoff):
                return
            with self.lock:
                if self.stopping.is_set():
                    return
                self.proc = self._start()
            supervision.update(restarts=supervision.snapshot()["restarts"] + 1)
            print(f"worker started again (pid {self.proc.pid})", file=sys.stderr, flush=True)
            backoff = min(2 * backoff, RESTART_MAX_S)

    def stop(self) -> None:
        with self.lock:
            self.stopping.set()
        print("stopping the worker ...", file=sys.stderr, flush=True)
        stop_worker(self.proc)
        supervision.update(running=False)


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
        worker = WorkerSupervisor(settings, concurrency or settings.concurrency, log_path)
        worker.start()
    shown = "localhost" if host in ("0.0.0.0", "::") else host
    base = f"http://{shown}:{port}"
    print(f"dualrotor {'(embedded broker and SQLite store) ' if settings.embedded else ''}serving\n"
          f"  dashboard: {base}/\n  API docs:  {base}/docs\n"
          + (f"  worker log: {settings.data_dir / 'worker.log'}\n" if worker else "")
          + "  stop with Ctrl-C", flush=True)
    # uvicorn captures SIGINT and SIGTERM, shuts down, then raises the signal again with the
    # handler found before it: SIGTERM as KeyboardInterrupt too brings both to the stop below
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        # the app by its import string: the launcher sits above the API and does not import it;
        # the factory reads the same settings from the environment
        uvicorn.Server(uvicorn.Config(APP_FACTORY, factory=True, host=host, port=port, log_level="warning",
                                      timeout_graceful_shutdown=HTTP_GRACE_S)).run()
    except KeyboardInterrupt:
        pass
    finally:
        if worker is not None:
            worker.stop()
    return 0


def run_worker(settings: Settings, concurrency: int | None, queues: str, loglevel: str) -> int:
    """Run a Celery worker in the foreground (the process is replaced by Celery)."""
    if settings.embedded:
        check_data_dir(settings.data_dir)
    get_store().create_schema()
    cmd = worker_command(concurrency or settings.concurrency, queues, loglevel)
    os.execv(cmd[0], cmd)
    return 0  # not reached

