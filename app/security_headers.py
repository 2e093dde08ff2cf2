"""Browser hardening on every answer the app serves (the dashboard, its scripts, plotly.js,
the API documentation pages and their assets, ``/openapi.json``, the API and its errors).

* ``Content-Security-Policy``: everything from this server only; no inline script (the
  dashboard has none; plotly.js sets inline styles, hence ``style-src 'unsafe-inline'``), no
  plugins, no ``<base>``; ``frame-ancestors 'none'``.  A page that sets its own policy (the
  documentation pages: :mod:`app.docs_pages`) keeps it, with ``frame-ancestors`` added.
* ``X-Frame-Options: DENY`` (browsers without frame-ancestors), ``X-Content-Type-Options:
  nosniff``, ``Referrer-Policy: no-referrer`` (a result URL holds the job id) and
  ``Cross-Origin-Opener-Policy: same-origin``.
"""

from __future__ import annotations

from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

CONTENT_SECURITY_POLICY = ("default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
                           "img-src 'self' data: blob:; font-src 'self' data:; connect-src 'self'; "
                           "worker-src 'self' blob:; object-src 'none'; base-uri 'none'; form-action 'self'; "
                           "frame-ancestors 'none'")
HEADERS = {"X-Frame-Options": "DENY", "X-Content-Type-Options": "nosniff", "Referrer-Policy": "no-referrer",
           "Cross-Origin-Opener-Policy": "same-origin"}


class SecurityHeadersMiddleware:
    def __init__(self, app: ASGIApp):
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        await self.app(scope, receive, _hardened(send) if scope["type"] == "http" else send)


def _hardened(send: Send) -> Send:
    async def send_hardened(message: Message) -> None:
        if message["type"] == "http.response.start":
            headers = MutableHeaders(scope=message)
            policy = headers.get("content-security-policy")
            if policy is None:
                headers["Content-Security-Policy"] = CONTENT_SECURITY_POLICY
            elif "frame-ancestors" not in policy:
                headers["Content-Security-Policy"] = f"{policy}; frame-ancestors 'none'"
            for name, value in HEADERS.items():
                headers.setdefault(name, value)
        await send(message)

    return send_hardened
