"""The Celery application: broker from the settings, reliability options, two queues.

``interactive`` takes single simulations and sweeps asked for by people waiting at a screen;
``batch`` takes overnight studies.  Workers listen to both with a strict priority order, so an
interactive job waits for at most one running batch task per worker process, not the study.

Reliability: tasks are acknowledged after they finish (``acks_late``), a task whose pool
process dies is re-queued (``task_reject_on_worker_lost``), each process reserves one task at
a time (prefetch 1), and Redis redelivers an unacknowledged task after the visibility timeout,
which the settings keep above the hard time limit.
"""

from __future__ import annotations

import os

from sim_core.blas import one_blas_thread

# numba kernels are single-threaded; one BLAS thread per process keeps N workers on N cores
# and is fork-safe (set before numpy is imported by the tasks)
one_blas_thread()
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from celery import Celery, signals  # noqa: E402
from kombu import Queue  # noqa: E402

from dualrotor.settings import Settings, get_settings  # noqa: E402

INTERACTIVE, BATCH = "interactive", "batch"
QUEUES = (INTERACTIVE, BATCH)


def make_app(settings: Settings | None = None) -> Celery:
    settings = settings or get_settings()
    if settings.embedded:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
    app = Celery("dualrotor", broker=settings.broker_url, include=["worker.tasks", "worker.diagnose"])
    if settings.embedded:
        app.conf.broker_transport = "worker.embedded_broker:Transport"
        transport = {}
    else:
        transport = {
            "visibility_timeout": settings.visibility_timeout,
            # consume queues in the listed order: interactive first
            "queue_order_strategy": "priority",
            # look for unacknowledged messages of dead workers every 10 s (the default
            # scans every 100 s); they are redelivered once older than the visibility timeout
            "unacked_restore_throttle": 1,
        }
    app.conf.update(
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        worker_prefetch_multiplier=1,
        task_time_limit=settings.task_time_limit,
        task_soft_time_limit=settings.task_soft_time_limit,
        broker_transport_options=transport,
        task_queues=[Queue(q) for q in QUEUES],
        task_default_queue=INTERACTIVE,
        task_ignore_result=True,            # results live in the store; tasks pass ids
        task_serializer="json",
        accept_content=["json"],
        broker_connection_retry_on_startup=True,
        worker_send_task_events=False,
        worker_concurrency=settings.concurrency,
        worker_hijack_root_logger=False,
    )
    return app


app = make_app()


@signals.worker_init.connect
def _warm_kernels(**_kwargs) -> None:
    """Load (or compile) the numba kernels once in the worker's main process: the pool
    processes are forked from it and inherit them, so no task pays for compilation."""
    from sim_core.simulate import warm_up

    warm_up()


@signals.worker_process_init.connect
def _fresh_connections(**_kwargs) -> None:
    """A forked pool process opens its own database connections (see store.get_store)."""
    from dualrotor.store import get_store

    get_store().engine.dispose(close=False)
