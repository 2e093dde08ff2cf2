"""Bearer tokens and CORS on a live server: with DUALROTOR_API_TOKENS set, every /api route
but the health check answers 401 (with WWW-Authenticate) without a configured token; with it
unset, no token is needed (the validation tests' server).  CORS is on only for the origins
of DUALROTOR_CORS_ORIGINS."""

from __future__ import annotations

import re

import httpx
import pytest
from deployments import ApiServer, embedded_env

TOKENS = ("tok-alpha-0123456789", "tok-beta-9876543210")
ORIGIN = "http://dash.example"
SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 5000}


@pytest.fixture(scope="module")
def secured(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("api-auth")),
                    DUALROTOR_API_TOKENS=f" {TOKENS[0]}, {TOKENS[1]} ,", DUALROTOR_CORS_ORIGINS=ORIGIN).wait_ready()
    yield api
    api.stop_checked()


@pytest.fixture(scope="module")
def open_server(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("api-open"))).wait_ready()
    yield api
    api.stop()


def routes(url: str) -> list[tuple[str, str, dict | None]]:
    """One call per operation of the OpenAPI document (ids made up: auth comes first)."""
    spec = httpx.get(f"{url}/openapi.json").json()
    bodies = {"/api/v1/simulations": {"preset": "paper", "overrides": SHORT},
              "/api/v1/sweeps": {"preset": "paper", "axes": [{"path": "operating.omega_L", "values": [1]}]},
              "/api/v1/studies": {"name": "s", "items": [{"kind": "simulation", "preset": "paper"}]},
              "/api/v1/modes": {"preset": "paper"}, "/api/v1/campbell": {"preset": "paper", "n_speeds": 5}}
    out = []
    for path, operations in spec["paths"].items():
        concrete = re.sub(r"\{\w+\}", "x", path.replace("{name}", "paper"))
        concrete += "?ids=x" if path.endswith("/compare") else ""
        for method in operations:
            out.append((method.upper(), concrete, bodies.get(path) if method == "post" else None))
    return out


def test_every_route_but_health_needs_a_token(secured):
    calls = routes(secured.url)
    assert len(calls) >= 24 and ("GET", "/api/v1/health", None) in calls     # the document lists every route
    for method, path, body in calls:
        r = httpx.request(method, secured.url + path, json=body, timeout=30)
        if path == "/api/v1/health":
            assert r.status_code == 200 and r.json()["auth"] is True
            continue
        assert r.status_code == 401, (method, path, r.text)
        assert r.headers["www-authenticate"].startswith("Bearer")
        for bad in ("Bearer nope", f"Bearer {TOKENS[0]}x", f"Basic {TOKENS[0]}", TOKENS[0], f"Bearer {TOKENS[0][:-1]}"):
            r = httpx.request(method, secured.url + path, json=body, headers={"Authorization": bad}, timeout=30)
            assert r.status_code == 401, (method, path, bad)


def test_each_configured_token_is_accepted(secured):
    for token in TOKENS:
        headers = {"Authorization": f"Bearer {token}"}
        assert httpx.get(f"{secured.url}/api/v1/presets", headers=headers).status_code == 200
        r = httpx.post(f"{secured.url}/api/v1/simulations", json={"preset": "paper", "overrides": SHORT},
                       headers=headers)
        assert r.status_code in (200, 202) and r.json()["id"]
        assert httpx.get(secured.url + r.headers["location"], headers=headers).json()["status"] == "queued"


def test_openapi_declares_the_bearer_scheme(secured):
    spec = httpx.get(f"{secured.url}/openapi.json").json()
    scheme = spec["components"]["securitySchemes"]["bearer"]
    assert scheme["type"] == "http" and scheme["scheme"] == "bearer" and "DUALROTOR_API_TOKENS" in scheme["description"]
    for path, operations in spec["paths"].items():
        for op in operations.values():
            if path == "/api/v1/health":
                assert "security" not in op
            else:
                assert op["security"] == [{"bearer": []}] and "401" in op["responses"], path


def test_no_token_needed_when_none_configured(open_server):
    assert httpx.get(f"{open_server.url}/api/v1/presets").status_code == 200
    anything = {"Authorization": "Bearer anything"}
    assert httpx.get(f"{open_server.url}/api/v1/presets", headers=anything).status_code == 200
    r = httpx.post(f"{open_server.url}/api/v1/modes", json={"preset": "paper", "n_modes": 2})
    assert r.status_code == 200 and len(r.json()["modes"]) == 2
    assert httpx.get(f"{open_server.url}/api/v1/health").json()["auth"] is False


def test_cors_for_the_configured_origin_only(secured):
    preflight = {"Access-Control-Request-Method": "POST",
                 "Access-Control-Request-Headers": "authorization,content-type"}
    ok = httpx.options(f"{secured.url}/api/v1/simulations", headers={"Origin": ORIGIN, **preflight})
    assert ok.status_code == 200 and ok.headers["access-control-allow-origin"] == ORIGIN
    assert "authorization" in ok.headers["access-control-allow-headers"].lower()
    other = httpx.options(f"{secured.url}/api/v1/simulations", headers={"Origin": "http://evil.example", **preflight})
    assert "access-control-allow-origin" not in other.headers
    denied = httpx.get(f"{secured.url}/api/v1/presets", headers={"Origin": ORIGIN})
    assert denied.status_code == 401 and denied.headers["access-control-allow-origin"] == ORIGIN
    r = httpx.post(f"{secured.url}/api/v1/simulations", json={"preset": "paper", "overrides": SHORT},
                   headers={"Origin": ORIGIN, "Authorization": f"Bearer {TOKENS[1]}"})
    assert r.headers["access-control-allow-origin"] == ORIGIN
    assert "location" in r.headers["access-control-expose-headers"].lower()
