"""Run-up answers of a measured run-up, in process (TestClient, embedded store; no worker):
a CSV of a synthetic run-up through one critical (tests/signal_helpers.py ``ResonanceRunup``:
the 1X follows a known resonance curve with a known phase swing, the keyphasor pulses come from
the integrated speed) uploaded with ``speed=varying``; the Bode, polar, cascade, full cascade
and centreline answers recover what was put in, with their units; bad queries are 422 at the
field."""

from __future__ import annotations

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from services.ingest import to_csv
from services.settings import Settings
from signal_helpers import ResonanceRunup

FS = 2500.0
WH = 400.0                          # constant HP speed [rad/s]
STATION = "LP_turbine_disc"


@pytest.fixture(scope="module")
def ramp():
    # 4 s from 150 to 350 rad/s through a 250 rad/s critical (50 rad/s^2)
    return ResonanceRunup(duration=4.0, sample_rate=FS, angle0=0.4)


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    settings = Settings(data_dir=tmp_path_factory.mktemp("data"), max_body_bytes=4_000_000)
    with TestClient(create_app(settings)) as c:
        yield c


def _csv(ramp) -> bytes:
    return to_csv(ramp.t, {f"{STATION}.x": ramp.x, f"{STATION}.y": ramp.y}, unit="um", speeds={"omega_L": ramp.speed},
                  pulses={"keyphasor_L": ramp.pulse}).encode()


@pytest.fixture(scope="module")
def measured(client, ramp):
    r = client.post("/api/v1/measurements", files={"file": ("runup.csv", _csv(ramp), "text/csv")},
                    data={"omega_H": str(WH), "speed": "varying", "name": "run-up"})
    assert r.status_code == 201, r.text
    return r.json()


def _phase_error(measured, expected):
    return np.abs((np.asarray(measured) - expected + 180.0) % 360.0 - 180.0)


