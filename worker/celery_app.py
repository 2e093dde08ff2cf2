"""The worker's Celery application (configured by :func:`services.dispatch.make_app`), its
process set-up and the one retry policy of its tasks.

Importing this module is what makes a process a worker: it pins the numeric libraries to one
thread and builds the app; the API and the services never import it.
"""

from __future__ import annotations

import os

from sim_core.blas import one_blas_thread

# numba kernels are single-threaded; one BLAS thread per process keeps N workers on N cores
# and is fork-safe (set before numpy is imported by the tasks)
one_blas_thread()
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from celery import signals  # noqa: E402
from kombu.exceptions import OperationalError as BrokerError  # noqa: E402
from redis.exceptions import ConnectionError as RedisConnectionError  # noqa: E402
from sqlalchemy.exc import DBAPIError, OperationalError  # noqa: E402

from services.dispatch import make_app  # noqa: E402

#: store or broker errors that pass: a task meeting one is retried with exponential backoff
TRANSIENT = (OperationalError, DBAPIError, BrokerError, RedisConnectionError, ConnectionError)
RETRY = {"autoretry_for": TRANSIENT, "retry_backoff": 2, "retry_backoff_max": 120, "retry_jitter": True,
         "max_retries": 10}

app = make_app(include=("worker.tasks",))


@signals.worker_init.connect
def _warm_kernels(**_kwargs) -> None:
    """Load (or compile) the numba kernels once in the worker's main process: the pool
    processes are forked from it and inherit them, so no task pays for compilation."""
    from sim_core.simulate import warm_up

    warm_up()


@signals.worker_process_init.connect
def _fresh_connections(**_kwargs) -> None:
    """A forked pool process opens its own database connections (see store.get_store)."""
    from services.store import get_store

    get_store().engine.dispose(close=False)
