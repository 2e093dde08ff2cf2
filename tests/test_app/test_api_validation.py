"""What the API refuses, and how: every limit (named by its setting), malformed JSON, wrong
types, NaN and Infinity, unknown fields, unknown presets, bad override paths, unknown ids
(404) and unfinished results (409).  One live server (embedded deployment, no worker, so a
submitted job stays queued), with small limits; its log must show no internal error."""

from __future__ import annotations

import json
import time

import httpx
import pytest
from deployments import ApiServer, embedded_env

from sim_core.stations import OUTPUT_STATIONS

LIMITS = {"DUALROTOR_MAX_DURATION": "2", "DUALROTOR_MAX_SAMPLES": "20000", "DUALROTOR_MAX_SWEEP_POINTS": "4",
          "DUALROTOR_MAX_STUDY_ITEMS": "5", "DUALROTOR_MAX_BODY_BYTES": "50000",
          "DUALROTOR_MAX_CHANNEL_POINTS": "1000", "DUALROTOR_MAX_COMPARE_IDS": "3",
          "DUALROTOR_MAX_LINEAR_ELEMENTS": "40", "DUALROTOR_MAX_CAMPBELL_SPEEDS": "30"}
SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 5000}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("api-validation")), **LIMITS).wait_ready()
    yield api
    api.stop_checked()


@pytest.fixture(scope="module")
def client(server):
    with httpx.Client(base_url=f"{server.url}/api/v1", timeout=30) as c:
        yield c


@pytest.fixture(scope="module")
def queued_job(client):
    r = client.post("/simulations", json={"preset": "paper", "overrides": SHORT})
    assert r.status_code == 202
    return r.json()["id"]


def errors(response: httpx.Response) -> list[dict]:
    assert response.status_code == 422, response.text
    detail = response.json()["detail"]
    assert isinstance(detail, list) and all({"loc", "msg", "type"} <= set(e) for e in detail)
    return detail


def error_at(response: httpx.Response, loc: list) -> dict:
    found = [e for e in errors(response) if e["loc"] == loc]
    assert found, f"no error at {loc}: {response.text}"
    return found[0]


def post_raw(client: httpx.Client, path: str, body: bytes | str, content_type: str = "application/json"):
    return client.post(path, content=body, headers={"content-type": content_type})


# ---------------------------------------------------------------------------- limits
@pytest.mark.parametrize("source", ["preset", "scenario"])
def test_duration_limit_named(client, source):
    if source == "preset":
        body = {"preset": "paper", "overrides": {"simulation.duration": 3}}
        loc = ["body", "overrides", "simulation.duration"]
    else:
        scenario = client.get("/presets/paper").json()["scenario"]
        scenario["simulation"]["duration"] = 3.0
        body, loc = {"scenario": scenario}, ["body", "scenario", "simulation", "duration"]
    e = error_at(client.post("/simulations", json=body), loc)
    assert "DUALROTOR_MAX_DURATION" in e["msg"] and "2.0" in e["msg"] and e["type"] == "limit_exceeded"


def test_field_cross_field_and_limit_errors_come_in_one_answer(client):
    """A bad speed, discard >= duration and a duration over the limit: all three at once (the
    cross-field rule and the limit used to wait until every other field was valid)."""
    r = client.post("/simulations", json={"preset": "paper", "overrides": {
        "operating.omega_L": 9000, "simulation.duration": 3, "simulation.discard": 4}})
    by_field = {e["loc"][-1]: e for e in errors(r)}
    assert set(by_field) == {"operating.omega_L", "simulation.discard", "simulation.duration"}, r.text
    assert "less than or equal to 5000" in by_field["operating.omega_L"]["msg"]
    assert by_field["simulation.discard"]["msg"] == "must be < simulation.duration = 3.0 s"
    assert by_field["simulation.duration"]["type"] == "limit_exceeded"
    assert "DUALROTOR_MAX_DURATION" in by_field["simulation.duration"]["msg"]
    # a full scenario: the body's own validation reports the rule beside the field error
    scenario = client.get("/presets/paper").json()["scenario"]
    scenario["operating"]["omega_L"] = 9000
    scenario["simulation"]["discard"] = 1.5
    scenario["structure"]["HP"]["shaft"]["inner_radius"] = 0.5
    locs = {tuple(e["loc"][2:]) for e in errors(client.post("/simulations", json={"scenario": scenario}))}
    assert locs == {("operating", "omega_L"), ("simulation", "discard"), ("structure", "HP", "shaft", "inner_radius")}


