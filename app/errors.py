"""Error answers: every error is JSON with a ``detail``; validation errors (FastAPI's own and
the scenario format's) are 422 ``{"detail": [{"loc": [...], "msg": ..., "type": ...}]}``.

* :class:`ApiError` carries a status and extra fields (a 409 names the job's ``status``).
* :func:`scenario_error` turns a :class:`~sim_core.scenario.ScenarioError` (overrides,
  cross-field rules, service limits) into FastAPI's validation error, at request paths.
* :class:`BodyLimitMiddleware` answers 413 for a body over ``max_body_bytes``, by its
  Content-Length or by the bytes actually streamed.
* A store or broker that cannot be reached is a 503; any other exception is a defect: it is
  logged with an id and answered 500 with that id (tests make sure no request causes one).
"""

from __future__ import annotations

import logging
import math
import re
import uuid
from collections.abc import Iterable, Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import compile_path
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from sim_core.scenario import ScenarioError

log = logging.getLogger("app")

Loc = tuple[str | int, ...]


class ApiError(Exception):
    """An answer other than 2xx: ``{"detail": detail, **extra}`` with HTTP status ``code``."""

    def __init__(self, code: int, detail: str, headers: dict[str, str] | None = None, **extra: Any):
        super().__init__(detail)
        self.code, self.detail, self.headers, self.extra = code, detail, headers, extra


def not_found(kind: str, key: str) -> ApiError:
    return ApiError(404, f"no {kind} '{key}'")


# ------------------------------------------------------------------ validation errors
def _loc(path: str) -> list[str | int]:
    return [int(p) if p.isdigit() else p for p in path.split(".")]


def validation_error(errors: Iterable[tuple[Loc, str, str]]) -> RequestValidationError:
    """A RequestValidationError from (loc, message, type) triples."""
    return RequestValidationError([{"loc": tuple(loc), "msg": msg, "type": typ} for loc, msg, typ in errors])


_SWEEP_PATH = re.compile(r"^(axes\.\d+\.values\.\d+)((?:, axes\.\d+\.values\.\d+)*) \((.*)\)$")


def scenario_error(exc: ScenarioError, base: Loc, source: str, overrides: Sequence[str] = (),
                   typ: str = "value_error") -> RequestValidationError:
    """Map ScenarioError paths to request locations under ``base`` (e.g. ``("body",)``).

    ``source`` is ``"preset"`` (the scenario came from a preset: every field is reached
    through ``overrides``) or ``"scenario"`` (a path that was overridden points at the
    override, any other into ``scenario``).  Sweep paths (``axes.0.values.3 (operating.x)``)
    point at the axis value and keep the scenario path in the message.
    """
    errors = []
    for path, msg in exc.errors:
        sweep = _SWEEP_PATH.match(path)
        if sweep:
            first, more, inner = sweep.groups()
            errors.append((base + tuple(_loc(first)), f"{first}{more}: {inner}: {msg}", typ))
        elif path in overrides or source == "preset":
            errors.append((base + ("overrides", path), msg, typ))
        else:
            errors.append((base + ("scenario", *_loc(path)), msg, typ))
    return validation_error(errors)


