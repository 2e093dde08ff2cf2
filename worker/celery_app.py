"""The worker's Celery application (configured by :func:`services.dispatch.make_app`), its
process set-up and the one retry policy of its tasks.

Importing this module is what makes a process a worker: it pins the numeric libraries to one
thread and builds the app; the API and the services never import it.
"""

from __future__ import annotations

import os
import signal

from sim_core.blas import one_blas_thread

# numba kernels are single-threaded; one BLAS thread per process keeps N workers on N cores
# and is fork-safe (set before numpy is imported by the tasks)
one_blas_thread()
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from celery import signals  # noqa: E402
from services.dispatch import make_app  # noqa: E402
from services.outages import TRANSIENT  # noqa: E402

from .lifeline import die_with_parent, supervisor_pid, watch_supervisor  # noqa: E402

#: a task meeting an outage (:data:`services.outages.TRANSIENT`) is retried with exponential backoff
RETRY = {"autoretry_for": TRANSIENT, "retry_backoff": 2, "retry_backoff_max": 120, "retry_jitter": True,
         "max_retries": 10}

app = make_app(include=("worker.tasks",))


@signals.worker_init.connect
def _warm_kernels(**_kwargs) -> None:
    """Load (or compile) the numba kernels once in the worker's main process: the pool
    processes are forked from it and inherit them, so no task pays for compilation."""
    from sim_core.simulate import warm_up

    watch_supervisor()
    warm_up()


@signals.worker_ready.connect
def _take_over_predecessor(sender, **_kwargs) -> None:
    """A worker restarted by ``serve`` has its predecessor's name: the jobs running under that
    name died with it and are queued again now, not after the stale-heartbeat delay."""
    if supervisor_pid() is None:
        return
    from services.recovery import release_node
    from services.store import get_store

    release_node(get_store(), sender.hostname)


@signals.worker_process_init.connect
def _fresh_connections(**_kwargs) -> None:
    """A forked pool process dies with its main process (no orphan keeps running, and beating
    for, a job the store should give to another worker) and opens its own database
    connections (see store.get_store)."""
    from services.store import get_store

    die_with_parent(signal.SIGKILL)

    get_store().engine.dispose(close=False)
