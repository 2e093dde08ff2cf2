"""The FastAPI application factory: store schema and job recovery at start, the API under
``/api/v1`` and the dashboard at ``/``."""

from __future__ import annotations

import logging
import threading
from contextlib import asynccontextmanager

from fastapi import FastAPI

from dualrotor.settings import Settings, get_settings
from dualrotor.store import get_store

log = logging.getLogger(__name__)


def _recovery_loop(settings: Settings, stop: threading.Event) -> None:
    from worker.submit import recover

    while not stop.wait(settings.recovery_interval):
        try:
            recover(get_store(), settings)
        except Exception:  # the loop must outlive a database or broker outage
            log.exception("job recovery failed; trying again in %s s", settings.recovery_interval)


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(_app: FastAPI):
        from worker.submit import recover

        store = get_store()
        store.create_schema()
        try:
            n = recover(store, settings, at_start=True)
            if n:
                log.warning("re-sent %d unfinished jobs", n)
        except Exception:
            log.exception("job recovery at start failed (broker down?); the recovery loop retries")
        stop = threading.Event()
        thread = threading.Thread(target=_recovery_loop, args=(settings, stop), daemon=True,
                                  name="job-recovery")
        thread.start()
        yield
        stop.set()

    app = FastAPI(title="dualrotor", version=__import__("sim_core").VERSION, lifespan=lifespan)

    @app.get("/api/v1/health")
    def health() -> dict:
        return {"status": "ok"}

    return app
