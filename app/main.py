"""The FastAPI application factory: store schema and job recovery at start, the API under
``/api/v1`` and the dashboard at ``/``."""

from __future__ import annotations

import logging
import pathlib
import threading
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.middleware.cors import CORSMiddleware
from fastapi.responses import FileResponse, RedirectResponse
from fastapi.staticfiles import StaticFiles
from starlette.routing import Match, Mount
from starlette.types import Scope

from services.outages import TRANSIENT
from services.recovery import recover
from services.settings import Settings, get_settings
from services.store import get_store

from .docs_pages import mount_api_docs
from .health import monitor_of
from .security_headers import SecurityHeadersMiddleware
from .storable import StorableTextMiddleware
from .errors import BodyLimitMiddleware, install_handlers
from .routes import api_router

#: the dashboard, served at ``/`` when it has an index.html
FRONTEND_DIR = pathlib.Path(__file__).resolve().parent.parent / "frontend"

DESCRIPTION = """Simulate a dual-rotor aero-engine (LP and HP rotors, ball bearings, pedestal
looseness, blade-casing rub) and read the signatures a vibration analyst reads.

* Scenarios are JSON in SI units, given in full (`scenario`) or as a `preset` plus dotted-path
  `overrides` (`{"operating.omega_L": 250}`); every field's bounds and unit are in the schema.
* `POST /api/v1/simulations` queues a job (202 + `Location`); poll it, then read its result.
  The same scenario is computed once.  Sweeps and studies fan out into jobs.
* Errors: 422 with the field path (`loc`) and the bound, or the service limit
  (`DUALROTOR_MAX_*`) that was exceeded; 409 while a result is not ready; 404 for unknown ids.
* When the server sets `DUALROTOR_API_TOKENS`, send `Authorization: Bearer <token>`.
"""

log = logging.getLogger(__name__)


def _recovery_loop(settings: Settings, stop: threading.Event) -> None:
    while not stop.wait(settings.recovery_interval):
        try:
            recover(get_store(), settings)
        except TRANSIENT as exc:  # the loop outlives a database or broker outage: one line for it
            log.warning("job recovery met an outage (%s: %s); trying again in %s s",
                        type(exc).__name__, exc, settings.recovery_interval)
        except Exception:
            log.exception("job recovery failed; trying again in %s s", settings.recovery_interval)


def create_app(settings: Settings | None = None, frontend_dir: pathlib.Path = FRONTEND_DIR) -> FastAPI:
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        monitor = monitor_of(app)
        store = get_store()
        store.create_schema()
        try:
            n = recover(store, settings, at_start=True)
            if n:
                log.warning("re-sent %d unfinished jobs", n)
        except TRANSIENT as exc:
            log.warning("job recovery at start met an outage (%s: %s); the recovery loop retries",
                        type(exc).__name__, exc)
        except Exception:
            log.exception("job recovery at start failed (broker down?); the recovery loop retries")
        stop = threading.Event()
        thread = threading.Thread(target=_recovery_loop, args=(settings, stop), daemon=True,
                                  name="job-recovery")
        thread.start()
        yield
        stop.set()
        monitor.stopped.set()

    app = FastAPI(title="dualrotor", version=__import__("sim_core").VERSION, lifespan=lifespan,
                  description=DESCRIPTION, docs_url=None, redoc_url=None)
    app.state.settings = settings
    install_handlers(app)
    app.include_router(api_router())
    app.add_middleware(StorableTextMiddleware)
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_body_bytes)
    app.add_middleware(SecurityHeadersMiddleware)
    origins = [o.strip() for o in settings.cors_origins.split(",") if o.strip()]
    if origins:       # off by default; the outermost layer, so that errors carry the headers too
        app.add_middleware(CORSMiddleware, allow_origins=origins, allow_methods=["GET", "POST"],
                           allow_headers=["Authorization", "Content-Type"], expose_headers=["Location"])
    mount_api_docs(app)
    mount_frontend(app, frontend_dir)
    document_limits(app, settings)
    return app


def document_limits(app: FastAPI, settings: Settings) -> None:
    """Put the deployment's limits into the OpenAPI document as bounds, so that the document
    (and the dashboard's forms, which read their bounds from it) tells exactly which
    ``max_points``, ``n_speeds`` and simulated duration this server takes; the samples limit,
    a product of three fields, is stated in the sample rate's description."""
    generate = app.openapi

    def integer_bound(schema: dict, maximum: int) -> None:
        for option in schema.get("anyOf", [schema]):
            if option.get("type") == "integer":
                option["maximum"] = min(option.get("maximum", maximum), maximum)

    def with_limit(field: dict, text: str) -> None:
        """``text`` added to the description before its trailing ``[unit]``."""
        description, unit = field["description"].rsplit(" [", 1)
        field["description"] = f"{description}; {text} [{unit}"

    def simulation_limits(simulation: dict) -> None:
        duration, rate = simulation["properties"]["duration"], simulation["properties"]["sample_rate"]
        duration["maximum"] = min(duration["maximum"], settings.max_duration)
        with_limit(duration, f"at most {settings.max_duration:g} s on this server (DUALROTOR_MAX_DURATION)")
        with_limit(rate, f"this server keeps at most {settings.max_samples:,} samples per channel, "
                         "(duration - discard) x sample_rate (DUALROTOR_MAX_SAMPLES)")

    def openapi() -> dict:
        if app.openapi_schema is None:
            document = generate()
            for operations in document["paths"].values():
                for operation in operations.values():
                    for parameter in operation.get("parameters", []):
                        if parameter["name"] == "max_points":
                            integer_bound(parameter["schema"], settings.max_channel_points)
            for name, model in document["components"]["schemas"].items():
                if name.startswith("CampbellRequest"):
                    integer_bound(model["properties"]["n_speeds"], settings.max_campbell_speeds)
            simulation_limits(document["components"]["schemas"]["Simulation"])
        return app.openapi_schema

    app.openapi = openapi


class FrontendMount(Mount):
    """The dashboard at ``/``, never for ``/api/...``: there a known path asked with another
    method stays a 405 and an unknown one a JSON 404 (a catch-all mount would answer both
    with the static files' 404)."""

    def matches(self, scope: Scope) -> tuple[Match, Scope]:
        if scope.get("path", "").startswith("/api/"):
            return Match.NONE, {}
        return super().matches(scope)


def mount_frontend(app: FastAPI, frontend: pathlib.Path) -> None:
    """plotly.js at ``/static/plotly.min.js`` (from the installed plotly package) and the
    dashboard at ``/`` when ``frontend`` holds an index.html (else ``/`` shows the API docs)."""
    import plotly

    plotly_js = pathlib.Path(plotly.__file__).parent / "package_data" / "plotly.min.js"

    @app.get("/static/plotly.min.js", include_in_schema=False)
    def plotly_min_js() -> FileResponse:
        return FileResponse(plotly_js, media_type="text/javascript")

    if (frontend / "index.html").is_file():
        app.router.routes.append(FrontendMount("/", app=StaticFiles(directory=frontend, html=True), name="frontend"))
    else:
        @app.get("/", include_in_schema=False)
        def root() -> RedirectResponse:
            return RedirectResponse("/docs")
