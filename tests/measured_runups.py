"""What the measured-run-up overlay tests share (API and browser): a real simulated ramp
exported as CSV with its speed channels and uploaded with ``speed=varying``, and a small
constant-speed diagnosis of a steady hold-out record of the same machine, through an httpx
client whose base URL is the API's ``/api/v1``."""

from __future__ import annotations

import sys

from deployments import ROOT, wait_until

sys.path.insert(0, str(ROOT / "bench"))

from diagnosis_accuracy import holdout_csv  # noqa: E402

#: a two-hypothesis library of short runs: a quick diagnosis
GRID = {"families": ["healthy", "rub"], "rub": {"gap": [2e-5]}}
LIBRARY_RUN = {"duration": 0.5, "discard": 0.2, "sample_rate": 5000}
#: the "measured" run-up: the paper rig from 150 to 300 rad/s LP, 180 to 360 rad/s HP in 0.8 s (0.7 s
#: kept: 25 LP revolutions, over the 20 a measurement needs)
RAMP = {"operating.omega_L": 150.0, "operating.omega_H": 180.0, "operating.profile.kind": "ramp",
        "operating.profile.omega_L_end": 300.0, "operating.profile.omega_H_end": 360.0,
        "simulation.duration": 0.8, "simulation.discard": 0.1, "simulation.sample_rate": 5000}
#: the upload body limit both deployments of these tests run with [bytes]
MAX_BODY_BYTES = "3000000"


def finished_job(client, job_id: str) -> dict:
    done = wait_until(lambda: (b := client.get(f"/simulations/{job_id}").json())["status"] in ("succeeded", "failed")
                      and b, 300, interval=0.3, what=f"job {job_id}")
    assert done["status"] == "succeeded", done
    return done


def upload(client, text: str, **form: str) -> dict:
    r = client.post("/measurements", files={"file": ("probes.csv", text.encode(), "text/csv")}, data=form)
    assert r.status_code == 201, r.text
    return r.json()


def upload_measured_runup(client) -> dict:
    """The stored measurement of a simulated ``RAMP`` (its CSV download, speed columns included)."""
    r = client.post("/simulations", json={"preset": "paper", "overrides": RAMP})
    assert r.status_code in (200, 202), r.text
    job_id = finished_job(client, r.json()["id"])["id"]
    csv = client.get(f"/simulations/{job_id}/download", params={"format": "csv"})
    assert csv.status_code == 200 and "omega_H [rad/s]" in csv.text.splitlines()[0], csv.text[:300]
    measured = upload(client, csv.text, speed="varying", name="run-up of the test rig")
    assert {"speed_L", "speed_H"} <= set(measured["channels"]) and measured["source"]["speed"] == "varying"
    return measured


def upload_steady(client) -> dict:
    """A steady record of a rubbing machine at 200 / 240 rad/s (bench/diagnosis_accuracy.py)."""
    text = holdout_csv("rub", {"gap": 1.7e-5}, (1.2e-5, 1.05e-5), drift=0.005, offset=8e-7, seed=3,
                       speed_columns=False)
    return upload(client, text, name="test rig, steady", omega_L="200", omega_H="240")


def finished_diagnosis(client, measurement_id: str) -> dict:
    """A ``GRID`` diagnosis of the measurement, waited for until its ranking is final."""
    r = client.post("/diagnoses", json={"measurement_id": measurement_id, "grid": GRID, "simulation": LIBRARY_RUN})
    assert r.status_code == 202, r.text
    did = r.json()["id"]
    final = wait_until(lambda: (b := client.get(f"/diagnoses/{did}").json())["status"] in ("succeeded", "failed")
                       and b, 400, interval=0.5, what="the diagnosis")
    assert final["status"] == "succeeded", final
    return final