def test_openapi_states_this_servers_limits(server):
    simulation = httpx.get(f"{server.url}/openapi.json", timeout=30).json()[
        "components"]["schemas"]["Simulation"]["properties"]
    assert simulation["duration"]["maximum"] == 2.0          # DUALROTOR_MAX_DURATION, not the format's 600
    assert simulation["duration"]["description"].endswith("DUALROTOR_MAX_DURATION) [s]")
    assert "at most 20,000 samples per channel" in simulation["sample_rate"]["description"]


def test_samples_limit_named(client):
    r = client.post("/simulations", json={"preset": "paper", "overrides": {
        "simulation.duration": 2, "simulation.discard": 0, "simulation.sample_rate": 20000}})
    e = error_at(r, ["body", "overrides", "simulation.sample_rate"])
    assert "DUALROTOR_MAX_SAMPLES" in e["msg"] and "40000" in e["msg"]


@pytest.mark.parametrize("source", ["preset", "scenario"])
def test_sample_rate_that_aliases_refused_with_the_minimum(client, source):
    if source == "preset":
        body = {"preset": "paper", "overrides": {"simulation.sample_rate": 60}}
        loc = ["body", "overrides", "simulation.sample_rate"]
    else:
        scenario = client.get("/presets/paper").json()["scenario"]
        scenario["simulation"]["sample_rate"] = 60
        body, loc = {"scenario": scenario}, ["body", "scenario", "simulation", "sample_rate"]
    assert "minimum 714 Hz" in error_at(client.post("/simulations", json=body), loc)["msg"]


def test_sweep_points_limit(client):
    one = {"preset": "rub", "overrides": SHORT, "axes": [{"path": "operating.omega_L", "values": [1, 2, 3, 4, 5]}]}
    two = {"preset": "rub", "overrides": SHORT, "axes": [{"path": "operating.omega_L", "values": [1, 2, 3]},
                                                         {"path": "faults.rub.gap_L", "values": [1e-5, 2e-5]}]}
    for body in (one, two):
        e = error_at(client.post("/sweeps", json=body), ["body", "axes"])
        assert "DUALROTOR_MAX_SWEEP_POINTS" in e["msg"] and "<= 4" in e["msg"]
    three = {**two, "axes": two["axes"] + [{"path": "operating.eta", "values": [1.2]}]}
    assert error_at(client.post("/sweeps", json=three), ["body", "axes"])["type"] == "too_long"


def test_sweep_points_validated_at_their_axis_value(client):
    bound = client.post("/sweeps", json={"preset": "rub", "overrides": SHORT,
                                         "axes": [{"path": "operating.omega_L", "values": [150, 6000]}]})
    assert "5000" in error_at(bound, ["body", "axes", 0, "values", 1])["msg"]
    limit = client.post("/sweeps", json={"preset": "rub", "overrides": SHORT,
                                         "axes": [{"path": "simulation.duration", "values": [0.5, 3]}]})
    assert "DUALROTOR_MAX_DURATION" in error_at(limit, ["body", "axes", 0, "values", 1])["msg"]
    path = client.post("/sweeps", json={"preset": "rub", "axes": [{"path": "operating.omega_X", "values": [1]}]})
    assert "unknown key 'omega_X'" in error_at(path, ["body", "axes", 0, "path"])["msg"]
    same = client.post("/sweeps", json={"preset": "rub", "axes": [{"path": "operating.omega_L", "values": [1]},
                                                                  {"path": "operating.omega_L", "values": [2]}]})
    assert "different paths" in errors(same)[0]["msg"]
    empty = client.post("/sweeps", json={"preset": "rub", "axes": [{"path": "operating.omega_L", "values": []}]})
    assert error_at(empty, ["body", "axes", 0, "values"])["type"] == "too_short"


