"""The measurement routes in process (TestClient, embedded store; no worker is needed): a
multipart upload parsed by the framework, and the answers shared with simulations, with the
same options (the full spectrum's ``window`` and ``max_frequency_hz``)."""

from __future__ import annotations

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.main import create_app
from services.ingest import to_csv
from services.settings import Settings

WL, WH = 200.0, 240.0
FS = 5000.0


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    settings = Settings(data_dir=tmp_path_factory.mktemp("data"))
    with TestClient(create_app(settings)) as c:
        yield c


@pytest.fixture(scope="module")
def measurement(client):
    t = np.arange(8192) / FS
    rng = np.random.default_rng(7)
    x = 12.0 * np.cos(WH * t) + 3.0 * np.cos(WL * t) + 0.1 * rng.standard_normal(t.size)
    y = 12.0 * np.sin(WH * t) + 3.0 * np.sin(WL * t) + 0.1 * rng.standard_normal(t.size)
    text = to_csv(t, {"HP_turbine_disc.x": x * 1e-6, "HP_turbine_disc.y": y * 1e-6}, unit="um")
    r = client.post("/api/v1/measurements", files={"file": ("probe.csv", text.encode(), "text/csv")},
                    data={"omega_L": str(WL), "omega_H": str(WH), "name": "probe"})
    assert r.status_code == 201, r.text
    return r.json()


def test_a_multipart_upload_is_stored_with_its_facts(measurement):
    assert measurement["name"] == "probe" and measurement["source"]["filename"] == "probe.csv"
    assert measurement["channels"] == ["HP_turbine_disc.x", "HP_turbine_disc.y"]
    assert measurement["sample_rate"] == pytest.approx(FS, rel=1e-9)


def test_multipart_errors_name_the_field(client):
    r = client.post("/api/v1/measurements", files={"other": ("a.csv", b"t,x\n")}, data={"omega_L": "200"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "file"]
    r = client.post("/api/v1/measurements", files={"file": ("a.csv", b"t,x\n")}, data={"omega_L": "fast"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "omega_L"]


def test_the_measured_full_spectrum_takes_window_and_max_frequency(client, measurement):
    base = f"/api/v1/measurements/{measurement['id']}/full-spectrum"
    hann = client.get(base, params={"station": "HP_turbine_disc"}).json()
    flattop = client.get(base, params={"station": "HP_turbine_disc", "window": "flattop",
                                       "max_frequency_hz": 100.0}).json()
    assert hann["window"] == "hann" and flattop["window"] == "flattop"
    assert max(abs(f) for f in flattop["frequency_hz"]) <= 100.0 < max(abs(f) for f in hann["frequency_hz"])
    # forward whirl at 1X_H (38.2 Hz): the flat-top window reads the 12 um line within 1 %
    # (its scalloping loss is below 0.01 dB), the Hann window within its 1.4 dB worst case
    peak = int(np.argmax(flattop["amplitude"]))
    assert flattop["frequency_hz"][peak] == pytest.approx(WH / (2 * np.pi), abs=2 * FS / 8192)
    assert flattop["amplitude"][peak] == pytest.approx(12e-6, rel=0.01)
    assert max(hann["amplitude"]) == pytest.approx(12e-6, rel=0.16)


def test_the_measured_spectrum_labels_the_measured_speeds(client, measurement):
    r = client.get(f"/api/v1/measurements/{measurement['id']}/spectrum",
                   params={"window": "flattop", "max_frequency_hz": 100.0}).json()
    assert r["channel"] == "HP_turbine_disc.x" and r["omega_H"] == WH
    assert {p["label"] for p in r["peaks"]} >= {"1X_H", "1X_L"}
    assert all(p["frequency_hz"] <= 100.0 for p in r["peaks"])
