"""The API's full round trip on live processes: ``dualrotor serve --no-worker`` (uvicorn in a
subprocess), a real Celery worker, and the deployment's real broker and store (embedded
SQLite, and Redis + PostgreSQL).  Submit, poll, read every result endpoint, download both
formats and read them back; a sweep with its aggregates, a study, compare, and the
script users' example.  One server and worker per deployment serve all the tests of this module
(they share the jobs they make); each test checks one part of the round trip."""

from __future__ import annotations

import csv
import io
import math
import subprocess
import sys

import httpx
import numpy as np
import pytest
from deployments import ROOT, live_api, wait_until

from services import ingest
from sim_core.result import SimulationResult, channel_unit
from sim_core.signatures import FINGERPRINT_KEYS, STATIONS
from sim_core.stations import PROFILE_CHANNELS

SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 5000}


@pytest.fixture(scope="module")
def live(module_service_env):
    with live_api(module_service_env, "api-rt", concurrency=2, timeout=30) as client:
        yield client, module_service_env


def finished(client: httpx.Client, url: str, timeout: float = 120.0, status: str = "succeeded") -> dict:
    def done():
        body = client.get(url).json()
        return body if body["status"] in ("succeeded", "failed") else None
    body = wait_until(done, timeout, interval=0.3, what=url)
    assert body["status"] == status, body
    return body


REQUEST = {"preset": "paper", "overrides": SHORT}
SPEEDS = [150, 200, 250]


@pytest.fixture(scope="module")
def submitted(live):
    """The first submission of REQUEST and the same request again at once."""
    client, _ = live
    return client.post("/simulations", json=REQUEST), client.post("/simulations", json=REQUEST)


@pytest.fixture(scope="module")
def job(live, submitted) -> dict:
    """The finished job of REQUEST."""
    client, _ = live
    return finished(client, f"/simulations/{submitted[0].json()['id']}")


@pytest.fixture(scope="module")
def stored(live, job) -> SimulationResult:
    """The job's result, downloaded as npz."""
    client, _ = live
    npz = client.get(f"/simulations/{job['id']}/download", params={"format": "npz"})
    assert npz.status_code == 200 and "attachment" in npz.headers["content-disposition"]
    return SimulationResult.from_npz(npz.content)


@pytest.fixture(scope="module")
def sweeps(live) -> dict:
    """A finished 3-point rub sweep along omega_L and the id of a 2 x 2 map sent with it."""
    client, _ = live
    r = client.post("/sweeps", json={"name": "rt speed", "preset": "rub", "overrides": SHORT,
                                     "axes": [{"path": "operating.omega_L", "values": SPEEDS}]})
    assert r.status_code == 202, r.text
    r2 = client.post("/sweeps", json={"name": "rt map", "preset": "rub", "overrides": SHORT,
                                      "axes": [{"path": "operating.omega_L", "values": [150, 200]},
                                               {"path": "faults.rub.gap_L", "values": [1e-5, 2e-5]}]})
    assert r2.status_code == 202, r2.text
    return {"sweep": finished(client, f"/sweeps/{r.json()['id']}"), "map_id": r2.json()["id"]}


def test_health_counts_the_worker(live):
    client, senv = live
    # every part answers, and the worker is counted with its two pool processes
    health = wait_until(lambda: (h := client.get("/health").json())["workers"]["processes"] == 2 and h, 30,
                        what="a worker's two pool processes in /health")
    assert health["workers"]["count"] == 1 and len(health["workers"]["names"]) == 1, health["workers"]
    assert health["status"] == "ok", health
    assert health["deployment"] == ("embedded" if senv.kind == "embedded" else "redis")
    assert all(health[p]["status"] == "ok" for p in ("api", "database", "broker", "workers"))


def test_submission_deduplicated_and_polled(live, submitted):
    client, _ = live
    r, again = submitted
    assert r.status_code == 202, r.text
    job = r.json()
    assert r.headers["location"] == f"/api/v1/simulations/{job['id']}"
    assert job["cached"] is False and job["status"] in ("queued", "running", "succeeded")
    assert again.json()["id"] == job["id"] and again.json()["cached"] is True
    done = finished(client, f"/simulations/{job['id']}")
    assert done["progress"] == 1.0 and done["duration_s"] > 0 and done["finished_at"]
    assert done["scenario"]["simulation"]["duration"] == 0.3
    cached = client.post("/simulations", json=REQUEST)
    assert cached.status_code == 200 and cached.json()["cached"] is True
    listed = client.get("/simulations", params={"status": "succeeded"}).json()
    assert job["id"] in [j["id"] for j in listed["items"]] and listed["total"] >= 1


