"""Real service processes for tests: Celery workers, the API server, fresh Redis databases
and fresh PostgreSQL databases.  Nothing is mocked: tests talk to these over real sockets.

Redis and PostgreSQL are the machine's (127.0.0.1:6379 and 127.0.0.1:5432, trust auth,
database ``test``); ``.ci/run`` starts them when they are not answering.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import httpx
from sqlalchemy import func, select

from services.settings import Settings
from services.store import FAILED, SUCCEEDED, Job, Result, Store
from services import dispatch

ROOT = Path(__file__).resolve().parent.parent
# a second checkout testing on the same machine points its runs at a Redis of its own
REDIS_HOST = "127.0.0.1"
REDIS_PORT = int(os.environ.get("DUALROTOR_TEST_REDIS_PORT", "6379"))
POSTGRES_ADMIN_DSN = "host=127.0.0.1 port=5432 user=postgres dbname=test"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(predicate, timeout: float, interval: float = 0.2, what: str = "condition"):
    """Poll until ``predicate()`` returns a truthy value; return it, or fail with ``what``."""
    end = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(interval)


# ------------------------------------------------------------------------- /proc (Linux)
def pool_children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (a Celery worker's pool processes)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    if int(fh.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(entry))
            except (FileNotFoundError, ValueError):
                pass
    return out


def memory_bytes(pid: int, field: str) -> int:
    """``VmRSS`` (resident now) or ``VmHWM`` (its peak) of a process [bytes]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    raise KeyError(f"{field} of process {pid}")


def reset_peak_memory(pid: int) -> None:
    """Start a process's VmHWM again from its resident memory now."""
    Path(f"/proc/{pid}/clear_refs").write_text("5")


# ------------------------------------------------------------------------- databases
_redis_db_counter = [1]


def fresh_redis_url() -> str:
    """A Redis URL on a database number of its own, emptied first (dbs 1..15 rotate)."""
    import redis

    n = _redis_db_counter[0]
    _redis_db_counter[0] = n % 15 + 1
    client = redis.Redis(host=REDIS_HOST, port=REDIS_PORT, db=n)
    client.flushdb()
    client.close()
    return f"redis://{REDIS_HOST}:{REDIS_PORT}/{n}"


def create_postgres_database() -> tuple[str, str]:
    """(SQLAlchemy URL, database name) of a new empty PostgreSQL database."""
    import psycopg

    name = f"dualrotor_test_{uuid.uuid4().hex[:12]}"
    conn = psycopg.connect(POSTGRES_ADMIN_DSN, autocommit=True)
    with conn.cursor() as cur:
        cur.execute(f'CREATE DATABASE "{name}"')
    conn.close()
    return f"postgresql+psycopg://postgres@127.0.0.1:5432/{name}", name


def drop_postgres_database(name: str) -> None:
    import psycopg

    conn = psycopg.connect(POSTGRES_ADMIN_DSN, autocommit=True)
    with conn.cursor() as cur:
        cur.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    conn.close()


# ------------------------------------------------------------------------- environments
@dataclass
class ServiceEnv:
    """The environment of one test deployment (embedded, or Redis + PostgreSQL)."""

    kind: str
    data_dir: Path
    variables: dict[str, str] = field(default_factory=dict)

    def env(self, **extra: str) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items()
               if k not in ("REDIS_URL", "DATABASE_URL") and not k.startswith("DUALROTOR_")}
        env.update(self.variables)
        env["DUALROTOR_DATA_DIR"] = str(self.data_dir)
        env["PYTHONPATH"] = str(ROOT)
        env.update(extra)
        return env

    def settings(self) -> Settings:
        """The settings its processes read (data dir, database, broker)."""
        return Settings(data_dir=self.data_dir, database_url=self.variables.get("DATABASE_URL"),
                        redis_url=self.variables.get("REDIS_URL"))


def embedded_env(tmp: Path) -> ServiceEnv:
    return ServiceEnv("embedded", tmp / "data")


def redis_postgres_env(tmp: Path) -> tuple[ServiceEnv, str]:
    """(environment, PostgreSQL database name to drop afterwards)."""
    url, name = create_postgres_database()
    return ServiceEnv("redis+postgres", tmp / "data",
                      {"REDIS_URL": fresh_redis_url(), "DATABASE_URL": url}), name


