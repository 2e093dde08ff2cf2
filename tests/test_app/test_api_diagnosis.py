"""Diagnosis through the live service: ``dualrotor serve`` with its worker (embedded broker and
store), a synthetic hold-out measurement uploaded as a user would (multipart CSV in um),
read back like a result, diagnosed with a small library on the batch queue; bad uploads are
refused with the reason."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import httpx
import numpy as np
import pytest
from deployments import ApiServer, embedded_env, wait_until

from services.ingest import MeasuredRecord
from sim_core import diagnosis as dg

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

from diagnosis_accuracy import holdout_csv  # noqa: E402

MAX_BODY = 3_000_000
#: a small library: 1 + 2 + 3 hypotheses after 2 calibration runs
GRID = {"families": ["healthy", "loose", "rub"], "loose": {"k_p1_ratio": [0.0], "delta_1": [3e-5, 5e-5]},
        "rub": {"gap": [1.2e-5, 2e-5, 3e-5]}}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    api = ApiServer(embedded_env(tmp_path_factory.mktemp("api-diagnosis")), with_worker=True,
                    DUALROTOR_MAX_BODY_BYTES=str(MAX_BODY)).wait_ready(timeout=120)
    http = httpx.Client(base_url=f"{api.url}/api/v1", timeout=60)
    yield http
    http.close()
    api.stop_checked(forbidden=("internal error",))


def upload(client, text: str, **form: str) -> httpx.Response:
    return client.post("/measurements", files={"file": ("probes.csv", text.encode(), "text/csv")}, data=form)


def test_upload_diagnose_and_overlay(client):
    # a rubbing machine (gap 17 um, off the grid), imbalance and speeds away from the stated ones
    text = holdout_csv("rub", {"gap": 1.7e-5}, (1.2e-5, 1.05e-5), drift=0.005, offset=8e-7, seed=3,
                       speed_columns=False)
    r = upload(client, text, name="test rig, run 7", omega_L="200", omega_H="240")
    assert r.status_code == 201, r.text
    m = r.json()
    assert r.headers["Location"] == f"/api/v1/measurements/{m['id']}"
    assert m["channels"] == sorted(m["channels"]) and "bearing3_pedestal.x" in m["channels"]
    assert m["source"]["units"]["HP_turbine_disc.x"] == "um" and m["source"]["filename"] == "probes.csv"
    assert m["fingerprint"]["HP_turbine_disc.orbit.major"]["value"] > 1e-5
    assert m["fingerprint"]["rub_H.class"]["value"] is None            # no rub force in a measurement
    assert m["fingerprint"]["outer_casing.x.rms"]["value"] is None      # not measured

    # read back like a result
    assert client.get(f"/measurements/{m['id']}").json()["fingerprint"] == m["fingerprint"]
    assert client.get("/measurements").json()["total"] >= 1
    ch = client.get(f"/measurements/{m['id']}/channels",
                    params={"names": "HP_turbine_disc.x", "max_points": 500}).json()
    assert list(ch["channels"]) == ["HP_turbine_disc.x"] and len(ch["t"]) <= 500
    orbit = client.get(f"/measurements/{m['id']}/orbit", params={"station": "HP_turbine_disc"}).json()
    assert orbit["major"] == pytest.approx(m["fingerprint"]["HP_turbine_disc.orbit.major"]["value"], rel=1e-6)
    spectrum = client.get(f"/measurements/{m['id']}/spectrum", params={"channel": "HP_turbine_disc.x"}).json()
    assert spectrum["peaks"][0]["label"] == "1X_H"
    npz = client.get(f"/measurements/{m['id']}/download")
    stored = MeasuredRecord.from_npz_bytes(npz.content)
    assert stored.omega_L == 200.0 and set(stored.channels) == set(m["channels"])

    # diagnose
    r = client.post("/diagnoses", json={"measurement_id": m["id"], "grid": GRID})
    assert r.status_code == 202, r.text
    d = r.json()
    assert r.headers["Location"] == f"/api/v1/diagnoses/{d['id']}"
    assert d["stage"] == "calibrating" and d["n_hypotheses"] == 6 and d["ranking"] is None
    seen = []

    def done():
        body = client.get(f"/diagnoses/{d['id']}").json()
        seen.append((body["stage"], body["progress"], (body["ranking"] or {}).get("n_finished")))
        return body if body["status"] in ("succeeded", "failed") else None

    final = wait_until(done, 300, interval=0.5, what="the diagnosis")
    assert final["status"] == "succeeded", final
    progress = [p for _, p, _ in seen]
    assert progress == sorted(progress) and progress[-1] == pytest.approx(1.0)
    assert len(final["calibration"]) == 2 and all(c["status"] == "succeeded" for c in final["calibration"])
    ranking = final["ranking"]
    assert ranking["n_finished"] == 6
    assert ranking["family"] == "rub", [(e["label"], e["distance"]) for e in ranking["ranking"]]
    assert ranking["distinguishable"] and ranking["confidence"] > 0.5
    gap = ranking["severity"]["params"]["gap"]
    assert gap["range"][0] <= 1.7e-5 <= gap["range"][1]
    # every hypothesis ranked by its ensemble members' distances, read from the stored results
    assert all(e["members"] == dg.LIBRARY_MEMBERS and e["distance_sd"] >= 0.0 for e in ranking["ranking"])
    assert ranking["deciding_features"] and ranking["best"]["job_id"]
    assert [e["rank"] for e in ranking["ranking"]] == list(range(1, len(ranking["ranking"]) + 1))

    # overlay: the measured and the best simulated orbit, the same station
    overlay = final["overlay"]
    measured = client.get(overlay["measured"]["orbit"].removeprefix("/api/v1")).json()
    best = client.get(overlay["best"]["orbit"].removeprefix("/api/v1")).json()
    assert measured["station"] == best["station"] == overlay["station"]
    assert best["major"] == pytest.approx(measured["major"], rel=0.4)
    assert client.get(overlay["best"]["spectrum"].removeprefix("/api/v1")).status_code == 200
    assert client.get(f"/studies/{final['study_id']}").json()["n_items"] == 6
    assert client.get("/diagnoses", params={"measurement_id": m["id"]}).json()["total"] == 1

    # the measurement compares side by side with its best match, like a result
    cmp = client.get("/compare", params={"ids": f"{m['id']},{ranking['best']['job_id']}"})
    assert cmp.status_code == 200, cmp.text
    cmp = cmp.json()
    assert cmp["kinds"] == ["measurement", "simulation"]
    values = {k["key"]: k["values"] for k in cmp["keys"]}
    assert values["HP_turbine_disc.orbit.major"][0] == pytest.approx(
        m["fingerprint"]["HP_turbine_disc.orbit.major"]["value"])
    assert values["rub_L.peak_force"][0] is None and values["rub_L.peak_force"][1] is not None


def test_bad_uploads_are_refused_with_the_reason(client):
    t = np.arange(4000) / 4000.0
    good = "t [s],HP_turbine_disc.x [um],HP_turbine_disc.y [um]\n" + "".join(
        f"{ti:.6f},{50 * np.cos(240 * ti):.5f},{50 * np.sin(240 * ti):.5f}\n" for ti in t)
    speeds = {"omega_L": "200", "omega_H": "240"}
    assert upload(client, good, **speeds).status_code == 201

    def refused(response, status=422) -> dict:
        assert response.status_code == status, response.text
        return {tuple(e["loc"]): e["msg"] for e in response.json()["detail"]}

    lines = good.splitlines()
    lines[1203] = lines[1203].replace(lines[1203].split(",")[2], "", 1)
    errs = refused(upload(client, "\n".join(lines), **speeds))
    assert "csv.row 1204" in errs[("body", "file", "channels.HP_turbine_disc.y")]
    errs = refused(upload(client, good.replace("[um]", "", 1), **speeds))
    assert "no unit" in errs[("body", "file", "channels.HP_turbine_disc.x")]
    errs = refused(upload(client, good.replace("HP_turbine_disc.x", "probe7", 1), **speeds))
    assert "channel_map" in errs[("body", "file", "channels.probe7")]
    assert upload(client, good.replace("HP_turbine_disc.x", "probe7", 1),
                  channel_map='{"probe7": "HP_turbine_disc.x"}', **speeds).status_code == 201
    errs = refused(upload(client, good, omega_L="200"))
    assert "missing" in errs[("body", "omega_H")]
    errs = refused(upload(client, good, omega_L="fast", omega_H="240"))
    assert "not a number" in errs[("body", "omega_L")]
    errs = refused(upload(client, good, units="{not json", **speeds))
    assert "JSON object" in errs[("body", "units")]
    errs = refused(upload(client, good, colour="red", **speeds))
    assert ("body", "colour") in errs
    slow = good.replace("\n0.000250,", "\n0.000350,", 1)
    assert any("uniform sampling" in m for m in refused(upload(client, slow, **speeds)).values())
    errs = refused(client.post("/measurements", content=good.encode(), headers={"content-type": "text/csv"},
                               params={"omega_L": "200", "omega_H": "2"}))
    assert "outside" in errs[("query", "omega_H")]
    assert client.post("/measurements", content=good.encode(), headers={"content-type": "text/csv"},
                       params=speeds).status_code == 201
    errs = refused(client.post("/measurements", json={"t": [0.0, 1.0], "omega_L": 200.0, "omega_H": 240.0}))
    assert ("body",) in errs
    errs = refused(client.post("/measurements", files={"other": ("a.csv", b"x")}, data=speeds))
    assert ("body", "file") in errs
    buf = io.BytesIO()
    np.savez(buf, t=t, **{"HP_turbine_disc.x": np.zeros(10)})
    errs = refused(client.post("/measurements", files={"file": ("a.npz", buf.getvalue())}, data=speeds))
    assert "10 samples" in errs[("body", "file", "npz.HP_turbine_disc.x")]
    r = client.post("/measurements", content=b"PNG", headers={"content-type": "image/png"})
    assert r.status_code == 415
    huge = b"t [s],HP_turbine_disc.x [um],HP_turbine_disc.y [um]\n" + b"0.0,1,2\n" * (MAX_BODY // 8 + 10)
    r = client.post("/measurements", content=huge, headers={"content-type": "text/csv"}, params=speeds)
    assert r.status_code == 413 and "DUALROTOR_MAX_BODY_BYTES" in r.json()["detail"]
    assert client.get("/measurements/nope").status_code == 404
    assert client.get("/diagnoses/nope").status_code == 404
    assert client.post("/diagnoses", json={"measurement_id": "nope"}).status_code == 404
