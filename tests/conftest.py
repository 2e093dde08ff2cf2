"""Shared fixtures: each test deployment is real (embedded SQLite broker and store, or the
machine's Redis and a fresh PostgreSQL database)."""

from __future__ import annotations

import os
import tempfile

import pytest

# in-process code that reads the settings (the API under TestClient) gets a data directory
# of its own, never the user's
os.environ.setdefault("DUALROTOR_DATA_DIR", tempfile.mkdtemp(prefix="dualrotor-tests-"))

from deployments import drop_postgres_database, embedded_env, redis_postgres_env  # noqa: E402


DEPLOYMENTS = ["embedded", "redis+postgres"]


def _deployment(kind, path):
    if kind == "embedded":
        yield embedded_env(path)
        return
    senv, db_name = redis_postgres_env(path)
    yield senv
    drop_postgres_database(db_name)


@pytest.fixture(params=DEPLOYMENTS)
def service_env(request, tmp_path):
    """Both deployments the service supports."""
    yield from _deployment(request.param, tmp_path)


@pytest.fixture(scope="module", params=DEPLOYMENTS)
def module_service_env(request, tmp_path_factory):
    """Both deployments, one of each for all the tests of a module (they share its jobs)."""
    yield from _deployment(request.param, tmp_path_factory.mktemp("deployment"))


@pytest.fixture
def redis_postgres(tmp_path):
    senv, db_name = redis_postgres_env(tmp_path)
    yield senv
    drop_postgres_database(db_name)
