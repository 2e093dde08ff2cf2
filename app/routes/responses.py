"""The error answers each route documents (with an example), so the OpenAPI lists every
status a client can meet."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from .. import examples as ex


class Error(BaseModel):
    detail: str


class NotReady(Error):
    status: str = Field(..., description="the job's status")
    progress: float
    error: str | None


class Unavailable(Error):
    part: str = Field(..., description="'database' or 'broker'")


def _r(model: type[BaseModel], description: str, example: Any) -> dict[str, Any]:
    return {"model": model, "description": description, "content": {"application/json": {"example": example}}}


UNAUTHORIZED = {401: _r(Error, "Missing or invalid bearer token (only when DUALROTOR_API_TOKENS is set)",
                        ex.UNAUTHORIZED)}
UNAVAILABLE = {503: _r(Unavailable, "The database or the broker is not reachable", ex.UNAVAILABLE)}
NOT_FOUND = {404: _r(Error, "Unknown id", ex.NOT_FOUND)}
RUNUP_CONFLICT = {409: _r(Error, "The measurement is not varying-speed, or the diagnosis has no finished ranking",
                          {"detail": "diagnosis 5e1d has no finished ranking (its status is running)"})}
NOT_READY = {409: _r(NotReady, "The simulation has not succeeded (yet): its status is given", ex.NOT_READY)}
TOO_LARGE = {413: _r(Error, "Request body over DUALROTOR_MAX_BODY_BYTES", ex.TOO_LARGE)}
UNSUPPORTED_BODY = {415: _r(Error, "The body of an operation taking JSON was sent without "
                              "'Content-Type: application/json'",
                              {"detail": "the body must be JSON sent with 'Content-Type: application/json' "
                                         "(this request has Content-Type 'text/plain')"})}
BAD_REQUEST = {400: _r(Error, "Malformed request (e.g. an invalid Content-Length)",
                       {"detail": "invalid Content-Length header"})}

#: every route under the token check
COMMON = {**UNAUTHORIZED, **UNAVAILABLE, **BAD_REQUEST, **TOO_LARGE}
