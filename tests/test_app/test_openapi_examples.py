"""Schema and behaviour agree: every request example of the OpenAPI
document is a request the server accepts (the diagnosis example with the id of the uploaded
example measurement), and ``{}``, which the simulations schema allows, is the preset
``paper``.  A real API process on both deployments."""

from __future__ import annotations

import httpx
import pytest

from deployments import ApiServer


@pytest.fixture(scope="module")
def api(module_service_env):
    server = ApiServer(module_service_env).wait_ready()
    yield server
    server.stop_checked()


def request_examples(document: dict) -> list[tuple[str, str, str, object]]:
    """(path, content type, example name, body) of every request body example."""
    out = []
    for path, operations in document["paths"].items():
        for method, operation in operations.items():
            for kind, content in (operation.get("requestBody") or {}).get("content", {}).items():
                assert method == "post", (method, path)
                if "{" in path:     # acts on a stored id (POST .../arrays): no example, none to send
                    assert "example" not in content and not content.get("examples"), path
                    continue
                if "example" in content:
                    out.append((path, kind, "example", content["example"]))
                for name, example in (content.get("examples") or {}).items():
                    out.append((path, kind, name, example["value"]))
    return out


def test_every_request_example_is_accepted(api):
    with httpx.Client(base_url=api.url, timeout=60) as client:
        examples = request_examples(client.get("/openapi.json").json())
        assert {(p, k) for p, k, _, _ in examples} >= {("/api/v1/simulations", "application/json"),
                                                      ("/api/v1/measurements", "text/csv"),
                                                      ("/api/v1/diagnoses", "application/json")}
        measurement_id = None
        # the measurement examples first: the diagnosis example needs a stored measurement
        for path, kind, name, body in sorted(examples, key=lambda e: e[0] != "/api/v1/measurements"):
            if path == "/api/v1/diagnoses":
                body = dict(body, measurement_id=measurement_id)
            if kind == "application/json":
                r = client.post(path, json=body)
            else:
                r = client.post(path, content=body, headers={"Content-Type": kind})
            assert 200 <= r.status_code < 300, (path, kind, name, r.text[:1000])
            if path == "/api/v1/measurements":
                measurement_id = r.json()["id"]


def test_an_empty_simulation_request_is_the_paper_preset(api):
    r = httpx.post(f"{api.url}/api/v1/simulations", json={}, timeout=30)
    assert r.status_code in (200, 202) and r.json()["name"] == "paper", r.text
    spec = httpx.get(f"{api.url}/openapi.json", timeout=30).json()["components"]["schemas"]["SimulationRequest"]
    assert spec["not"] == {"required": ["scenario", "preset"]} and "required" not in spec