def test_result_fingerprint_with_units(live, job):
    client, _ = live
    result = client.get(f"/simulations/{job['id']}/result").json()
    assert set(result["fingerprint"]) == set(FINGERPRINT_KEYS)
    assert all(v["unit"] == FINGERPRINT_KEYS[k][0] for k, v in result["fingerprint"].items())
    assert result["fingerprint"]["omega_L"]["value"] == 200.0
    assert result["summary"]["channels"]["LP_turbine_disc.x"]["unit"] == "m"


def test_downloads_read_back(live, job, stored):
    """Every channel at the stored rate: the stored floats exactly, units in the header."""
    client, _ = live
    assert stored.t.size == 1000 and stored.scenario["simulation"]["sample_rate"] == 5000
    text = client.get(f"/simulations/{job['id']}/download", params={"format": "csv", "channels": "all",
                                                                    "sample_rate": 5000})
    assert text.headers["content-type"].startswith("text/csv")
    rows = list(csv.reader(io.StringIO(text.text)))
    # "all" is every channel the API serves (app.schemas.CHANNELS): the stations and the rub; the
    # stored speed and keyphasor channels are the speed columns' source, not columns of their own
    served = [n for n in stored.channels if n not in PROFILE_CHANNELS]
    assert rows[0] == ["t [s]", *(f"{n} [{channel_unit(n)}]" for n in served), "omega_L [rad/s]",
                       "omega_H [rad/s]"]
    table = np.array(rows[1:], dtype=float)
    assert table.shape == (stored.t.size, 3 + len(served))
    np.testing.assert_array_equal(table[:, 0], stored.t)
    for k, name in enumerate(served, start=1):
        np.testing.assert_array_equal(table[:, k], stored.channels[name])
    assert np.all(table[:, -2] == 200.0) and np.all(table[:, -1] == 240.0)