def test_study_items_limit_and_item_paths(client):
    sweep = {"kind": "sweep", "preset": "rub", "overrides": SHORT,
             "axes": [{"path": "operating.omega_L", "values": [150, 200, 250, 300]}]}
    ok = client.post("/studies", json={"name": "five", "items": [{"kind": "simulation", "preset": "paper",
                                                                  "overrides": SHORT}, sweep]})
    assert ok.status_code == 202, ok.text
    assert ok.json()["n_items"] == 5 and ok.headers["location"] == f"/api/v1/studies/{ok.json()['id']}"
    six = client.post("/studies", json={"name": "six", "items": [{"kind": "simulation", "preset": "paper"},
                                                                 {"kind": "simulation", "preset": "rub"}, sweep]})
    assert "DUALROTOR_MAX_STUDY_ITEMS" in error_at(six, ["body", "items"])["msg"]
    bad = client.post("/studies", json={"name": "bad", "items": [
        {"kind": "simulation", "preset": "paper"},
        {"kind": "simulation", "preset": "paper", "overrides": {"faults.rub.gapp": 1}}]})
    assert "unknown key 'gapp'" in error_at(bad, ["body", "items", 1, "overrides", "faults.rub.gapp"])["msg"]
    point = client.post("/studies", json={"name": "point", "items": [
        {**sweep, "axes": [{"path": "operating.omega_L", "values": [150, -6000]}]}]})
    assert error_at(point, ["body", "items", 0, "axes", 0, "values", 1])
    assert error_at(client.post("/studies", json={"name": "none", "items": []}), ["body", "items"])
    kind = client.post("/studies", json={"name": "kind", "items": [{"kind": "campaign", "preset": "paper"}]})
    assert errors(kind)[0]["type"] == "union_tag_invalid"


def test_body_size_limit_by_length_and_by_stream(client):
    big = json.dumps({"preset": "paper", "overrides": {"name": "x" * 60_000}}).encode()
    r = post_raw(client, "/simulations", big)
    assert r.status_code == 413 and "DUALROTOR_MAX_BODY_BYTES" in r.json()["detail"]

    def chunks():
        for _ in range(60):
            yield b" " * 1000
    streamed = client.post("/simulations", content=chunks(), headers={"content-type": "application/json"})
    assert streamed.status_code == 413 and "50000" in streamed.json()["detail"]
    small = client.post("/simulations", content=iter([b'{"preset": "paper", ', b'"overrides": {}}']),
                        headers={"content-type": "application/json"})
    assert small.status_code in (200, 202), small.text       # a streamed body under the limit is read
    assert post_raw(client, "/simulations", b" " * 49_000 + b"{").status_code == 422


def test_synchronous_analysis_limits(client):
    r = client.post("/modes", json={"preset": "paper", "overrides": {"structure.LP.shaft.n_elements": 30,
                                                                     "structure.bearings.bearing4.node": 30}})
    assert "DUALROTOR_MAX_LINEAR_ELEMENTS" in error_at(r, ["body", "overrides", "structure.LP.shaft.n_elements"])["msg"]
    r = client.post("/campbell", json={"preset": "paper", "n_speeds": 31})
    assert "DUALROTOR_MAX_CAMPBELL_SPEEDS" in error_at(r, ["body", "n_speeds"])["msg"]
    r = client.post("/campbell", json={"preset": "paper", "max_speed": 6000})
    e = error_at(r, ["body", "max_speed"])
    assert e["type"] == "less_than_equal" and e["ctx"] == {"le": 5000.0}


def test_answer_size_limits(client, queued_job):
    for path in ("channels", "spectrum", "full-spectrum", "orbit"):
        r = client.get(f"/simulations/{queued_job}/{path}", params={"max_points": 1001})
        assert "DUALROTOR_MAX_CHANNEL_POINTS" in error_at(r, ["query", "max_points"])["msg"]
    r = client.get("/compare", params={"ids": "a,b,c,d"})
    assert "DUALROTOR_MAX_COMPARE_IDS" in error_at(r, ["query", "ids"])["msg"]


# ---------------------------------------------------------------------------- malformed requests
@pytest.mark.parametrize("body", [b'{"preset": "paper",', b"{'preset': 'paper'}", b"preset=paper", b"\xff\xfe",
                                  b'{"preset": "paper"} trailing'])
def test_malformed_json_is_422(client, body):
    r = post_raw(client, "/simulations", body)
    assert r.status_code in (400, 422), r.text
    assert "detail" in r.json()


def test_missing_and_non_json_bodies(client):
    assert error_at(post_raw(client, "/simulations", b""), ["body"])["type"] == "missing"
    for body in (b"[]", b"null", b"42", b'"paper"'):
        assert errors(post_raw(client, "/simulations", body))