def _json_safe(value: Any) -> Any:
    """Echoed inputs may hold NaN/Infinity (JSON can't): they are returned as strings."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    if isinstance(value, (bytes, bytearray)):     # never a bytes repr in an answer
        return f"<{len(value)} bytes>"
    return str(value)


def _validation_errors(exc: RequestValidationError) -> list[dict[str, Any]]:
    out = []
    for e in exc.errors():
        item = {"loc": list(e.get("loc", ())), "msg": str(e.get("msg", "")), "type": str(e.get("type", ""))}
        if "input" in e:
            item["input"] = _json_safe(e["input"])
        if e.get("ctx"):
            item["ctx"] = _json_safe(e["ctx"])
        out.append(item)
    return out


def _body_not_json(exc: RequestValidationError) -> bool:
    """FastAPI hands a JSON route the raw bytes of a body whose Content-Type is not JSON
    (or absent): such a body was never read as JSON, whatever it holds."""
    return any(tuple(e.get("loc", ())) == ("body",) and isinstance(e.get("input"), (bytes, bytearray))
               for e in exc.errors())


def _unsupported_body(request: Request) -> JSONResponse:
    kind = request.headers.get("content-type")
    given = f"Content-Type '{kind[:100]}'" if kind else "no Content-Type"
    return JSONResponse({"detail": f"the body must be JSON sent with 'Content-Type: application/json' "
                                   f"(this request has {given})"},
                        status_code=415, headers={"Accept-Post": "application/json"})


# ------------------------------------------------------------------ handlers
def _allowed_methods(app: FastAPI, path: str) -> list[str]:
    """Methods the OpenAPI document lists for the path (all routes of it, not the first)."""
    table = getattr(app.state, "allowed_methods", None)
    if table is None:
        table = app.state.allowed_methods = [
            (compile_path(template)[0], [m.upper() for m in operations])
            for template, operations in app.openapi()["paths"].items()]
    return sorted({m for regex, methods in table if regex.match(path) for m in methods})


def install_handlers(app: FastAPI) -> None:
    from kombu.exceptions import OperationalError as BrokerError
    from redis.exceptions import ConnectionError as RedisConnectionError
    from redis.exceptions import TimeoutError as RedisTimeoutError
    from sqlalchemy.exc import InterfaceError, OperationalError

    @app.exception_handler(ApiError)
    async def _api_error(_request: Request, exc: ApiError) -> JSONResponse:
        return JSONResponse({"detail": exc.detail, **exc.extra}, status_code=exc.code, headers=exc.headers)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        headers = dict(exc.headers or {})
        if exc.status_code == 405:      # a path with GET and POST routes: Allow names both
            headers["Allow"] = ", ".join(_allowed_methods(request.app, request.url.path)) or headers.get("Allow", "")
        return JSONResponse({"detail": exc.detail}, status_code=exc.status_code, headers=headers)

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        if _body_not_json(exc):
            return _unsupported_body(request)
        return JSONResponse({"detail": _validation_errors(exc)}, status_code=422)

    async def _unavailable(_request: Request, exc: Exception) -> JSONResponse:
        log.error("service dependency unavailable: %s: %s", type(exc).__name__, exc)
        part = "database" if isinstance(exc, (OperationalError, InterfaceError)) else "broker"
        return JSONResponse({"detail": f"the {part} is not reachable; try again later", "part": part},
                            status_code=503, headers={"Retry-After": "10"})

    # connection failures only: other database errors are defects (500)
    for cls in (OperationalError, InterfaceError, BrokerError, RedisConnectionError, RedisTimeoutError):
        app.add_exception_handler(cls, _unavailable)

    @app.exception_handler(Exception)
    async def _defect(request: Request, exc: Exception) -> JSONResponse:
        error_id = uuid.uuid4().hex[:12]
        log.error("internal error %s on %s %s", error_id, request.method, request.url.path, exc_info=exc)
        return JSONResponse({"detail": "internal error (a defect: please report it with the error id)",
                             "error_id": error_id}, status_code=500)


# ------------------------------------------------------------------ body size
class BodyLimitMiddleware:
    """413 for a request body over ``max_bytes``: refused by its Content-Length before
    reading, or while reading a streamed (chunked) body; the app then sees the buffered body."""

    def __init__(self, app: ASGIApp, max_bytes: int):
        self.app, self.max_bytes = app, max_bytes

    async def _refuse(self, send: Send, status: int, detail: str) -> None:
        await JSONResponse({"detail": detail}, status_code=status, headers={"Connection": "close"})(
            {"type": "http"}, _no_receive, send)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        too_large = (f"request body over {self.max_bytes} bytes (limit DUALROTOR_MAX_BODY_BYTES)")
        length = dict(scope.get("headers") or []).get(b"content-length")
        if length is not None:
            try:
                declared = int(length)
            except ValueError:
                await self._refuse(send, 400, "invalid Content-Length header")
                return
            if declared > self.max_bytes:
                await self._refuse(send, 413, too_large)
                return
        chunks, size, more = [], 0, True
        while more:
            message = await receive()
            if message["type"] != "http.request":       # client went away
                return
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_bytes:
                await self._refuse(send, 413, too_large)
                return
            chunks.append(chunk)
            more = message.get("more_body", False)
        await self.app(scope, replaying(b"".join(chunks), receive), send)


def replaying(body: bytes, receive: Receive) -> Receive:
    """A ``receive`` that gives the buffered ``body`` first, then the client's messages."""
    delivered = False

    async def replay() -> Message:
        nonlocal delivered
        if not delivered:
            delivered = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay


async def _no_receive() -> Message:  # pragma: no cover - a response never reads
    return {"type": "http.disconnect"}
