"""Storage policies and retention through the live API and a real worker, on both deployments
(embedded: arrays in the data dir; Redis + PostgreSQL: arrays in an S3 bucket of a real
S3-protocol server on loopback): full results read by channel, a fingerprint-only result
answering 409 until its arrays are recomputed, decimated arrays at the asked rate, a study's
default policy, refusals naming the field, DELETE with the arrays, `dualrotor store stats`."""

from __future__ import annotations

import json
import subprocess
import sys

import httpx
import pytest
from deployments import ROOT, add_calibration_diagnosis, live_api, wait_until
from services.submission import RESULT_ARRAYS
from services.store import Store

SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 5000}


@pytest.fixture(scope="module")
def live(module_service_env, s3_server):
    if module_service_env.kind != "embedded":
        import boto3

        credentials = {"AWS_ACCESS_KEY_ID": "test", "AWS_SECRET_ACCESS_KEY": "test", "AWS_DEFAULT_REGION": "us-east-1"}
        boto3.client("s3", endpoint_url=s3_server, **{k.lower(): v for k, v in credentials.items()
                                                     if k != "AWS_DEFAULT_REGION"},
                     region_name="us-east-1").create_bucket(Bucket="dualrotor-test")
        module_service_env.variables.update({**credentials, "DUALROTOR_ARTIFACTS_URL": "s3://dualrotor-test/arrays",
                                             "DUALROTOR_S3_ENDPOINT_URL": s3_server})
    with live_api(module_service_env, "storage") as client:
        yield client, module_service_env


def finished(client: httpx.Client, job_id: str) -> dict:
    body = wait_until(lambda: (b := client.get(f"/simulations/{job_id}").json())["status"] in ("succeeded", "failed")
                      and b, 180, interval=0.3, what=f"job {job_id}")
    assert body["status"] == "succeeded", body
    return body


def submit(client, storage=None, omega=200.0) -> str:
    body = {"preset": "paper", "overrides": {**SHORT, "operating.omega_L": omega}}
    if storage is not None:
        body["storage"] = storage
    r = client.post("/simulations", json=body)
    assert r.status_code == 202, r.text
    return r.json()["id"]


