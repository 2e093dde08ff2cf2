"""Recovery: send again what the broker may have lost, from the store's record of every job
and diagnosis.  The API runs :func:`recover` at its start and every
``DUALROTOR_RECOVERY_INTERVAL`` seconds.

Lost messages are found two ways.  The broker holds a marker set by the first recovery that
finds it missing: a key (:data:`BROKER_MARKER`) in Redis, a row in the embedded broker's SQLite
file (:func:`services.embedded_broker.mark_broker_file`).  When it is gone, the broker's data
was reset (a Redis restart without persistence, a flush, a deleted or replaced broker file)
and every queued job is sent again at once.  On any
broker, a job queued longer than ``DUALROTOR_REQUEUE_AFTER`` while no job runs at all is sent
again (its message is gone, or no worker is there: then one duplicate per that interval).
"""

from __future__ import annotations

import logging

from . import dispatch
from .diagnosis import stale_diagnoses
from .dispatch import BATCH
from .settings import Settings
from .store import RUNNING, Store, Study, Sweep

log = logging.getLogger(__name__)

#: a queued job whose message did not reach the broker this long ago is sent again [s]
UNSENT_GRACE_S = 5.0
#: the Redis key whose absence tells that the broker's data was reset
BROKER_MARKER = "dualrotor:broker-marker"


def broker_was_reset(settings: Settings) -> bool:
    """True when the broker lost its marker (and set it again now)."""
    if settings.embedded:
        from .embedded_broker import mark_broker_file

        return mark_broker_file(settings.broker_url.removeprefix("sqlite:///"))
    import redis

    client = redis.Redis.from_url(settings.redis_url, socket_connect_timeout=2.0, socket_timeout=2.0)
    try:
        return bool(client.set(BROKER_MARKER, "1", nx=True))
    finally:
        client.close()


def recover(store: Store, settings: Settings, at_start: bool = False) -> int:
    """Send again what the broker may have lost; returns the number of jobs re-sent.

    At start and after a broker reset: every queued job (a broker without persistence forgets
    its queue), every sweep and study not yet expanded, and running jobs whose heartbeat is
    stale (at start with the embedded broker, where this machine runs every worker, all
    running jobs).  Periodically: running jobs with a stale heartbeat, queued jobs whose
    message never reached the broker, and, while no job runs, jobs queued too long.
    Always: diagnoses in progress whose follow-up task stopped.  Duplicate messages are
    harmless: a job is claimed once, a diagnosis step is compare-and-set.
    """
    stale_diagnoses(store)
    reset = broker_was_reset(settings)
    if reset and not at_start:
        log.warning("the broker's data was reset: sending every queued job again")
    if at_start or reset:
        jobs = store.stale_jobs(settings.stale_after, include_running=at_start and settings.embedded)
        for sweep in store.unexpanded(Sweep):
            dispatch.send("sweep", sweep.id, sweep.queue)
        for study in store.unexpanded(Study):
            dispatch.send("study", study.id, BATCH)
    else:
        jobs = store.stale_running(settings.stale_after) + store.unsent_jobs(UNSENT_GRACE_S)
        if not store.counts().get(RUNNING):
            lost = [j for j in store.queued_before(settings.requeue_after) if j.id not in {k.id for k in jobs}]
            if lost:
                log.warning("%d jobs queued over %g s while none runs: sending them again", len(lost),
                            settings.requeue_after)
            jobs += lost
    for job in jobs:
        if job.status == RUNNING:
            log.warning("job %s: worker %s stopped answering; re-queued", job.id, job.worker)
        dispatch.send("simulate", job.id, job.queue, store.requeue(job.id))
        store.mark_sent([job.id])
    return len(jobs)


def release_node(store: Store, node: str) -> int:
    """Queue again the jobs running on worker ``node`` (a worker of that name has just
    started, so its predecessor is dead); returns how many."""
    jobs = store.running_on(node)
    for job in jobs:
        log.warning("job %s: its worker %s was restarted; re-queued", job.id, job.worker)
        dispatch.send("simulate", job.id, job.queue, store.requeue(job.id))
    store.mark_sent([job.id for job in jobs])
    return len(jobs)