def test_a_varying_speed_upload_is_kept_whole_with_its_speed_and_keyphasor(client, ramp, measured):
    assert measured["n_samples"] == ramp.t.size and measured["source"]["speed"] == "varying"
    assert {"speed_L", "keyphasor_L", f"{STATION}.x"} <= set(measured["channels"])
    assert measured["omega_L"] == pytest.approx(ramp.speed.mean(), rel=1e-6)
    # the same file at constant speed (the default) keeps a 1 % constant-speed segment: too short
    r = client.post("/api/v1/measurements", files={"file": ("runup.csv", _csv(ramp), "text/csv")},
                    data={"omega_H": str(WH)})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "file", "segment"]
    r = client.post("/api/v1/measurements", files={"file": ("runup.csv", _csv(ramp), "text/csv")},
                    data={"omega_H": str(WH), "speed": "sometimes"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "speed"]


# The speed channel is integrated and the pulses fix its phase, so the vectors differ from the
# quasi-static response at the window's centre speed only by the response's change within one
# revolution at 50 rad/s^2: within 2 % in amplitude and 1 degree in phase.
def test_the_measured_bode_recovers_the_resonance_curve_and_the_phase_swing(client, ramp, measured):
    r = client.get(f"/api/v1/measurements/{measured['id']}/bode",
                   params={"channel": f"{STATION}.x", "rotor": "LP", "order": 1})
    assert r.status_code == 200, r.text
    bode = r.json()
    assert bode["plot"] == "bode" and bode["keyphasor"]["source"] == "speed channel"
    assert bode["units"]["amplitude"] == "m peak" and bode["units"]["speed_rpm"] == "rpm"
    assert "phase lag" in bode["phase_convention"]
    speed = np.interp(bode["time_s"], ramp.t, ramp.speed)
    np.testing.assert_allclose(bode["speed_rad_s"], speed, rtol=2e-3)
    np.testing.assert_allclose(bode["speed_rpm"], np.array(bode["speed_rad_s"]) * 30 / np.pi, rtol=1e-12)
    np.testing.assert_allclose(bode["amplitude"], ramp.amplitude(speed), rtol=0.02)
    np.testing.assert_allclose(bode["amplitude_um_pk_pk"], 2e6 * np.array(bode["amplitude"]), rtol=1e-12)
    np.testing.assert_allclose(bode["amplitude_mils_pk_pk"], np.array(bode["amplitude_um_pk_pk"]) / 25.4, rtol=1e-12)
    assert _phase_error(bode["phase_lag_deg"], ramp.phase_lag_deg(speed)).max() < 1.0
    assert max(bode["phase_lag_deg"]) - min(bode["phase_lag_deg"]) > 150.0
    polar = client.get(f"/api/v1/measurements/{measured['id']}/polar", params={"channel": f"{STATION}.x"}).json()
    assert polar["plot"] == "polar" and polar["phase_lag_deg"] == bode["phase_lag_deg"]


def test_the_measured_cascade_follows_the_order_line(client, measured):
    base = f"/api/v1/measurements/{measured['id']}"
    hz = client.get(f"{base}/cascade", params={"channel": f"{STATION}.x", "window_s": 0.4, "max_windows": 10,
                                                   "max_points": 1000}).json()
    assert hz["n_windows"] == 10 == len(hz["amplitude"]) and hz["order"] is None and hz["units"]["frequency_hz"] == "Hz"
    peaks = np.array(hz["frequency_hz"])[np.argmax(hz["amplitude"], axis=1)]
    # 2.5 Hz bins: within half a bin and the line's sweep over one window (50 x 0.4 / 2 pi = 3.2 Hz,
    # its larger end weighted by the resonance)
    assert not hz["downsampled"] and np.abs(peaks - np.array(hz["speed_rad_s"]) / (2 * np.pi)).max() < 1.25 + 3.2
    orders = client.get(f"{base}/cascade", params={"axis": "order", "window_s": 0.4, "max_points": 100}).json()
    assert orders["frequency_hz"] is None and len(orders["order"]) <= 100
    assert np.abs(np.array(orders["order"])[np.argmax(orders["amplitude"], axis=1)] - 1.0).max() < 0.15
    # 400 rows x 20,000 bins would exceed 10 x DUALROTOR_MAX_CHANNEL_POINTS (20,000) values: 500 bins a row
    capped = client.get(f"{base}/cascade", params={"window_s": 0.5, "max_windows": 400, "max_points": 20000}).json()
    assert capped["downsampled"] and len(capped["frequency_hz"]) <= 500
    full = client.get(f"{base}/full-cascade", params={"station": STATION, "window_s": 0.4}).json()
    assert min(full["forward_share"]) > 0.99 and full["units"]["amplitude"] == "m whirl radius"


def test_the_measured_centerline_and_keyphasor_marks(client, ramp, measured):
    base = f"/api/v1/measurements/{measured['id']}"
    line = client.get(f"{base}/centerline", params={"station": STATION}).json()
    assert line["gravity"] is None and "measurement" in line["note"] and line["units"]["x_um"] == "um"
    radius = ramp.amplitude(ramp.omega_n)
    assert np.abs(np.array(line["x_m"]) - ramp.offset).max() < 0.03 * radius
    np.testing.assert_allclose(line["x_um"], 1e6 * np.array(line["x_m"]), rtol=1e-12)
    channels = client.get(f"{base}/channels", params={"names": f"{STATION}.x"}).json()
    assert list(channels["channels"]) == [f"{STATION}.x"]
    marks = channels["keyphasor"]["LP"]
    assert marks["source"] == "speed channel" and len(marks["times_s"]) > 100
    assert channels["keyphasor"]["HP"]["source"] == "constant speed"
    orbit = client.get(f"{base}/orbit", params={"station": STATION, "max_points": 500}).json()
    dots = orbit["keyphasor"]["LP"]
    assert len(dots["x"]) == len(dots["times_s"]) > 0 and dots["times_s"][0] >= orbit["t_start"]


@pytest.mark.parametrize("route, params, loc", [
    ("bode", {"rotor": "IP"}, "rotor"),
    ("bode", {"order": 0.37}, "order"),
    ("bode", {"order": -1}, "order"),
    ("bode", {"channel": "HP_turbine_disc.x"}, "channel"),
    ("bode", {"revolutions": 0}, "revolutions"),
    ("polar", {"order": "1X"}, "order"),
    ("cascade", {"window_s": 1000}, "window_s"),
    ("cascade", {"window_s": 50.0}, "window_s"),
    ("cascade", {"axis": "rpm"}, "axis"),
    ("cascade", {"max_windows": 401}, "max_windows"),
    ("full-cascade", {"station": "HP_turbine_disc"}, "station"),
    ("centerline", {"revolutions": 10000}, "revolutions"),
])
def test_bad_queries_are_422_at_the_field(client, measured, route, params, loc):
    r = client.get(f"/api/v1/measurements/{measured['id']}/{route}", params=params)
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"] == ["query", loc]


def test_a_shaft_known_by_its_keyphasor_column_alone(client, ramp):
    text = to_csv(ramp.t, {f"{STATION}.x": ramp.x, f"{STATION}.y": ramp.y}, unit="um",
                  pulses={"keyphasor_L": ramp.pulse}).encode()
    r = client.post("/api/v1/measurements", files={"file": ("pulses.csv", text, "text/csv")},
                    data={"omega_H": str(WH), "speed": "varying"})
    assert r.status_code == 201, r.text
    measured = r.json()
    assert measured["source"]["speed_source"]["omega_L"].startswith("keyphasor column")
    # the mean of the pulse periods' speed, held over each revolution: within 0.5 % of the ramp's mean
    assert measured["omega_L"] == pytest.approx(ramp.speed.mean(), rel=0.005)
    bode = client.get(f"/api/v1/measurements/{measured['id']}/bode").json()
    assert bode["keyphasor"]["source"] == "keyphasor channel"
    speed = np.interp(bode["time_s"], ramp.t, ramp.speed)
    # each event within half a sample: 0.5 x 350 / 2500 rad = 4 degrees at the top speed
    assert _phase_error(bode["phase_lag_deg"], ramp.phase_lag_deg(speed)).max() < 4.0


def test_varying_speed_needs_a_speed_or_keyphasor_column_and_is_not_diagnosed(client, ramp, measured):
    text = to_csv(ramp.t, {f"{STATION}.x": ramp.x, f"{STATION}.y": ramp.y}, unit="um").encode()
    r = client.post("/api/v1/measurements", files={"file": ("plain.csv", text, "text/csv")},
                    data={"omega_L": "250", "omega_H": str(WH), "speed": "varying"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "speed"]
    r = client.post("/api/v1/diagnoses", json={"measurement_id": measured["id"]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "measurement_id"]