def stats(senv) -> dict:
    out = subprocess.run([sys.executable, "-m", "dualrotor.cli", "store", "stats", "--json"], env=senv.env(),
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_storage_policies_end_to_end(live):
    client, senv = live
    full, thin, fingerprint = (submit(client, None, 201.0),
                               submit(client, {"policy": "decimated", "sample_rate": 1000, "window": [0.15, 0.3]}, 202.0),
                               submit(client, "fingerprint", 203.0))
    for job_id in (full, thin, fingerprint):
        finished(client, job_id)

    result = client.get(f"/simulations/{full}/result").json()
    assert result["storage"] == {"policy": "full", "kept_sample_rate": 5000.0, "arrays": True}
    channels = client.get(f"/simulations/{full}/channels", params={"names": "rub_L.force", "max_points": 5000}).json()
    assert channels["n_samples"] == 1000 and list(channels["channels"]) == ["rub_L.force"]
    assert client.get(f"/simulations/{full}/spectrum").status_code == 200

    kept = client.get(f"/simulations/{thin}/channels", params={"max_points": 5000}).json()
    assert kept["sample_rate"] == 1000.0 and abs(kept["n_samples"] - 150) <= 1 and kept["t"][0] >= 0.15

    # fingerprint only: the fingerprint answers; the arrays answer 409 naming the recomputation
    assert client.get(f"/simulations/{fingerprint}/result").json()["storage"]["arrays"] is False
    refused = client.get(f"/simulations/{fingerprint}/spectrum")
    assert refused.status_code == 409 and "storage=fingerprint" in refused.json()["detail"]
    recompute = refused.json()["recompute"]
    assert recompute == f"/api/v1/simulations/{fingerprint}/arrays"
    assert client.post(recompute.removeprefix("/api/v1")).status_code == 202
    wait_until(lambda: client.get(f"/simulations/{fingerprint}/spectrum").status_code == 200, 180, interval=0.5,
               what="recomputed arrays")
    before = stats(senv)
    assert before["results_by_storage"]["full"]["results"] == 2
    assert before["results_by_storage"]["decimated"]["results"] == 1
    assert before["artifacts"]["kind"] == ("directory" if senv.kind == "embedded" else "s3")

    # retention: the arrays go with the simulation
    objects = before["artifacts"]["objects"]
    assert client.delete(f"/simulations/{full}").status_code == 204
    assert client.get(f"/simulations/{full}").status_code == 404
    assert client.delete(f"/simulations/{full}").status_code == 404
    assert stats(senv)["artifacts"]["objects"] == objects - RESULT_ARRAYS      # one object per array


def test_a_study_keeps_fingerprints_by_default_and_is_deleted_with_its_points(live):
    client, senv = live
    r = client.post("/studies", json={"name": "overnight", "items": [
        {"kind": "sweep", "preset": "paper", "overrides": SHORT,
         "axes": [{"path": "operating.omega_L", "values": [210.0, 211.0]}]}]})
    assert r.status_code == 202, r.text
    study = r.json()["id"]
    wait_until(lambda: client.get(f"/studies/{study}").json()["status"] == "succeeded", 180, interval=0.5,
               what="study")
    jobs = client.get(f"/studies/{study}").json()["jobs"]
    assert len(jobs) == 2
    assert all(client.get(f"/simulations/{j}/result").json()["storage"]["policy"] == "fingerprint" for j in jobs)
    sweep = client.get(f"/studies/{study}").json()["sweeps"][0]
    assert client.delete(f"/sweeps/{sweep}").status_code == 409          # part of the study
    assert client.delete(f"/simulations/{jobs[0]}").status_code == 409
    assert client.delete(f"/studies/{study}").status_code == 204
    assert client.get(f"/studies/{study}").status_code == 404
    assert all(client.get(f"/simulations/{j}").status_code == 404 for j in jobs)


def test_a_diagnosis_calibration_run_is_not_deleted(live):
    """API and CLI refuse, naming the diagnosis; the result stays readable."""
    client, senv = live
    job = submit(client, None, 204.0)
    finished(client, job)
    store = Store(senv.settings().store_url)
    try:
        diagnosis = add_calibration_diagnosis(store, job).id
    finally:
        store.engine.dispose()
    refused = client.delete(f"/simulations/{job}")
    assert refused.status_code == 409
    assert refused.json()["detail"] == f"simulation {job} is a calibration run of diagnosis {diagnosis}"
    out = subprocess.run([sys.executable, "-m", "dualrotor.cli", "delete", "simulation", job], env=senv.env(),
                         cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and f"is a calibration run of diagnosis {diagnosis}" in out.stderr, out.stderr
    assert client.get(f"/simulations/{job}/spectrum").status_code == 200


@pytest.mark.parametrize("storage, loc, text", [
    ({"policy": "decimated"}, ["body", "storage"], "needs 'sample_rate'"),
    ({"policy": "decimated", "sample_rate": 9000}, ["body", "storage", "sample_rate"], "simulation.sample_rate"),
    ({"policy": "decimated", "sample_rate": 100, "window": [0.0, 0.2]}, ["body", "storage", "window"], "[0.1, 0.3]"),
    ({"policy": "full", "sample_rate": 100}, ["body", "storage"], "takes no"),
    ("everything", ["body", "storage"], "must be 'full', 'fingerprint' or an object"),
])
def test_bad_storage_is_a_422_naming_the_field(live, storage, loc, text):
    client, _ = live
    r = client.post("/simulations", json={"preset": "paper", "overrides": SHORT, "storage": storage})
    assert r.status_code == 422, r.text
    found = [e for e in r.json()["detail"] if e["loc"][:len(loc)] == loc and text in e["msg"]]
    assert found, r.text
