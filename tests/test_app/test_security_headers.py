"""Browser hardening: every page and asset the app serves carries the
content security policy (frame-ancestors 'none'), X-Frame-Options, nosniff and the referrer
policy; the documentation pages keep their own policy, with frame-ancestors.  A real API
process on both deployments (the dashboard under this policy: tests/test_frontend/test_dashboard.py)."""

from __future__ import annotations

import httpx
import pytest

from deployments import ApiServer

SERVED = ["/", "/index.html", "/js/main.js", "/js/api.js", "/static/plotly.min.js", "/docs", "/redoc",
          "/docs/oauth2-redirect", "/static/api-docs/swagger-ui-bundle.js", "/openapi.json", "/api/v1/health",
          "/api/v1/presets", "/api/v1/simulations/nope", "/nope.js"]


@pytest.fixture(scope="module")
def api(module_service_env):
    server = ApiServer(module_service_env).wait_ready()
    yield server
    server.stop_checked()


@pytest.mark.parametrize("path", SERVED)
def test_every_answer_is_hardened(api, path):
    r = httpx.get(api.url + path, timeout=30)
    assert r.status_code in (200, 404), (path, r.status_code)
    policy = r.headers["content-security-policy"]
    assert "frame-ancestors 'none'" in policy and "default-src 'self'" in policy
    assert r.headers["x-frame-options"] == "DENY"
    assert r.headers["x-content-type-options"] == "nosniff"
    assert r.headers["referrer-policy"] == "no-referrer"
    if path in ("/", "/index.html", "/js/main.js"):
        assert "script-src 'self';" in policy, "the dashboard runs no inline script"
