"""The API under ``/api/v1``, one module per resource; every route but the health check
sits behind the bearer-token check (:mod:`app.auth`)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request
from fastapi.routing import APIRoute

from .. import examples as ex
from ..auth import may_see_details, require_token
from ..common import API
from ..health import brief, monitor_of
from ..schemas import HealthBrief, HealthOut
from . import analysis, diagnoses, measurements, presets, simulations, stations, studies, sweeps, tables, unbalance
from .responses import BAD_REQUEST, COMMON, TOO_LARGE, UNSUPPORTED_BODY


def api_router() -> APIRouter:
    api = APIRouter(prefix=API)

    @api.get("/health", response_model=HealthOut | HealthBrief, tags=["service"], summary="Health of the service",
             responses={200: ex.answer(ex.HEALTH), **BAD_REQUEST, **TOO_LARGE})
    def get_health(request: Request) -> dict:
        """The API, the database, the broker and the workers, each with its status, as a
        background check saw them at most a few seconds ago (`checked_s_ago`); always 200
        (read `status`: `ok` or `degraded`) and answered at once.  No token needed; when the
        server sets tokens, a request without a valid one gets `status` and `auth` only."""
        answer = monitor_of(request.app).latest()
        return answer if may_see_details(request) else brief(answer)

    protected = APIRouter(dependencies=[Depends(require_token)], responses=COMMON)
    for module in (presets, stations, simulations, sweeps, studies, tables, analysis, unbalance, measurements, diagnoses):
        for route in module.router.routes:      # the operations whose body FastAPI reads as JSON
            if isinstance(route, APIRoute) and route.body_field is not None:
                route.responses.update(UNSUPPORTED_BODY)
        protected.include_router(module.router)
    api.include_router(protected)
    return api
