"""The API under ``/api/v1``, one module per resource; every route but the health check
sits behind the bearer-token check (:mod:`app.auth`)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request

from .. import examples as ex
from ..auth import require_token
from ..common import API, settings_of
from ..health import health
from ..schemas import HealthOut
from . import analysis, diagnoses, measurements, presets, simulations, stations, studies, sweeps
from .responses import BAD_REQUEST, COMMON, TOO_LARGE


def api_router() -> APIRouter:
    api = APIRouter(prefix=API)

    @api.get("/health", response_model=HealthOut, tags=["service"], summary="Health of the service",
             responses={200: ex.answer(ex.HEALTH), **BAD_REQUEST, **TOO_LARGE})
    def get_health(request: Request) -> dict:
        """The API, the database, the broker and the workers, each with its status; always
        200 (read `status`: `ok` or `degraded`), answered within 2 s.  No token needed."""
        return health(settings_of(request))

    protected = APIRouter(dependencies=[Depends(require_token)], responses=COMMON)
    for module in (presets, stations, simulations, sweeps, studies, analysis, measurements, diagnoses):
        protected.include_router(module.router)
    api.include_router(protected)
    return api
