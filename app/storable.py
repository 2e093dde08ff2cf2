"""Text the store cannot keep is refused before any route sees it.

PostgreSQL's text and JSONB types hold no NUL character, and UTF-8 has no unpaired surrogate
(JSON can spell both: ``"\\u0000"``, ``"\\ud800"``); SQLite takes either, so without this
check one store answered 404 or 202 where the other failed with a 500.  Both stores now
answer alike: a path holding such a character names nothing (404), a query parameter or a
JSON body string holding one is a 422 at its location, and multipart form fields are checked
by the route that reads them (:func:`unstorable`).
"""

from __future__ import annotations

import json
from typing import Any
from urllib.parse import parse_qsl

from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Receive, Scope, Send

from .errors import replaying

MESSAGE = "holds a NUL character or an unpaired surrogate, which cannot be stored"
TYPE = "string_unstorable"


def unstorable(text: str) -> bool:
    if "\x00" in text:
        return True
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


def unstorable_paths(value: Any, loc: tuple[str | int, ...] = ()) -> list[tuple[str | int, ...]]:
    """Locations of the strings (object keys too) in a JSON value that cannot be stored."""
    if isinstance(value, str):
        return [loc] if unstorable(value) else []
    out = []
    if isinstance(value, dict):
        for key, item in value.items():
            out += [loc + (key,)] if unstorable(key) else unstorable_paths(item, loc + (key,))
    elif isinstance(value, list):
        for i, item in enumerate(value):
            out += unstorable_paths(item, loc + (i,))
    return out


def _error(locs: list[tuple[str | int, ...]]) -> JSONResponse:
    return JSONResponse({"detail": [{"loc": list(loc), "msg": MESSAGE, "type": TYPE} for loc in locs[:20]]},
                        status_code=422)


class StorableTextMiddleware:
    """404 for a path, 422 for a query parameter or JSON body string, the store cannot keep
    (inside the body limit's middleware, which has buffered the body)."""

    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        if unstorable(scope.get("path", "")):
            await JSONResponse({"detail": "no such resource (the path holds a NUL character)"},
                               status_code=404)(scope, receive, send)
            return
        query = scope.get("query_string", b"").decode("latin-1")
        bad = [("query", key) for key, value in parse_qsl(query, keep_blank_values=True)
               if unstorable(key) or unstorable(value)]
        if bad:
            await _error(bad)(scope, receive, send)
            return
        headers = dict(scope.get("headers") or [])
        if headers.get(b"content-type", b"").split(b";")[0].strip().lower() != b"application/json":
            await self.app(scope, receive, send)
            return
        message = await receive()
        body = message.get("body", b"")
        while message.get("more_body"):
            message = await receive()
            body += message.get("body", b"")
        try:
            bad = [("body", *loc) for loc in unstorable_paths(json.loads(body))]
        except (ValueError, RecursionError):     # not JSON: the route's own parser says so
            bad = []
        if bad:
            await _error(bad)(scope, receive, send)
            return
        await self.app(scope, replaying(body, receive), send)