@pytest.mark.parametrize("content_type", [None, "text/plain", "application/x-www-form-urlencoded"])
@pytest.mark.parametrize("path", ["/simulations", "/sweeps", "/studies", "/modes"])
def test_a_body_not_sent_as_json_is_415_without_bytes(client, path, content_type):
    """A JSON body without its Content-Type (curl -d sends a form's) is named as such,
    whatever it holds, and the answer never echoes the body as a Python bytes repr."""
    headers = {"content-type": content_type} if content_type else {}
    r = client.post(path, content=b'{"preset": "paper"}', headers=headers)
    assert r.status_code == 415, r.text
    assert "Content-Type: application/json" in r.json()["detail"]
    assert (content_type or "no Content-Type") in r.json()["detail"]
    assert "b'" not in r.text and r.headers["content-type"] == "application/json"


MSG = "give exactly one of preset and scenario, not both"


@pytest.mark.parametrize("path", ["/simulations", "/sweeps", "/modes", "/campbell"])
def test_preset_and_scenario_together_named_at_the_body(client, path):
    """Both: one error at the body (not the partial scenario's missing fields); neither: the
    preset paper, as on the command line (the schema says only "not both")."""
    scenario = client.get("/presets/paper").json()["scenario"]
    extra = {"axes": [{"path": "operating.omega_L", "values": [150]}]} if path == "/sweeps" else {}
    for body in ({"preset": "paper", "scenario": scenario}, {"preset": "paper", "scenario": {"name": "x"}},
                 {"preset": None, "scenario": None}):
        detail = errors(client.post(path, json={**body, **extra}))
        assert [(e["loc"], e["msg"]) for e in detail] == [(["body"], MSG)]
    r = client.post("/studies", json={"name": "s", "items": [{"kind": "simulation", "preset": "paper",
                                                              "scenario": {"name": "x"}}]})
    assert [e["msg"] for e in errors(r)] == [MSG]
    assert error_at(r, ["body", "items", 0, "simulation"])["type"] == "one_source"


def test_a_simulation_takes_a_top_level_name(client):
    """As sweeps and studies do: stored as the job's name, returned, and the scenario's name."""
    r = client.post("/simulations", json={"preset": "paper", "name": "first probe run", "overrides": SHORT})
    assert r.status_code == 202, r.text
    job = r.json()
    assert job["name"] == "first probe run" and job["scenario"]["name"] == "first probe run"
    stored = client.get(f"/simulations/{job['id']}").json()
    assert stored["name"] == "first probe run"
    assert job["id"] in [j["id"] for j in client.get("/simulations").json()["items"]
                         if j["name"] == "first probe run"]
    scenario = client.get("/presets/paper").json()["scenario"]
    r = client.post("/simulations", json={"scenario": scenario, "name": "from a full scenario", "overrides": SHORT})
    assert r.json()["name"] == "from a full scenario"
    r = client.post("/simulations", json={"preset": "paper", "name": "a", "overrides": {"name": "b"}})
    assert error_at(r, ["body"])["msg"] == "give the name once: as 'name' or as overrides.name"
    assert error_at(client.post("/simulations", json={"preset": "paper", "name": ""}), ["body", "name"])
    r = client.post("/studies", json={"name": "named items", "items": [
        {"kind": "simulation", "preset": "paper", "name": "study run", "overrides": SHORT}]})
    assert r.status_code == 202, r.text


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_nan_and_infinity_refused_everywhere(client, literal):
    r = post_raw(client, "/simulations", f'{{"preset": "paper", "overrides": {{"operating.omega_L": {literal}}}}}')
    assert "finite" in error_at(r, ["body", "overrides", "operating.omega_L"])["msg"]
    scenario = client.get("/presets/paper").json()["scenario"]
    text = json.dumps({"scenario": scenario}).replace('"omega_L": 200.0', f'"omega_L": {literal}')
    assert literal in text
    e = error_at(post_raw(client, "/simulations", text), ["body", "scenario", "operating", "omega_L"])
    assert e["type"] == "finite_number" and e["input"] in ("nan", "inf", "-inf")
    r = post_raw(client, "/campbell", f'{{"preset": "paper", "eta": {literal}}}')
    assert error_at(r, ["body", "eta"])["type"] == "finite_number"
    axes = f'[{{"path": "operating.omega_L", "values": [150, {literal}]}}]'
    r = post_raw(client, "/sweeps", f'{{"preset": "paper", "axes": {axes}}}')
    assert error_at(r, ["body", "axes", 0, "values", 1, "float"])["type"] == "finite_number"


