"""Sending tasks: the Celery configuration (broker from the settings, reliability options,
two queues) and the one sender the services use, which sends a task by its name.

``interactive`` takes single simulations and sweeps asked for by people waiting at a screen;
``batch`` takes overnight studies.  Workers listen to both with a strict priority order, so an
interactive job waits for at most one running batch task per worker process, not the study.

Reliability: tasks are acknowledged after they finish (``acks_late``), a task whose pool
process dies is re-queued (``task_reject_on_worker_lost``), each process reserves one task at
a time (prefetch 1), and Redis redelivers an unacknowledged task after the visibility timeout,
which the settings keep above the hard time limit.

Importing this module builds nothing: the sending app is made at the first send, so the API
and the CLI import the services without a broker connection or a Celery app.
"""

from __future__ import annotations

import threading
from celery import Celery
from kombu import Queue

from .settings import Settings, get_settings

INTERACTIVE, BATCH = "interactive", "batch"
QUEUES = (INTERACTIVE, BATCH)


def make_app(settings: Settings | None = None, include: tuple[str, ...] = ()) -> Celery:
    """A Celery app configured for this deployment: the worker's (``include`` names its task
    modules) and the sender's (no tasks: it sends by name)."""
    settings = settings or get_settings()
    if settings.embedded:
        settings.data_dir.mkdir(parents=True, exist_ok=True)
    app = Celery("dualrotor", broker=settings.broker_url, include=list(include))
    if settings.embedded:
        app.conf.broker_transport = "services.embedded_broker:Transport"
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


_sending_app: Celery | None = None
_sending_lock = threading.Lock()


def sending_app() -> Celery:
    """This process's Celery app for sending (and pinging workers), built at first use."""
    global _sending_app
    with _sending_lock:
        if _sending_app is None:
            _sending_app = make_app()
        return _sending_app


def send(name: str, arg: str, queue: str, task_id: str | None = None, countdown: float | None = None) -> None:
    """Queue the task ``dualrotor.<name>`` with one id argument (the services never import
    the tasks, so neither the numerics nor the worker's app)."""
    sending_app().send_task(f"dualrotor.{name}", args=(arg,), queue=queue, task_id=task_id, countdown=countdown)