# ------------------------------------------------------------------------- processes
class Process:
    """A child process in its own process group, logging to a file."""

    def __init__(self, cmd: list[str], env: dict[str, str], log_path: Path):
        log_path.parent.mkdir(parents=True, exist_ok=True)
        self.log_path = log_path
        self._log = open(log_path, "ab")
        self.proc = subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=self._log, stderr=subprocess.STDOUT,
                                     start_new_session=True)

    @property
    def pid(self) -> int:
        return self.proc.pid

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def signal_group(self, sig: int) -> None:
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            pass

    def kill9(self) -> None:
        """SIGKILL the whole process group (main process and pool children), no cleanup."""
        self.signal_group(signal.SIGKILL)
        self.proc.wait(10)

    def stop(self, timeout: float = 15.0) -> None:
        if self.alive():
            self.signal_group(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill9()
        self._log.close()


class Worker(Process):
    def __init__(self, senv: ServiceEnv, name: str, concurrency: int = 1, queues: str = "interactive,batch",
                 **extra_env: str):
        cmd = [sys.executable, "-m", "celery", "-A", "worker.celery_app", "worker", "-Q", queues,
               "-c", str(concurrency), "-n", f"{name}@%h", "--loglevel", "INFO",
               "--without-gossip", "--without-mingle"]
        super().__init__(cmd, senv.env(**extra_env), senv.data_dir.parent / f"worker-{name}.log")

    def wait_ready(self, timeout: float = 120.0) -> "Worker":
        wait_until(lambda: " ready." in self.log() or not self.alive(), timeout, what="worker ready")
        assert self.alive(), f"worker exited:\n{self.log()[-3000:]}"
        return self


class ApiServer(Process):
    """``dualrotor serve --no-worker`` on a free port; ``url`` is its base URL."""

    def __init__(self, senv: ServiceEnv, port: int | None = None, with_worker: bool = False,
                 **extra_env: str):
        self.port = port or free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        cmd = [sys.executable, "-m", "dualrotor.cli", "serve", "--port", str(self.port)]
        if not with_worker:
            cmd.append("--no-worker")
        else:
            cmd += ["--concurrency", "1"]
        super().__init__(cmd, senv.env(**extra_env), senv.data_dir.parent / f"api-{self.port}.log")

    def wait_ready(self, timeout: float = 60.0) -> "ApiServer":
        def up():
            if not self.alive():
                return True
            try:
                return httpx.get(f"{self.url}/api/v1/health", timeout=2).status_code == 200
            except httpx.HTTPError:
                return False

        wait_until(up, timeout, what="API health")
        assert self.alive(), f"API exited:\n{self.log()[-3000:]}"
        return self

    def stop_checked(self, forbidden: tuple[str, ...] = ("internal error", "Traceback")) -> None:
        """Stop, then fail if the log holds any of ``forbidden`` (a 500 or an uncaught error)."""
        log = self.log()
        self.stop()
        for text in forbidden:
            assert text not in log, log[-5000:]

    def stop(self, timeout: float = 30.0) -> None:
        # SIGINT is Ctrl-C: uvicorn shuts down, then serve stops its worker
        if self.alive():
            self.signal_group(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill9()
        self._log.close()


@contextlib.contextmanager
def live_api(senv: ServiceEnv, worker_name: str, concurrency: int = 1, timeout: float = 60.0):
    """A worker and an API server on ``senv``, and an httpx client on the API's ``/api/v1``;
    stopped afterwards, failing if the API logged an internal error."""
    worker = Worker(senv, worker_name, concurrency=concurrency).wait_ready()
    api = ApiServer(senv).wait_ready()
    client = httpx.Client(base_url=f"{api.url}/api/v1", timeout=timeout)
    try:
        yield client
    finally:
        client.close()
        api.stop_checked()
        worker.stop()


def add_calibration_diagnosis(store: Store, job_id: str):
    """A diagnosis row whose state lists ``job_id`` as its calibration run (the layout
    services.diagnosis writes), of a measurement row without arrays."""
    m = store.add_measurement("rig", b"", {}, 200.0, 240.0, 5000.0, 4096, ["HP_turbine_disc.x"], {})
    return store.add_diagnosis(m.id, {}, {"stage": "calibrating",
                                          "calibration": [{"e_L": 1e-5, "e_H": 1e-5, "job_id": job_id}]})


class Deployment:
    """This process's view of a deployment: its settings, store and Celery app."""

    def __init__(self, senv, monkeypatch, **extra_env: str):
        self.senv = senv
        self.extra_env = extra_env
        env = senv.env(**extra_env)
        for key in ("REDIS_URL", "DATABASE_URL"):
            monkeypatch.delenv(key, raising=False)
        for key, value in env.items():
            if key in ("REDIS_URL", "DATABASE_URL") or key.startswith("DUALROTOR_"):
                monkeypatch.setenv(key, value)
        self.settings = Settings()
        self.settings.data_dir.mkdir(parents=True, exist_ok=True)
        monkeypatch.setattr(dispatch, "_sending_app", dispatch.make_app(self.settings))
        self.store = Store(self.settings.store_url)
        self.store.create_schema()
        self.workers: list[Worker] = []

    def worker(self, name: str, concurrency: int = 1, **extra_env: str) -> Worker:
        w = Worker(self.senv, name, concurrency, **{**self.extra_env, **extra_env}).wait_ready()
        self.workers.append(w)
        return w

    def job(self, job_id: str) -> Job:
        return self.store.get_job(job_id)

    def wait_final(self, job_id: str, timeout: float = 120.0) -> Job:
        return wait_until(lambda: (j := self.job(job_id)).status in (SUCCEEDED, FAILED) and j,
                          timeout, what=f"job {job_id} to finish")

    def n_results(self, job_id: str) -> int:
        with self.store.session() as s:
            return s.scalar(select(func.count()).select_from(Result).where(Result.job_id == job_id))

    def close(self) -> None:
        for w in self.workers:
            w.stop()
        dispatch.sending_app().close()
        self.store.engine.dispose()