def test_wrong_types(client):
    r = client.post("/simulations", json={"preset": "paper", "overrides": {"operating.omega_L": "fast"}})
    assert "valid number" in error_at(r, ["body", "overrides", "operating.omega_L"])["msg"]
    r = client.post("/simulations", json={"preset": "paper", "overrides": ["operating.omega_L", 250]})
    assert error_at(r, ["body", "overrides"])["type"] == "dict_type"
    r = client.post("/modes", json={"preset": "paper", "n_modes": "many"})
    assert error_at(r, ["body", "n_modes"])["type"] == "int_type"
    r = client.post("/sweeps", json={"preset": "paper", "axes": {"path": "operating.omega_L"}})
    assert error_at(r, ["body", "axes"])["type"] == "list_type"
    r = client.get("/simulations", params={"limit": "ten"})
    assert error_at(r, ["query", "limit"])["type"] == "int_parsing"
    r = client.get("/simulations", params={"status": "done"})
    assert error_at(r, ["query", "status"])["type"] == "literal_error"
    r = client.get("/simulations", params={"limit": 201})
    assert error_at(r, ["query", "limit"])["ctx"] == {"le": 200}


def test_json_types_are_strict(client):
    """JSON's types as the schema states them: no "4" for 4, no false or 0 for a number or a
    boolean (pydantic's lax mode would take them)."""
    r = client.post("/modes", json={"preset": "paper", "n_modes": "4"})
    assert error_at(r, ["body", "n_modes"])["type"] == "int_type"
    r = client.post("/campbell", json={"preset": "paper", "eta": False})
    assert error_at(r, ["body", "eta"])["type"] == "float_type"
    scenario = client.get("/presets/paper").json()["scenario"]
    scenario["simulation"]["reduction"]["enabled"] = 0
    scenario["structure"]["LP"]["shaft"]["n_elements"] = "20"
    r = client.post("/simulations", json={"scenario": scenario})
    assert error_at(r, ["body", "scenario", "simulation", "reduction", "enabled"])["type"] == "bool_type"
    assert error_at(r, ["body", "scenario", "structure", "LP", "shaft", "n_elements"])["type"] == "int_type"
    r = client.post("/simulations", json={"preset": "paper", "overrides": {"operating.omega_L": "250",
                                                                           "faults.rub.enabled": 1}})
    assert error_at(r, ["body", "overrides", "operating.omega_L"])["msg"] == "Input should be a valid number"
    assert error_at(r, ["body", "overrides", "faults.rub.enabled"])["msg"] == "Input should be a valid boolean"


def test_unknown_fields_refused(client):
    r = client.post("/simulations", json={"preset": "paper", "speed": 250})
    assert error_at(r, ["body", "speed"])["type"] == "extra_forbidden"
    scenario = client.get("/presets/paper").json()["scenario"]
    scenario["operating"]["speed"] = 250
    r = client.post("/simulations", json={"scenario": scenario})
    assert error_at(r, ["body", "scenario", "operating", "speed"])["type"] == "extra_forbidden"
    r = client.post("/campbell", json={"preset": "paper", "etaa": 1.5})
    assert error_at(r, ["body", "etaa"])["type"] == "extra_forbidden"


def test_scenario_bounds_carry_the_bound(client):
    scenario = client.get("/presets/paper").json()["scenario"]
    scenario["structure"]["LP"]["shaft"]["outer_radius"] = 3.0
    scenario["structure"]["HP"]["shaft"]["inner_radius"] = 0.5
    r = client.post("/simulations", json={"scenario": scenario})
    e = error_at(r, ["body", "scenario", "structure", "LP", "shaft", "outer_radius"])
    assert e["ctx"] == {"le": 2.0} and "2" in e["msg"]
    r = client.post("/simulations", json={"scenario": {**client.get("/presets/paper").json()["scenario"],
                                                       "simulation": {"duration": 1.0, "discard": 1.5}}})
    assert "must be < simulation.duration" in error_at(r, ["body", "scenario", "simulation", "discard"])["msg"]


