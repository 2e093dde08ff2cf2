"""A PostgreSQL restart mid-sweep: a private cluster (initdb and pg_ctl on a free
port in a temporary folder) stopped at once (``-m immediate``: a crash, no clean shutdown)
while a sweep runs, started again a few seconds later: the worker's store errors are retried,
the API answers 503 meanwhile, and every point ends stored exactly once.  Real API, worker,
Redis and PostgreSQL processes."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time

import httpx
import pytest
from sqlalchemy import func, select

from deployments import ApiServer, Deployment, ServiceEnv, fresh_redis_url, free_port, wait_until
from services.store import SUCCEEDED, Result

SHORT = {"simulation.duration": 0.4, "simulation.discard": 0.1, "simulation.sample_rate": 2000.0}
POINTS = 12


def _as_postgres(cmd: list[str]) -> list[str]:
    """PostgreSQL refuses to run as root: as root, run its tools as the postgres user."""
    return ["runuser", "-u", "postgres", "--", *cmd] if os.geteuid() == 0 else cmd


class PrivatePostgres:
    def __init__(self):
        if shutil.which("initdb") is None or shutil.which("pg_ctl") is None:
            pytest.fail("initdb and pg_ctl are needed (PostgreSQL server binaries)")
        self.dir = tempfile.mkdtemp(prefix="dualrotor-pg-")
        if os.geteuid() == 0:
            shutil.chown(self.dir, "postgres", "postgres")
        self.data, self.port = os.path.join(self.dir, "data"), free_port()
        subprocess.run(_as_postgres(["initdb", "-D", self.data, "-A", "trust", "-U", "postgres"]), check=True,
                       capture_output=True)
        self.start()

    @property
    def url(self) -> str:
        return f"postgresql+psycopg://postgres@127.0.0.1:{self.port}/postgres"

    def ctl(self, *args: str) -> None:
        subprocess.run(_as_postgres(["pg_ctl", "-D", self.data, *args]), check=True, capture_output=True,
                       timeout=60)

    def start(self) -> None:
        self.ctl("-o", f"-p {self.port} -k {self.dir} -c listen_addresses=127.0.0.1",
                 "-l", os.path.join(self.dir, "log"), "-w", "start")

    def crash(self) -> None:
        self.ctl("-m", "immediate", "-w", "stop")

    def remove(self) -> None:
        subprocess.run(_as_postgres(["pg_ctl", "-D", self.data, "-m", "immediate", "stop"]), capture_output=True)
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture
def private_postgres():
    pg = PrivatePostgres()
    yield pg
    pg.remove()


def test_a_postgres_restart_mid_sweep_stores_every_point_once(private_postgres, tmp_path, monkeypatch):
    senv = ServiceEnv("redis+postgres", tmp_path / "data", {"REDIS_URL": fresh_redis_url(),
                                                            "DATABASE_URL": private_postgres.url})
    d = Deployment(senv, monkeypatch, DUALROTOR_RECOVERY_INTERVAL="2")
    api = ApiServer(senv, **d.extra_env).wait_ready()
    try:
        d.worker("w")
        r = httpx.post(f"{api.url}/api/v1/sweeps", json={
            "preset": "paper", "overrides": SHORT,
            "axes": [{"path": "operating.omega_L", "values": [200.0 + 5 * i for i in range(POINTS)]}]}, timeout=30)
        sweep_id = r.json()["id"]

        def counts():
            r = httpx.get(f"{api.url}/api/v1/sweeps/{sweep_id}", timeout=30)
            return r.json()["counts"] if r.status_code == 200 else None

        wait_until(lambda: (c := counts()) and c[SUCCEEDED] >= 2, 180, what="two points done")
        private_postgres.crash()
        assert httpx.get(f"{api.url}/api/v1/sweeps/{sweep_id}", timeout=30).status_code == 503
        time.sleep(3)
        private_postgres.start()
        t0 = time.monotonic()
        wait_until(lambda: (c := counts()) and c[SUCCEEDED] == POINTS, 300, what="every point after the restart")
        print(f"\npostgres restart: {POINTS} points done {time.monotonic() - t0:.1f} s after it came back")
        points = httpx.get(f"{api.url}/api/v1/sweeps/{sweep_id}", timeout=30).json()["points"]
        job_ids = {p["job_id"] for p in points}
        assert len(job_ids) == POINTS and all(d.n_results(j) == 1 for j in job_ids)
        with d.store.session() as s:
            assert s.scalar(select(func.count()).select_from(Result)) == POINTS
    finally:
        api.stop_checked(forbidden=("internal error",))
        d.close()
