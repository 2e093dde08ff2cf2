"""A measured run-up overlaid on a simulated run-up of a diagnosis candidate (issue 17,
"Measured run-ups"), through ``dualrotor serve`` with its worker: a real simulated ramp,
exported as CSV with its speed channels and uploaded with ``speed=varying``; a small
constant-speed diagnosis of another record; ``POST /measurements/{id}/runup-simulation``,
whose job's Bode speeds follow the measured profile; 404, 409 and 422 at the field, the
measured speeds that break a profile rule at the measurement."""

from __future__ import annotations

import csv
import io
from types import SimpleNamespace

import httpx
import numpy as np
import pytest
from deployments import ApiServer, embedded_env
from measured_runups import (LIBRARY_RUN, MAX_BODY_BYTES, RAMP, finished_diagnosis, finished_job, upload,
                             upload_measured_runup, upload_steady)

from services.runup import MEASURED, runup_scenario
from services.settings import Settings
from sim_core.presets import preset_dict
from sim_core.scenario import ScenarioError


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("api-runup-overlay")), with_worker=True,
                    DUALROTOR_MAX_BODY_BYTES=MAX_BODY_BYTES).wait_ready(timeout=120)
    http = httpx.Client(base_url=f"{api.url}/api/v1", timeout=60)
    yield http
    http.close()
    api.stop_checked(forbidden=("internal error",))


@pytest.fixture(scope="module")
def measured_runup(client):
    return upload_measured_runup(client)


@pytest.fixture(scope="module")
def steady(client):
    return upload_steady(client)


@pytest.fixture(scope="module")
def diagnosis(client, steady):
    return finished_diagnosis(client, steady["id"])


def test_the_simulated_run_up_follows_the_measured_speeds(client, measured_runup, diagnosis):
    r = client.post(f"/measurements/{measured_runup['id']}/runup-simulation",
                    json={"diagnosis_id": diagnosis["id"]})
    assert r.status_code == 202, r.text
    submitted = r.json()
    scenario = submitted["scenario"]
    best = diagnosis["ranking"]["best"]
    candidate = client.get(f"/simulations/{best['job_id']}").json()["scenario"]
    assert scenario["faults"] == candidate["faults"] and scenario["imbalance"] == candidate["imbalance"]
    profile = scenario["operating"]["profile"]
    assert profile["kind"] == "table" and len(profile["t"]) == 1000 and profile["t"][0] == 0.0
    assert scenario["simulation"]["sample_rate"] == measured_runup["sample_rate"]
    assert scenario["simulation"]["discard"] == 0.0
    span = (measured_runup["n_samples"] - 1) / measured_runup["sample_rate"]
    assert scenario["simulation"]["duration"] == pytest.approx(span, rel=1e-9)
    finished_job(client, submitted["id"])

    query = {"channel": "LP_turbine_disc.x", "rotor": "LP", "order": 1}
    simulated = client.get(f"/simulations/{submitted['id']}/bode", params=query)
    measured = client.get(f"/measurements/{measured_runup['id']}/bode", params=query)
    assert simulated.status_code == measured.status_code == 200, (simulated.text, measured.text)
    simulated, measured = simulated.json(), measured.json()
    assert simulated["n_points"] > 10 and measured["n_points"] > 10
    # the measured record's time axis starts at the source run's discard; the twin's at 0
    t0 = client.get(f"/measurements/{measured_runup['id']}/channels",
                    params={"names": "LP_turbine_disc.x", "max_points": 10}).json()["t"][0]
    expected = np.interp(np.array(simulated["time_s"]) + t0, measured["time_s"], measured["speed_rad_s"])
    np.testing.assert_allclose(simulated["speed_rad_s"], expected, rtol=1e-2)
    assert np.all(np.diff(simulated["speed_rad_s"]) > 0)

    # the same request again is the same job (dedup by scenario)
    again = client.post(f"/measurements/{measured_runup['id']}/runup-simulation",
                        json={"diagnosis_id": diagnosis["id"], "candidate": 1})
    assert again.status_code == 202 and again.json()["id"] == submitted["id"] and again.json()["cached"]


def test_unknown_ids_are_404(client, measured_runup, diagnosis):
    r = client.post(f"/measurements/{'0' * 32}/runup-simulation", json={"diagnosis_id": diagnosis["id"]})
    assert r.status_code == 404 and "measurement" in r.json()["detail"]
    r = client.post(f"/measurements/{measured_runup['id']}/runup-simulation", json={"diagnosis_id": "0" * 32})
    assert r.status_code == 404 and "diagnosis" in r.json()["detail"]