def test_unknown_preset_and_bad_override_paths(client):
    r = client.post("/simulations", json={"preset": "wobble"})
    assert error_at(r, ["body", "preset"])["type"] == "literal_error"
    assert client.get("/presets/wobble").status_code == 404
    r = client.post("/simulations", json={"preset": "paper", "overrides": {"faults.rub.gapp": 1e-5}})
    assert "known: enabled, gap_H" in error_at(r, ["body", "overrides", "faults.rub.gapp"])["msg"]
    r = client.post("/simulations", json={"preset": "paper", "overrides": {"operating.omega_L.x": 1}})
    assert "not an object" in error_at(r, ["body", "overrides", "operating.omega_L.x"])["msg"]
    r = client.post("/simulations", json={"preset": "paper", "overrides": {"../etc": 1}})
    assert error_at(r, ["body", "overrides", "../etc", "[key]"])["type"] == "string_pattern_mismatch"
    both = {"preset": "paper", "scenario": client.get("/presets/paper").json()["scenario"]}
    assert "not both" in errors(client.post("/simulations", json=both))[0]["msg"]


# ---------------------------------------------------------------------------- ids and states
def test_unknown_ids_are_404(client):
    for path in ("/simulations/nope", "/simulations/nope/result", "/simulations/nope/channels",
                 "/simulations/nope/spectrum", "/simulations/nope/full-spectrum", "/simulations/nope/orbit",
                 "/simulations/nope/download", "/sweeps/nope", "/sweeps/nope/impact-map", "/sweeps/nope/waterfall",
                 "/sweeps/nope/max-displacement", "/studies/nope", "/compare?ids=nope", "/presets/nope"):
        r = client.get(path)
        assert r.status_code == 404 and "nope" in r.json()["detail"], path


def test_unfinished_results_are_409_with_the_status(client, queued_job):
    job = client.get(f"/simulations/{queued_job}").json()
    assert job["status"] == "queued" and job["links"]["result"].endswith("/result")
    for path in ("result", "channels", "spectrum", "full-spectrum", "orbit", "download?format=csv"):
        r = client.get(f"/simulations/{queued_job}/{path}")
        assert r.status_code == 409 and r.json()["status"] == "queued", path
    r = client.get("/compare", params={"ids": queued_job})
    assert r.status_code == 409 and r.json()["status"] == "queued"
    assert queued_job in [j["id"] for j in client.get("/simulations", params={"status": "queued"}).json()["items"]]
    assert client.get("/simulations", params={"status": "succeeded"}).json()["items"] == []


def test_query_values_checked(client, queued_job):
    for names in ("LP_turbine_disc.z", "", "LP_turbine_disc.x, rub_H.force", "LP_turbine_disc.x,,rub_H.force"):
        r = client.get(f"/simulations/{queued_job}/channels", params={"names": names})
        assert "unknown channel" in error_at(r, ["query", "names"])["msg"], names
    r = client.get(f"/simulations/{queued_job}/spectrum", params={"window": "boxcar"})
    assert error_at(r, ["query", "window"])["type"] == "literal_error"
    r = client.get(f"/simulations/{queued_job}/orbit", params={"filter": "2X_L"})
    assert error_at(r, ["query", "filter"])["type"] == "literal_error"
    r = client.get(f"/simulations/{queued_job}/download", params={"format": "xlsx"})
    assert error_at(r, ["query", "format"])["type"] == "literal_error"


def test_health_answers_degraded_without_a_worker(client):
    t0 = time.monotonic()
    r = client.get("/health")
    assert time.monotonic() - t0 < 2.5
    body = r.json()
    assert r.status_code == 200 and body["status"] == "degraded" and body["auth"] is False
    assert body["database"]["status"] == "ok" and body["broker"]["status"] == "ok"
    assert body["workers"]["count"] == 0 and body["workers"]["status"] == "error"


def test_linear_analysis_answers(client):
    modes = client.post("/modes", json={"preset": "paper", "n_modes": 4}).json()
    assert len(modes["modes"]) == 4 and modes["speeds"] == {"LP": 200.0, "HP": 240.0}
    assert all(m["frequency_hz"] > 0 for m in modes["modes"])
    diagram = client.post("/campbell", json={"preset": "paper", "eta": 1.2, "max_speed": 600, "n_speeds": 12,
                                             "n_modes": 4}).json()
    assert len(diagram["omega_L"]) == 12 and len(diagram["frequencies_hz"][0]) == 4
    assert all(c["excitation"] in ("1X_L", "1X_H") for c in diagram["critical_speeds"])


