"""``POST /api/v1/unbalance-response`` on a live server (embedded deployment, token set) and
``dualrotor unbalance-response``: the documented examples are accepted, the answer is
sim_core's, units are stated, and every bad input is a 422 at its field path (exit 2 with
the parameter named on the CLI)."""

from __future__ import annotations

import json

import httpx
import numpy as np
import pytest
from deployments import ApiServer, embedded_env

from dualrotor.cli import main
from sim_core.model import build_model
from sim_core.order_tracking import m_peak_to_um_pk_pk, rad_s_to_rpm
from sim_core.presets import build_scenario
from sim_core.unbalance import unbalance_response

TOKEN = "unbalance-test-token-77"
PATH = "/unbalance-response"


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("api-unbalance")), DUALROTOR_API_TOKENS=TOKEN,
                    DUALROTOR_MAX_LINEAR_ELEMENTS="40").wait_ready()
    yield api
    api.stop_checked()


@pytest.fixture(scope="module")
def client(server):
    with httpx.Client(base_url=f"{server.url}/api/v1", timeout=60,
                      headers={"Authorization": f"Bearer {TOKEN}"}) as c:
        yield c


def error_at(response: httpx.Response, loc: list) -> dict:
    assert response.status_code == 422, response.text
    errors = response.json()["detail"]
    matches = [e for e in errors if e["loc"] == loc]
    assert matches, errors
    return matches[0]


def test_openapi_examples_are_accepted(client, server):
    spec = httpx.get(f"{server.url}/openapi.json").json()
    operation = spec["paths"]["/api/v1/unbalance-response"]["post"]
    examples = operation["requestBody"]["content"]["application/json"]["examples"]
    assert examples
    for example in examples.values():
        r = client.post(PATH, json=example["value"])
        assert r.status_code == 200, r.text
        body = r.json()
        assert len(body["omega_L_rad_s"]) == example["value"]["points"]
        assert {s["rotor"] for s in body["series"]} == {"LP", "HP"}
    fields = spec["components"]["schemas"]["UnbalanceSeries"]["properties"]
    assert "[m peak]" in fields["amplitude_m_peak"]["description"]
    assert "[um pk-pk]" in fields["amplitude_um_pk_pk"]["description"]


def test_answer_is_the_linear_response_in_the_stated_units(client):
    r = client.post(PATH, json={"preset": "paper", "min_speed": 200, "max_speed": 340, "points": 8,
                                "stations": ["LP_turbine_disc"]})
    assert r.status_code == 200, r.text
    body = r.json()
    speeds = np.linspace(200.0, 340.0, 8)
    expected = unbalance_response(build_model(build_scenario(preset="paper")), speeds, 1.2,
                                  stations=["LP_turbine_disc"])
    np.testing.assert_allclose(body["omega_L_rad_s"], speeds)
    np.testing.assert_allclose(body["omega_H_rad_s"], 1.2 * speeds)
    np.testing.assert_allclose(body["omega_L_rpm"], rad_s_to_rpm(speeds))
    assert body["eta"] == pytest.approx(1.2)
    assert "keyphasor" in body["phase_convention"]
    series = {(s["channel"], s["rotor"]): s for s in body["series"]}
    assert set(series) == {(c, r) for c in ("LP_turbine_disc.x", "LP_turbine_disc.y") for r in ("LP", "HP")}
    lp_x = series["LP_turbine_disc.x", "LP"]
    # the same computation, serialised: equal to round-off
    np.testing.assert_allclose(lp_x["amplitude_m_peak"], expected.amplitude("LP")[:, 0], rtol=1e-9)
    np.testing.assert_allclose(lp_x["amplitude_um_pk_pk"], m_peak_to_um_pk_pk(expected.amplitude("LP")[:, 0]),
                               rtol=1e-9)
    np.testing.assert_allclose(lp_x["phase_lag_deg"], expected.phase_lag_deg("LP")[:, 0], atol=1e-9)