def test_a_constant_speed_measurement_or_an_unfinished_diagnosis_is_409(client, measured_runup, steady, diagnosis):
    r = client.post(f"/measurements/{steady['id']}/runup-simulation", json={"diagnosis_id": diagnosis["id"]})
    assert r.status_code == 409 and "speed=varying" in r.json()["detail"], r.text
    fresh = client.post("/diagnoses", json={"measurement_id": steady["id"], "simulation": LIBRARY_RUN,
                                            "grid": {"families": ["loose"], "loose": {"k_p1_ratio": [0.0],
                                                                                      "delta_1": [4e-5]}}})
    assert fresh.status_code == 202, fresh.text
    r = client.post(f"/measurements/{measured_runup['id']}/runup-simulation",
                    json={"diagnosis_id": fresh.json()["id"]})
    assert r.status_code == 409 and "no finished ranking" in r.json()["detail"], r.text


@pytest.mark.parametrize("body, loc", [
    ({"diagnosis_id": "D", "candidate": 0}, ["body", "candidate"]),
    ({"diagnosis_id": "D", "candidate": 99}, ["body", "candidate"]),
    ({"diagnosis_id": "D", "candidate": "best"}, ["body", "candidate"]),
    ({"candidate": 1}, ["body", "diagnosis_id"]),
    ({"diagnosis_id": "D", "rank": 1}, ["body", "rank"]),
])
def test_bad_body_fields_are_422_at_the_field(client, measured_runup, diagnosis, body, loc):
    body = {k: (diagnosis["id"] if v == "D" else v) for k, v in body.items()}
    r = client.post(f"/measurements/{measured_runup['id']}/runup-simulation", json=body)
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"] == loc


def test_measured_speeds_that_break_a_profile_rule_are_422_at_the_measurement(client, measured_runup, diagnosis):
    """The ramp's record with its LP speed channel 300 rad/s higher from mid-record on (a jump
    the ingest accepts, but 4e5 rad/s^2 between two profile knots, beyond the 1e4 a profile
    may ask for): 422 at the measurement named by the path, not at a body field, and the
    message names the speed channel, the record time, the profile field and the rule."""
    job = client.post("/simulations", json={"preset": "paper", "overrides": RAMP}).json()   # the ramp's job again
    rows = list(csv.reader(io.StringIO(client.get(f"/simulations/{job['id']}/download",
                                                  params={"format": "csv"}).text)))
    column = rows[0].index("omega_L [rad/s]")
    for row in rows[1 + (len(rows) - 1) // 2:]:
        row[column] = repr(float(row[column]) + 300.0)
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerows(rows)
    jumping = upload(client, text.getvalue(), speed="varying", name="run-up with a speed jump")
    r = client.post(f"/measurements/{jumping['id']}/runup-simulation", json={"diagnosis_id": diagnosis["id"]})
    assert r.status_code == 422, r.text
    [error] = r.json()["detail"]
    assert error["loc"] == ["path", "measurement_id"]
    message = error["msg"]
    assert "rotor L (its speed channel speed_L [rad/s]) at t = 0.3" in message, message
    assert "operating.profile.omega_L." in message and "angular acceleration" in message, message
    assert "correct its speed channel speed_L [rad/s] and upload the record again" in message, message


def _ramp_record(sample_rate: float, seconds: float) -> SimpleNamespace:
    """A record of speed channels only, ramping 150 -> 300 rad/s (LP) and 180 -> 360 rad/s (HP)."""
    t = np.arange(int(seconds * sample_rate)) / sample_rate
    share = t / t[-1]
    return SimpleNamespace(t=t, sample_rate=sample_rate,
                           channels={"speed_L": 150.0 + 150.0 * share, "speed_H": 180.0 + 180.0 * share})


@pytest.mark.parametrize("sample_rate, seconds, limit, fragments", [
    # a record longer than the service allows: the span, the limit, and what to upload instead
    (5000.0, 1.0, 0.5, ["the record's span (0.9998 s)", "simulation.duration", "DUALROTOR_MAX_DURATION",
                        "upload a shorter part of the run-up"]),
    # sampled too slowly for its top speeds (2X_H of 360 rad/s is 115 Hz): the sampling rule
    (200.0, 1.0, 30.0, ["sample rate (200 Hz)", "simulation.sample_rate", "below the minimum",
                        "upload the record sampled faster"]),
])
def test_a_record_beyond_a_limit_or_the_sampling_rule_is_refused_at_the_measurement(tmp_path, sample_rate, seconds,
                                                                                   limit, fragments):
    """The other errors the record can cause name it too (services.runup.MEASURED), with the remedy."""
    settings = Settings(data_dir=tmp_path, max_duration=limit)
    with pytest.raises(ScenarioError) as refused:
        runup_scenario(preset_dict("paper"), _ramp_record(sample_rate, seconds), "ramp", settings)
    [(path, message)] = refused.value.errors
    assert path == MEASURED
    for fragment in fragments:
        assert fragment in message, message