def test_no_cors_by_default(client):
    r = client.options("/presets", headers={"Origin": "http://dash.example", "Access-Control-Request-Method": "GET"})
    assert "access-control-allow-origin" not in r.headers
    r = client.get("/presets", headers={"Origin": "http://dash.example"})
    assert r.status_code == 200 and "access-control-allow-origin" not in r.headers


def test_a_real_defect_is_a_logged_json_500(tmp_path, caplog):
    """The catch-all answer, seen on an app with a deliberately broken route (no client
    request above may reach it: the server log is checked for 'internal error')."""
    from fastapi.testclient import TestClient

    from app.main import create_app
    from services.settings import Settings

    app = create_app(Settings(data_dir=tmp_path))

    @app.get("/api/v1/broken", include_in_schema=False)
    def broken() -> dict:
        raise KeyError("a defect")

    with TestClient(app, raise_server_exceptions=False) as client:
        r = client.get("/api/v1/broken")
    assert r.status_code == 500 and r.headers["content-type"] == "application/json"
    body = r.json()
    assert set(body) == {"detail", "error_id"} and "defect" in body["detail"]
    assert any(body["error_id"] in rec.getMessage() and rec.exc_info for rec in caplog.records)


def test_health_answers_in_time_when_the_broker_does_not(tmp_path):
    """A broker that accepts connections but never answers: the health check still answers
    within its deadline, with the broker (and so the workers) not ok."""
    import socket

    from deployments import free_port, wait_until

    silent = socket.socket()
    silent.bind(("127.0.0.1", free_port()))
    silent.listen(16)                     # connections queue up; nothing ever replies
    senv = embedded_env(tmp_path)
    senv.variables["REDIS_URL"] = f"redis://127.0.0.1:{silent.getsockname()[1]}/0"
    api = ApiServer(senv)                 # (its wait_ready polls /health with a 2 s timeout)

    def up() -> bool:
        try:
            return httpx.get(f"{api.url}/openapi.json", timeout=5).status_code == 200
        except httpx.HTTPError:
            return False
    try:
        wait_until(up, 60, what="API up")
        for _ in range(2):
            t0 = time.monotonic()
            body = httpx.get(f"{api.url}/api/v1/health", timeout=10).json()
            assert time.monotonic() - t0 < 2.5
            assert body["status"] == "degraded" and body["deployment"] == "redis"
            assert body["database"]["status"] == "ok"
            assert body["broker"]["status"] in ("error", "timeout")
            assert body["workers"]["status"] in ("unknown", "timeout")
    finally:
        api.stop()
        silent.close()


def test_stations_listed_in_channel_order(client):
    """The station list is the model's (sim_core.stations), so a result's channels follow it."""
    items = client.get("/stations").json()["items"]
    assert [s["name"] for s in items] == list(OUTPUT_STATIONS)
    assert {s["kind"] for s in items} == {"disc", "bearing_ring", "pedestal", "casing"}
    assert all(s["channels"] == [f"{s['name']}.x", f"{s['name']}.y"] for s in items)


@pytest.mark.parametrize("source", ["preset", "scenario"])
def test_speed_profile_errors_name_the_field(client, source):
    """A ramp faster than the angular-acceleration bound and a table that stops before the run
    ends: 422 at the profile's field paths, from overrides and from a full scenario."""
    ramp = {"operating.profile.kind": "ramp", "operating.profile.omega_L_end": 4000.0,
            "operating.profile.omega_H_end": 240.0, "simulation.duration": 0.3, "simulation.discard": 0.1}
    if source == "preset":
        e = error_at(client.post("/simulations", json={"preset": "paper", "overrides": ramp}),
                     ["body", "overrides", "operating.profile.omega_L_end"])
        table = client.post("/simulations", json={"preset": "paper", "overrides": {
            "operating.profile.kind": "table", "operating.profile.t": [0, 0.5],
            "operating.profile.omega_L": [200, 300], "operating.profile.omega_H": [240, 240]}})
        assert "simulation.duration" in error_at(table, ["body", "overrides", "operating.profile.t.1"])["msg"]
    else:
        scenario = client.get("/presets/paper").json()["scenario"]
        scenario["operating"]["profile"].update(kind="ramp", omega_L_end=4000.0, omega_H_end=240.0)
        scenario["simulation"].update(duration=0.3, discard=0.1)
        e = error_at(client.post("/simulations", json={"scenario": scenario}),
                     ["body", "scenario", "operating", "profile", "omega_L_end"])
    assert "rad/s^2" in e["msg"]