@pytest.mark.parametrize(("body", "loc", "text"), [
    ({"preset": "paper", "min_speed": 400, "max_speed": 300}, ["body", "min_speed"], "below max_speed"),
    ({"preset": "paper", "points": 1}, ["body", "points"], "greater than or equal to 2"),
    ({"preset": "paper", "points": 1001}, ["body", "points"], "less than or equal to 1000"),
    ({"preset": "paper", "max_speed": 6000}, ["body", "max_speed"], "less than or equal to 5000"),
    ({"preset": "paper", "stations": ["LP_node3"]}, ["body", "stations", 0], "Input should be"),
    ({"preset": "paper", "overrides": {"operating.omega_L": 0}}, ["body", "overrides", "operating.omega_L"],
     "non-zero"),
    ({"preset": "paper", "overrides": {"structure.LP.shaft.n_elements": 30, "structure.bearings.bearing4.node": 30}},
     ["body", "overrides", "structure.LP.shaft.n_elements"], "DUALROTOR_MAX_LINEAR_ELEMENTS"),
    ({"preset": "paper", "min_speed": "10"}, ["body", "min_speed"], "valid number"),
])
def test_bad_requests_are_422_at_the_field(client, body, loc, text):
    assert text in error_at(client.post(PATH, json=body), loc)["msg"]


def test_full_scenario_source_points_into_the_scenario(client):
    scenario = build_scenario(preset="paper").model_dump(mode="json")
    scenario["operating"]["omega_L"] = 0.0
    r = client.post(PATH, json={"scenario": scenario})
    assert "non-zero" in error_at(r, ["body", "scenario", "operating", "omega_L"])["msg"]


def test_token_is_required(server):
    r = httpx.post(f"{server.url}/api/v1{PATH}", json={"preset": "paper"})
    assert r.status_code == 401


# ------------------------------------------------------------------ CLI
def test_cli_json_matches_sim_core(capsys):
    code = main(["unbalance-response", "--preset", "paper", "--set", "operating.eta=1.5",
                 "--min-speed", "100", "--max-speed", "300", "--points", "5", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["eta"] == pytest.approx(1.5)
    np.testing.assert_allclose(out["omega_H_rad_s"], 1.5 * np.linspace(100, 300, 5))
    np.testing.assert_allclose(out["omega_H_rpm"], rad_s_to_rpm(1.5 * np.linspace(100, 300, 5)))
    series = next(s for s in out["series"] if s["channel"] == "HP_turbine_disc.y" and s["rotor"] == "HP")
    expected = unbalance_response(build_model(build_scenario(preset="paper", overrides={"operating.eta": 1.5})),
                                  np.linspace(100, 300, 5), 1.5, stations=["HP_turbine_disc"])
    np.testing.assert_allclose(series["amplitude_m_peak"], expected.amplitude("HP")[:, 1], rtol=1e-9)
    np.testing.assert_allclose(series["phase_lag_deg"], expected.phase_lag_deg("HP")[:, 1], atol=1e-9)


def test_cli_table_names_the_units(capsys):
    assert main(["unbalance-response", "--preset", "paper", "--max-speed", "300", "--points", "4"]) == 0
    out = capsys.readouterr().out
    assert "[um pk-pk]" in out and "[rad/s]" in out and "[rpm]" in out and "[deg]" in out
    assert "LP_turbine_disc.x" in out


@pytest.mark.parametrize(("argv", "parameter"), [
    (["--min-speed", "500", "--max-speed", "400"], "--min-speed"),
    (["--points", "1"], "--points"),
    (["--set", "operating.omega_L=0"], "operating.omega_L"),
    (["--set", "operating.omega_L=9000"], "operating.omega_L"),
])
def test_cli_errors_exit_2_naming_the_parameter(capsys, argv, parameter):
    assert main(["unbalance-response", "--preset", "paper", *argv]) == 2
    assert f"error: {parameter}" in capsys.readouterr().err
