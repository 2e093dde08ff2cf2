"""Run-up answers of a simulated result through the live API and a real worker, on both
deployments: a constant-speed `paper` run (its keyphasor from the speed profile the speed_L/H
channels sample), its Bode vectors against a least-squares fit per
window, the cascade's largest line, keyphasor marks in the channels and orbit answers, the
centreline's gravity note, 422 at the field, 409 for a result without arrays; and the run-up of
issue 17 (shortened) answering its Bode in speeds, amplitudes and phases."""

from __future__ import annotations

import numpy as np
import pytest
from deployments import live_api, wait_until

OMEGA_L, OMEGA_H = 200.0, 240.0
RUN = {"simulation.duration": 0.6, "simulation.discard": 0.1, "simulation.sample_rate": 5000}


@pytest.fixture(scope="module")
def live(module_service_env):
    with live_api(module_service_env, "runup") as client:
        yield client


def _run(client, storage=None, **overrides) -> str:
    body = {"preset": "paper", "overrides": {**RUN, **overrides}, **({"storage": storage} if storage else {})}
    r = client.post("/simulations", json=body)
    assert r.status_code in (200, 202), r.text
    job_id = r.json()["id"]
    done = wait_until(lambda: (b := client.get(f"/simulations/{job_id}").json())["status"] in ("succeeded", "failed")
                      and b, 300, interval=0.3, what=f"job {job_id}")
    assert done["status"] == "succeeded", done
    return job_id


@pytest.fixture(scope="module")
def job(live):
    return _run(live)


def _lines(t, x, omegas):
    """(amplitude, phase lag [deg]) of each line cos(w t - phi) by least squares (with a mean)."""
    basis = np.column_stack([f(w * t) for w in omegas for f in (np.cos, np.sin)] + [np.ones_like(t)])
    c = np.linalg.lstsq(basis, x, rcond=None)[0]
    return [(np.hypot(c[2 * k], c[2 * k + 1]), np.degrees(np.arctan2(c[2 * k + 1], c[2 * k])) % 360)
            for k in range(len(omegas))]


# The run has not settled (its 1X_H vector still moves by 30 % over 0.5 s), so each vector is
# checked against a least-squares fit of the 1X_H and 1X_L lines to the samples of its own six
# HP revolutions (six hold a whole number of LP cycles, 200 / 240 x 6 = 5: no 1X_L leakage).
# Both read the same samples and differ by the transient's leakage and the resampling: 0.1 %
# and 0.1 degree.  The phase is referenced to the scenario's angle, omega_H t (t = 0 at start).
def test_bode_of_a_simulated_result_matches_least_squares_per_window(live, job):
    r = live.get(f"/simulations/{job}/bode", params={"channel": "LP_turbine_disc.x", "rotor": "HP", "order": 1,
                                                       "revolutions": 6})
    assert r.status_code == 200, r.text
    bode = r.json()
    assert bode["keyphasor"]["source"] == "speed channel" and "speed profile" in bode["keyphasor"]["phase_reference"]
    assert bode["revolutions_per_window"] == 6
    assert bode["n_points"] == 3
    np.testing.assert_allclose(bode["speed_rad_s"], OMEGA_H, rtol=1e-9)
    np.testing.assert_allclose(bode["speed_rpm"], OMEGA_H * 30 / np.pi, rtol=1e-9)
    raw = live.get(f"/simulations/{job}/channels", params={"names": "LP_turbine_disc.x", "max_points": 5000}).json()
    assert raw["bucket_size"] == 1
    t, x = np.array(raw["t"]), np.array(raw["channels"]["LP_turbine_disc.x"]["values"])
    half = 3 * 2 * np.pi / OMEGA_H
    for centre, amplitude, phase in zip(bode["time_s"], bode["amplitude"], bode["phase_lag_deg"]):
        inside = (t >= centre - half) & (t < centre + half)
        (ref_amplitude, ref_phase), _ = _lines(t[inside], x[inside], (OMEGA_H, OMEGA_L))
        assert amplitude == pytest.approx(ref_amplitude, rel=1e-3)
        assert abs((phase - ref_phase + 180) % 360 - 180) < 0.1
    assert bode["units"]["amplitude_um_pk_pk"] == "um pk-pk" and len(bode["amplitude_mils_pk_pk"]) == 3
    polar = live.get(f"/simulations/{job}/polar", params={"rotor": "HP", "revolutions": 6}).json()
    assert polar["plot"] == "polar" and polar["amplitude"] == bode["amplitude"]


def test_cascades_and_centreline_of_a_simulated_result(live, job):
    cascade = live.get(f"/simulations/{job}/cascade", params={"window_s": 0.1, "axis": "order"}).json()
    assert cascade["n_windows"] >= 5 and cascade["units"]["order"] == "-"
    orders = np.array(cascade["order"])     # of the LP rotor: 1X_H, the largest line, at 240 / 200 = 1.2
    step = orders[1] - orders[0]
    assert np.abs(orders[np.argmax(cascade["amplitude"], axis=1)] - OMEGA_H / OMEGA_L).max() <= step
    full = live.get(f"/simulations/{job}/full-cascade", params={"station": "LP_turbine_disc", "window_s": 0.1}).json()
    assert min(full["forward_share"]) > 0.5 and full["frequency_hz"][0] < 0 < full["frequency_hz"][-1]
    line = live.get(f"/simulations/{job}/centerline", params={"station": "LP_turbine_disc"}).json()
    assert line["gravity"] is False and "gravity is off" in line["note"] and line["n_points"] >= 10