def test_csv_download_options(live, job, stored):
    """Chosen channels, a lower rate and a time window; options refused with their query path."""
    client, _ = live
    url = f"/simulations/{job['id']}/download"
    r = client.get(url, params={"format": "csv", "channels": "LP_turbine_disc.x,rub_L.force", "sample_rate": 1000,
                                "t_start": 0.15, "t_end": 0.25})
    assert r.status_code == 200, r.text
    rows = list(csv.reader(io.StringIO(r.text)))
    assert rows[0] == ["t [s]", "LP_turbine_disc.x [m]", "rub_L.force [N]", "omega_L [rad/s]", "omega_H [rad/s]"]
    start, stop = np.searchsorted(stored.t, 0.15), np.searchsorted(stored.t, 0.25, side="right")
    table = np.array(rows[1:], dtype=float)
    assert table.shape[0] == -(-(stop - start) // 5) and table[0, 0] == stored.t[start]
    np.testing.assert_allclose(np.diff(table[:, 0]), 1e-3, rtol=1e-9)
    # the 1X lines (32, 38 Hz) are far inside the 400 Hz passband: the 1 kHz samples are the
    # stored ones within the filter's ripple and the disc's small content above 400 Hz
    x = stored.channels["LP_turbine_disc.x"]
    np.testing.assert_allclose(table[:, 1], x[start:stop:5], rtol=0, atol=0.01 * np.abs(x).max())
    default = list(csv.reader(io.StringIO(client.get(url, params={"format": "csv"}).text)))
    assert default[0][1:-2] == [f"{c} [m]" for c in ingest.PROBE_CHANNELS] and len(default) == 1 + 1000 // 2
    for params, loc in (({"sample_rate": 6000}, "sample_rate"), ({"sample_rate": 5000 / math.pi}, "sample_rate"),
                        ({"channels": "LP_turbine_disc.z"}, "channels"), ({"t_start": 5}, "t_start"),
                        ({"t_start": 0.2, "t_end": 0.15}, "t_end")):
        refused = client.get(url, params={"format": "csv", **params})
        assert refused.status_code == 422 and refused.json()["detail"][0]["loc"] == ["query", loc], refused.text
    refused = client.get(url, params={"format": "npz", "sample_rate": 1000})
    assert refused.status_code == 422 and "format=csv only" in refused.json()["detail"][0]["msg"]


def resampling_tolerance(key: str, simulated: dict) -> tuple[float, float]:
    """(rtol, atol) of a fingerprint key between a result and its default CSV download read
    back (2 kHz out of 10 kHz), as measured on the paper run and why:

    * a mean over a window that is not a whole number of periods moves with the sampling grid
      by up to amplitude x interval / duration: atol 1e-3 x the channel's RMS (2e-4 seen);
    * a peak (max_abs, crest factor) is read between the coarser samples (the 38 Hz 1X is
      sampled every 0.12 rad) and loses what the anti-alias filter removes above 800 Hz (the
      bearing lines of the pedestals): 5 % (4.6 % seen on bearing3_pedestal.x);
    * the beat depth comes from an envelope filtered at the new rate: 3 % (1.3 % seen);
    * spectral lines, orbits, RMS, kurtosis and ratios use the same duration, the filter is
      flat within 1e-4 below 800 Hz: 0.5 % (0.13 % seen).
    """
    if key.endswith(".mean"):
        return 0.0, 1e-3 * simulated[key.removesuffix(".mean") + ".rms"]
    if key.endswith((".max_abs", ".crest_factor")):
        return 0.05, 0.0
    if key.endswith(".beat_depth"):
        return 0.03, 0.0
    return 5e-3, 0.0


def test_default_csv_download_uploads_as_a_measurement(live):
    """A default-length run downloaded with the default options is accepted as is by POST
    /measurements, and its fingerprint is the result's within the resampling error."""
    client, _ = live
    r = client.post("/simulations", json={"preset": "paper"})
    job = finished(client, r.headers["location"].removeprefix("/api/v1"), timeout=300)
    text = client.get(f"/simulations/{job['id']}/download", params={"format": "csv"}).content
    assert len(text) < 1_000_000            # the default DUALROTOR_MAX_BODY_BYTES
    upload = client.post("/measurements", content=text, headers={"content-type": "text/csv"})
    assert upload.status_code == 201, upload.text
    measured = {k: v["value"] for k, v in upload.json()["fingerprint"].items()}
    simulated = {k: v["value"] for k, v in client.get(f"/simulations/{job['id']}/result").json()["fingerprint"].items()}
    # phase lags aside: a CSV carries no keyphasor, so a measurement's phase reference is its first
    # sample (an arbitrary one, as rotor_keyphasor states), not the simulated rotor's angle 0
    compared = [k for k, v in measured.items() if v is not None and not k.endswith("_phase")]
    # the measured rate is (n - 1) / (t[-1] - t[0]) of the CSV's time stamps: equal up to their rounding
    assert len(compared) >= 120 and measured["window_duration"] == pytest.approx(simulated["window_duration"],
                                                                                 rel=1e-12)
    for key in compared:
        if isinstance(simulated[key], str):
            assert measured[key] == simulated[key], key
        else:
            rtol, atol = resampling_tolerance(key, simulated)
            assert measured[key] == pytest.approx(simulated[key], rel=rtol, abs=atol), key
    missing = {k for k, v in measured.items() if v is None and simulated[k] is not None}
    assert all(k.startswith("rub_") or ".".join(k.split(".")[:2]) not in ingest.PROBE_CHANNELS for k in missing)


def test_channels_raw_or_min_max(live, job, stored):
    """Raw when short enough, min/max buckets otherwise (every peak survives)."""
    client, _ = live
    names = "LP_turbine_disc.x,rub_L.force"
    raw = client.get(f"/simulations/{job['id']}/channels", params={"names": names, "max_points": 5000}).json()
    assert raw["downsampled"] is False and raw["t"] == stored.t.tolist()
    assert raw["channels"]["LP_turbine_disc.x"]["values"] == stored.channels["LP_turbine_disc.x"].tolist()
    assert raw["channels"]["rub_L.force"]["unit"] == "N"
    small = client.get(f"/simulations/{job['id']}/channels", params={"names": names, "max_points": 100}).json()
    x = stored.channels["LP_turbine_disc.x"]
    values = small["channels"]["LP_turbine_disc.x"]["values"]
    assert small["downsampled"] and len(small["t"]) == len(values) <= 100
    assert max(values) == x.max() and min(values) == x.min()
    assert small["t"][0] == stored.t[0] and small["t"][-1] == stored.t[-1]
    everything = client.get(f"/simulations/{job['id']}/channels", params={"max_points": 50}).json()
    # every stored channel but the speed and keyphasor ones, which the answer gives as keyphasor marks
    assert set(everything["channels"]) == set(stored.channels) - set(PROFILE_CHANNELS)
    assert set(everything["keyphasor"]) == {"LP", "HP"}


def test_spectrum_and_full_spectrum(live, job):
    client, _ = live
    spectrum = client.get(f"/simulations/{job['id']}/spectrum",
                          params={"channel": "LP_turbine_disc.x", "window": "hann"}).json()
    largest = spectrum["peaks"][0]          # the HP imbalance dominates this channel
    assert largest["label"] == "1X_H" and math.isclose(largest["omega"], 240.0, rel_tol=0.01)
    assert all(abs(p["deviation"]) <= p["tolerance"] for p in spectrum["peaks"] if p["line_omega"] is not None)
    assert len(spectrum["frequency_hz"]) == len(spectrum["amplitude"]) == 501
    capped = client.get(f"/simulations/{job['id']}/spectrum",
                        params={"channel": "LP_turbine_disc.x", "max_frequency_hz": 100, "max_points": 20}).json()
    assert capped["downsampled"] and len(capped["amplitude"]) <= 20 and max(capped["frequency_hz"]) <= 100
    assert max(capped["amplitude"]) == pytest.approx(max(spectrum["amplitude"]))
    full = client.get(f"/simulations/{job['id']}/full-spectrum", params={"station": "HP_turbine_disc"}).json()
    assert min(full["frequency_hz"]) < 0 < max(full["frequency_hz"])
    assert full["forward_share"] + full["backward_share"] == pytest.approx(1.0)


def test_orbits(live, job, stored):
    client, _ = live
    for filt in ("raw", "1X_L", "1X_H"):
        shape = client.get(f"/simulations/{job['id']}/orbit",
                           params={"station": "LP_turbine_disc", "filter": filt, "max_points": 300}).json()
        assert shape["filter"] == filt and len(shape["x"]) == len(shape["y"]) == shape["n_samples"] == 300
        assert shape["major"] >= shape["minor"] >= 0 and shape["whirl"] in ("forward", "backward", "none")
    raw_orbit = client.get(f"/simulations/{job['id']}/orbit", params={"filter": "raw", "max_points": 300}).json()
    assert raw_orbit["x"] == stored.channels["LP_turbine_disc.x"][-300:].tolist()


def test_sweep_aggregates(live, sweeps):
    client, _ = live
    sweep = sweeps["sweep"]
    assert [p["values"] for p in sweep["points"]] == [[s] for s in SPEEDS]
    assert sweep["counts"]["succeeded"] == 3 and sweep["progress"] == 1.0
    impact = client.get(f"/sweeps/{sweep['id']}/impact-map").json()
    assert impact["n_finished"] == 3 and impact["grid"] is None
    assert len(impact["peak_force_N"]["L"]) == len(impact["rub_class"]["H"]) == 3
    point = client.get(f"/simulations/{sweep['points'][2]['job_id']}/result").json()
    point_fp = point["fingerprint"]
    assert impact["peak_force_N"]["L"][2] == point_fp["rub_L.peak_force"]["value"]
    assert impact["rms_force_N"]["H"][2] == point_fp["rub_H.rms_force"]["value"]
    # each finished point carries its result's validity warnings, in every aggregate
    assert impact["points"][2]["warnings"] == point["summary"]["warnings"]
    assert impact["rub_class"]["L"][2] == point_fp["rub_L.class"]["value"]
    wf = client.get(f"/sweeps/{sweep['id']}/waterfall", params={"channel": "LP_turbine_disc.x",
                                                               "max_frequency_hz": 200}).json()
    assert len(wf["amplitude"]) == 3 and len(wf["amplitude"][0]) == len(wf["frequency_hz"])
    assert max(wf["frequency_hz"]) <= 200
    md = client.get(f"/sweeps/{sweep['id']}/max-displacement", params={"direction": "y"}).json()
    assert set(md["values"]) == set(STATIONS) and md["unit"] == "m"
    assert md["values"]["LP_turbine_disc"][2] == point_fp["LP_turbine_disc.y.max_abs"]["value"]
    assert [p["warnings"] for p in md["points"]] == [p["warnings"] for p in wf["points"]] == \
        [p["warnings"] for p in impact["points"]]
    assert sweep["id"] in [s["id"] for s in client.get("/sweeps", params={"status": "succeeded"}).json()["items"]]


def test_ensemble_sweep_carries_the_spread_of_each_plotted_value(live):
    """A sweep with simulation.ensemble.size > 1: each point's result gives every fingerprint value's
    spread, and the impact map and the max displacement carry,
    per point, the mean, std, min and max over the members of each plotted value (the point's
    info.ensemble_fingerprint); the plotted value (member 1) lies within min..max."""
    client, _ = live
    overrides = {**SHORT, "simulation.ensemble.size": 3, "simulation.ensemble.spread": 2e-6}
    r = client.post("/sweeps", json={"name": "rt ensemble", "preset": "rub", "overrides": overrides,
                                     "axes": [{"path": "operating.omega_L", "values": [200, 250]}]})
    assert r.status_code == 202, r.text
    sweep = finished(client, f"/sweeps/{r.json()['id']}")
    impact = client.get(f"/sweeps/{sweep['id']}/impact-map").json()
    md = client.get(f"/sweeps/{sweep['id']}/max-displacement").json()
    assert [p["ensemble_size"] for p in impact["points"]] == [p["ensemble_size"] for p in md["points"]] == [3, 3]
    widths = []
    for i, point in enumerate(impact["points"]):
        result = client.get(f"/simulations/{point['job_id']}/result").json()
        assert result["summary"]["ensemble_size"] == 3
        ensemble = {key: v["spread"] for key, v in result["fingerprint"].items()}
        assert ensemble["rub_H.class"]["mode"] == result["fingerprint"]["rub_H.class"]["value"] or \
            len(ensemble["rub_H.class"]["values"]) > 1
        for quantity, key in (("rms_force_N", "rms_force"), ("contact_fraction", "contact_fraction"),
                              ("peak_force_N", "peak_force")):
            for rotor in ("L", "H"):
                spread = impact["spread"][quantity][rotor][i]
                assert spread == pytest.approx(ensemble[f"rub_{rotor}.{key}"], rel=1e-12)
                assert spread["min"] <= impact[quantity][rotor][i] <= spread["max"]
                assert spread["min"] <= spread["mean"] <= spread["max"] and spread["std"] >= 0.0
        for station in STATIONS:
            spread = md["spread"][station][i]
            assert spread == pytest.approx(ensemble[f"{station}.x.max_abs"], rel=1e-12)
            assert spread["min"] <= md["values"][station][i] <= spread["max"]
            widths.append(spread["max"] - spread["min"])
    assert max(widths) > 1e-7          # members 2 and 3 start 2 um away: their orbits differ


def test_a_single_member_sweep_has_no_spread(live, sweeps):
    client, _ = live
    impact = client.get(f"/sweeps/{sweeps['sweep']['id']}/impact-map").json()
    assert impact["spread"]["rms_force_N"]["H"] == [None, None, None]
    assert [p["ensemble_size"] for p in impact["points"]] == [1, 1, 1]
    result = client.get(f"/simulations/{impact['points'][0]['job_id']}/result").json()
    assert result["summary"]["ensemble_size"] == 1
    assert {v["spread"] for v in result["fingerprint"].values()} == {None}
    md = client.get(f"/sweeps/{sweeps['sweep']['id']}/max-displacement").json()
    assert md["spread"]["LP_turbine_disc"] == [None, None, None]


def test_impact_grid_of_a_map(live, sweeps):
    client, _ = live
    map_id = finished(client, f"/sweeps/{sweeps['map_id']}")["id"]
    grid = client.get(f"/sweeps/{map_id}/impact-map").json()
    assert len(grid["grid"]["peak_force_N"]["H"]) == 2 and len(grid["grid"]["peak_force_N"]["H"][0]) == 2


#: a dry backward whirl with the rub law beyond its range (docs/validation.md: loose_rub at
#: 275/275 from the linear steady orbit), so the study has a flagged point
WHIRLING = {**SHORT, "operating.omega_L": 275, "operating.omega_H": 275, "simulation.initial_state": "linear_steady"}


def test_study_shares_a_point_with_a_sweep(live, sweeps):
    """Two simulations (one flagged) and a sweep that shares a point with the speed sweep."""
    client, _ = live
    r = client.post("/studies", json={"name": "rt study", "items": [
        {"kind": "simulation", "preset": "loose", "overrides": SHORT},
        {"kind": "simulation", "preset": "loose_rub", "overrides": WHIRLING},
        {"kind": "sweep", "name": "rt study sweep", "preset": "rub", "overrides": SHORT,
         "axes": [{"path": "operating.omega_L", "values": [250, 275]}]}]})
    assert r.status_code == 202, r.text
    assert r.headers["location"] == f"/api/v1/studies/{r.json()['id']}"
    study = finished(client, f"/studies/{r.json()['id']}")
    assert study["n_items"] == 4 and study["n_jobs"] == 4 and len(study["sweeps"]) == 1
    assert sweeps["sweep"]["points"][2]["job_id"] in study["jobs"]            # the shared point is one job
    # flagged: exactly the jobs whose results carry warnings, the whirling one among them
    warnings = {j: client.get(f"/simulations/{j}/result").json()["summary"]["warnings"] for j in study["jobs"]}
    assert study["flagged"] == {j: w for j, w in warnings.items() if w}
    assert {w["code"] for ws in study["flagged"].values() for w in ws} >= {"dry_whirl", "contact_law_exceeded"}
    assert study["id"] in [s["id"] for s in client.get("/studies").json()["items"]]
    assert study["id"] in [s["id"] for s in client.get("/studies", params={"status": "succeeded"}).json()["items"]]
    assert client.get("/studies", params={"status": "running"}).json()["total"] == 0


def test_compare_healthy_with_rubbing(live, job, sweeps):
    client, _ = live
    result = client.get(f"/simulations/{job['id']}/result").json()
    rub_job = sweeps["sweep"]["points"][1]["job_id"]
    cmp = client.get("/compare", params={"ids": f"{job['id']},{rub_job}"}).json()
    assert cmp["ids"] == [job["id"], rub_job] and len(cmp["keys"]) == len(FINGERPRINT_KEYS)
    by_key = {k["key"]: k for k in cmp["keys"]}
    assert by_key["omega_L"]["differs"] is False and by_key["omega_L"]["unit"] == "rad/s"
    assert by_key["HP_turbine_disc.x.rms"]["values"][0] == result["fingerprint"]["HP_turbine_disc.x.rms"]["value"]
    assert set(cmp["differing"]) == {k for k, v in by_key.items() if v["differs"]} and cmp["differing"]


def test_failed_job_answers_409(live, job):
    """A fixed step far beyond the RK4 stability limit diverges: its result is a 409."""
    client, _ = live
    r = client.post("/simulations", json={"preset": "paper", "overrides": {**SHORT, "simulation.step": 1e-3}})
    failed = finished(client, r.headers["location"].removeprefix("/api/v1"), status="failed")
    assert "diverged" in failed["error"]
    for path in ("result", "channels", "download"):
        refused = client.get(f"/simulations/{failed['id']}/{path}")
        assert refused.status_code == 409 and refused.json()["status"] == "failed"
        assert "diverged" in refused.json()["error"]
    assert client.get("/compare", params={"ids": f"{job['id']},{failed['id']}"}).status_code == 409


def test_script_example(live, tmp_path):
    """The script users' example, against this server."""
    client, senv = live
    table = tmp_path / "impact.csv"
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "speed_sweep.py"),
                          "--url", str(client.base_url).removesuffix("/api/v1/"), "--csv", str(table)],
                         capture_output=True, text=True, timeout=180, env=senv.env())
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()      # progress lines (rewritten with \r), then the table
    end = next(i for i, line in enumerate(lines) if line.startswith("sweep "))
    assert end >= 1 and "%" in lines[0] and "succeeded" in lines[end]
    assert "LP peak force [N]" in lines[end + 1] and len(lines) == end + 2 + 6
    assert all(row.split()[-1] in ("none", "partial", "full_annular") for row in lines[end + 2:])
    saved = list(csv.reader(table.open()))
    assert saved[0][0] == "omega_L [rad/s]" and [float(r[0]) for r in saved[1:]] == [150, 175, 200, 225, 250, 275]
