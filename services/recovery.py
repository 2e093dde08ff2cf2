"""Recovery: send again what the broker may have lost, from the store's record of every job
and diagnosis.  The API runs :func:`recover` at its start and every
``DUALROTOR_RECOVERY_INTERVAL`` seconds.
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


def recover(store: Store, settings: Settings, at_start: bool = False) -> int:
    """Send again what the broker may have lost; returns the number of jobs re-sent.

    At start: every queued job (a broker without persistence forgets its queue), every sweep
    and study not yet expanded, and running jobs whose heartbeat is stale (with the embedded
    broker, where this machine runs every worker, all running jobs).  Periodically: running
    jobs with a stale heartbeat, and queued jobs whose message never reached the broker.
    Always: diagnoses in progress whose follow-up task stopped.  Duplicate messages are
    harmless: a job is claimed once, a diagnosis step is compare-and-set.
    """
    stale_diagnoses(store)
    if at_start:
        jobs = store.stale_jobs(settings.stale_after, include_running=settings.embedded)
        for sweep in store.unexpanded(Sweep):
            dispatch.send("sweep", sweep.id, sweep.queue)
        for study in store.unexpanded(Study):
            dispatch.send("study", study.id, BATCH)
    else:
        jobs = store.stale_running(settings.stale_after) + store.unsent_jobs(UNSENT_GRACE_S)
    for job in jobs:
        if job.status == RUNNING:
            log.warning("job %s: worker %s stopped answering; re-queued", job.id, job.worker)
        dispatch.send("simulate", job.id, job.queue, store.requeue(job.id))
        store.mark_sent([job.id])
    return len(jobs)
