"""No 500 from input: text PostgreSQL cannot store (NUL, unpaired
surrogates) is refused alike on both stores, a 404 in a path and a 422 at its location in a
query or a body, and the server keeps the connection.  Real API processes on both
deployments."""

from __future__ import annotations

import httpx
import pytest

from deployments import ApiServer

PATHS = ["/api/v1/simulations/%00", "/api/v1/simulations/a%00b/channels", "/api/v1/sweeps/%00",
         "/api/v1/studies/%00", "/api/v1/measurements/%00", "/api/v1/measurements/%00/download",
         "/api/v1/diagnoses/%00", "/api/v1/presets/%00", "/js/%00.js"]


@pytest.fixture(scope="module")
def api(module_service_env):
    server = ApiServer(module_service_env).wait_ready()
    yield server
    server.stop_checked(forbidden=("internal error", "Traceback", "DataError"))


def test_a_nul_in_a_path_is_a_404_and_the_connection_stays(api):
    with httpx.Client(base_url=api.url, timeout=30) as client:
        for path in PATHS:
            r = client.get(path)
            assert r.status_code == 404, (path, r.status_code, r.text)
        assert client.get("/api/v1/presets").status_code == 200       # the same keep-alive connection


@pytest.mark.parametrize("bad", ["a\u0000b", "\ud800", "x\udfff"])
def test_unstorable_strings_in_bodies_and_queries_are_422_at_their_location(api, bad):
    with httpx.Client(base_url=api.url, timeout=30) as client:
        body = '{"preset": "paper", "overrides": {"name": %s}}' % ('"' + bad.encode("unicode_escape").decode()
                                                                  .replace("\\x00", "\\u0000") + '"')
        r = client.post("/api/v1/simulations", content=body, headers={"Content-Type": "application/json"})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "overrides", "name"], r.text
        r = client.post("/api/v1/sweeps", content='{"preset": "paper", "axes": [{"path": "operating.omega_L", '
                        '"values": [200]}], "name": "%s"}' % body.split('"name": "')[1].split('"')[0],
                        headers={"Content-Type": "application/json"})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "name"], r.text
        r = client.get("/api/v1/simulations", params={"status": "a\x00"})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "status"], r.text
        csv = "t [s],LP_turbine_disc.x [um]\n" + "".join(f"{i / 5000},{i % 7}\n" for i in range(2048))
        r = client.post("/api/v1/measurements", files={"file": ("m.csv", csv, "text/csv")},
                        data={"name": "a\x00b", "omega_L": "200", "omega_H": "240"})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "name"], r.text
        r = client.post("/api/v1/measurements", content=csv.replace("t [s]", "t\x00 [s]"),
                        headers={"Content-Type": "text/csv"}, params={"omega_L": 200, "omega_H": 240})
        assert r.status_code < 500, r.text
        assert client.get("/api/v1/presets").status_code == 200