def test_keyphasor_marks_in_the_channels_and_orbit_answers(live, job):
    channels = live.get(f"/simulations/{job}/channels", params={"names": "LP_turbine_disc.x"}).json()
    for rotor, omega in (("LP", OMEGA_L), ("HP", OMEGA_H)):
        marks = channels["keyphasor"][rotor]
        assert marks["source"] == "speed channel"          # the constant profile, in closed form
        np.testing.assert_allclose(np.diff(marks["times_s"]), 2 * np.pi / omega, rtol=1e-9)
    orbit = live.get(f"/simulations/{job}/orbit", params={"max_points": 300}).json()
    dots = orbit["keyphasor"]["LP"]
    assert len(dots["times_s"]) == len(dots["x"]) >= 1 and dots["times_s"][0] >= orbit["t_start"]


@pytest.mark.parametrize("route, params, loc", [
    ("bode", {"rotor": "LPT"}, "rotor"),
    ("bode", {"order": 0.37}, "order"),
    ("bode", {"channel": "LP_turbine_disc.z"}, "channel"),
    ("cascade", {"window_s": 5.0}, "window_s"),
    ("full-cascade", {"station": "nowhere"}, "station"),
    ("centerline", {"revolutions": 1000}, "revolutions"),
])
def test_bad_queries_are_422_at_the_field(live, job, route, params, loc):
    r = live.get(f"/simulations/{job}/{route}", params=params)
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"] == ["query", loc]


def test_a_result_without_arrays_answers_409(live):
    job_id = _run(live, storage={"policy": "fingerprint"}, **{"operating.omega_L": 210.0})   # not the job's hash
    r = live.get(f"/simulations/{job_id}/bode")
    assert r.status_code == 409 and "recompute" in r.json()


# issue 17's run-up (150 -> 350 rad/s LP, 180 -> 420 rad/s HP) over 1 s instead of 10: the
# Bode of its LP turbine disc against the LP keyphasor follows the ramp in speed
def test_bode_of_the_issue_run_up(live):
    job_id = _run(live, **{"operating.omega_L": 150.0, "operating.omega_H": 180.0, "operating.profile.kind": "ramp",
                           "operating.profile.omega_L_end": 350.0, "operating.profile.omega_H_end": 420.0,
                           "simulation.duration": 1.0})
    r = live.get(f"/simulations/{job_id}/bode", params={"channel": "LP_turbine_disc.x", "rotor": "LP", "order": 1})
    assert r.status_code == 200, r.text
    bode = r.json()
    assert bode["keyphasor"]["source"] == "speed channel" and bode["n_points"] > 20
    speed = np.array(bode["speed_rad_s"])
    assert np.all(np.diff(speed) > 0) and 150.0 < speed[0] < 180.0 and 330.0 < speed[-1] < 350.0
    # the ramp's speed at each vector's centre (omega_L = 150 + 200 t), within the window's half
    np.testing.assert_allclose(speed, 150.0 + 200.0 * np.array(bode["time_s"]), rtol=2e-3)
    np.testing.assert_allclose(bode["speed_rpm"], speed * 30 / np.pi, rtol=1e-12)
    amplitude = np.array(bode["amplitude"])
    assert np.all(amplitude > 0) and np.all(np.isfinite(amplitude))
    np.testing.assert_allclose(bode["amplitude_um_pk_pk"], 2e6 * amplitude, rtol=1e-12)
    phase = np.array(bode["phase_lag_deg"])
    assert np.all((phase >= 0) & (phase < 360))
    assert bode["units"]["speed_rpm"] == "rpm" and bode["units"]["phase_lag_deg"] == "deg"


# sweeps accept profiles (issue 17: "run-ups at several gaps"): two run-ups of `rub` at two HP
# gaps, each point a run-up result whose Bode follows the ramp; a profile field is a sweep axis
def test_a_sweep_of_run_ups_at_two_gaps(live):
    ramp = {**RUN, "operating.omega_L": 150.0, "operating.omega_H": 180.0, "operating.profile.kind": "ramp",
            "operating.profile.omega_L_end": 350.0, "operating.profile.omega_H_end": 420.0}
    r = live.post("/sweeps", json={"preset": "rub", "overrides": ramp,
                                   "axes": [{"path": "faults.rub.gap_H", "values": [1e-5, 3e-5]}]})
    assert r.status_code == 202, r.text
    sweep_id = r.json()["id"]
    wait_until(lambda: live.get(f"/sweeps/{sweep_id}").json()["status"] in ("succeeded", "failed"), 300,
               interval=0.5, what=f"sweep {sweep_id}")
    points = live.get(f"/sweeps/{sweep_id}/impact-map").json()["points"]
    assert len(points) == 2
    rms = []
    for point in points:
        bode = live.get(f"/simulations/{point['job_id']}/bode",
                        params={"channel": "HP_turbine_disc.x", "rotor": "HP", "order": 1}).json()
        speed = np.array(bode["speed_rad_s"])
        assert bode["keyphasor"]["source"] == "speed channel" and np.all(np.diff(speed) > 0)
        result = live.get(f"/simulations/{point['job_id']}/result").json()
        assert "speed_varies" in {w["code"] for w in result["summary"]["warnings"]}
        rms.append(result["fingerprint"]["rub_H.rms_force"]["value"])
    # both run-ups rub, each at its own gap (a different gap, a different rub)
    assert sorted(p["values"][0] for p in points) == [1e-5, 3e-5]
    assert min(rms) > 0.0 and rms[0] != rms[1]
    axis = live.post("/sweeps", json={"preset": "paper", "overrides": ramp, "axes": [
        {"path": "operating.profile.omega_L_end", "values": [300.0, 350.0]}]})
    assert axis.status_code == 202, axis.text
    refused = live.post("/sweeps", json={"preset": "paper", "overrides": ramp, "axes": [
        {"path": "operating.eta", "values": [1.0, 1.2]}]})
    assert refused.status_code == 422 and "operating" in refused.text, refused.text
