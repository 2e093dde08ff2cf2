"""Time integration: convergence, statistics under step halving, an analytic linear case,
divergence, progress, result channels, the CLI and the reduction.

The response is chaotic without preload (docs/model.md section 16.5): pointwise comparisons use
short windows, statistics use ensembles or a regular preset.  Measured facts quoted in the
comments are from this code at its default step h = 3.33e-5 s (loose_rub, 200/240 rad/s).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from sim_core.forces import RUB_N
from sim_core.angles import KIN_SPEED, angle_phases, constant_angles, kinematics_rows
from sim_core.crossings import hermite_root
from sim_core.integrator import (METHOD_RK4, METHOD_ALPHA, STATUS_BOUND, STATUS_NONFINITE, STATUS_OK, ForceElements,
                                 Schedule, _diverged, advance, contact_state, output_probes)
from sim_core.linear_part import linear_part
from sim_core.presets import build_scenario
from sim_core.result import SimulationResult
from sim_core.simulate import (CHUNK_STEPS, OUTPUT_STATIONS, RK4_STABILITY, SimulationDiverged, planned_steps,
                               prepare, run, simulate)
from sim_core.integrator import ALPHA_STABILITY
from sim_core.stations import PROFILE_CHANNELS

TURBINE_CHANNELS = ["LP_turbine_disc.x", "LP_turbine_disc.y", "HP_turbine_disc.x", "HP_turbine_disc.y"]
RUB_CHANNEL_NAMES = ["rub_L.force", "rub_H.force", "rub_L.contacts", "rub_H.contacts"]


def _sim(preset, **overrides):
    return simulate(build_scenario(preset=preset, overrides=overrides))


def _default_step(preset):
    return prepare(build_scenario(preset=preset, overrides={"simulation.duration": 0.01,
                                                            "simulation.discard": 0.0})).step


def line_amplitudes(t, x, omegas):
    """Amplitudes of the lines at exactly ``omegas`` [rad/s]: joint least-squares fit of
    cos/sin at each frequency plus a constant over the given window."""
    cols = [np.ones_like(t)]
    for w in omegas:
        cols += [np.cos(w * t), np.sin(w * t)]
    coef = np.linalg.lstsq(np.column_stack(cols), x, rcond=None)[0]
    return np.hypot(coef[1::2], coef[2::2])


def _peak_relative_difference(a, b, channel, t_max):
    m = a.t <= t_max + 1e-12
    x, y = a.channels[channel][m], b.channels[channel][m]
    return float(np.abs(x - y).max() / np.abs(y).max())


# ----------------------------------------------------------------------------- shared runs
@pytest.fixture(scope="module")
def loose_rub_short():
    """loose_rub at 200/240 rad/s, 0.12 s from t = 0, sampled at 10 kHz, default step."""
    return prepare(build_scenario(preset="loose_rub", overrides={
        "simulation.duration": 0.12, "simulation.discard": 0.0, "simulation.sample_rate": 10000.0}))


@pytest.fixture(scope="module")
def loose_rub_short_result(loose_rub_short):
    return run(loose_rub_short)


@pytest.fixture(scope="module")
def paper_with_progress():
    shares: list[float] = []
    prep = prepare(build_scenario(preset="paper", overrides={
        "simulation.duration": 0.1, "simulation.discard": 0.02}))
    return run(prep, shares.append), shares


# ----------------------------------------------------------------------------- (a) convergence
@pytest.mark.xfail(strict=True, reason=(
    "infeasible as specified: measured max|x_h - x_h/2| / peak = 0.12 (LP) and 0.06 (HP) over "
    "0.1 s. Two causes: (1) the default step (0.8 of the RK4 stability limit) is only "
    "~5e-3 accurate pointwise even before chaos acts (4e-3 after 10 ms, 5e-3 on the healthy "
    "paper preset); (2) chaos amplifies ~1e4 per 0.1 s (a 1e-12 m offset becomes 4e-4 of the "
    "peak at 0.1 s). See test_pointwise_convergence_order for what does hold."))
def test_step_halving_pointwise_over_first_tenth(loose_rub_short, loose_rub_short_result):
    half = build_scenario(preset="loose_rub", overrides={
        "simulation.duration": 0.12, "simulation.discard": 0.0, "simulation.sample_rate": 10000.0,
        "simulation.step": loose_rub_short.step / 2})
    fine = simulate(half)
    assert fine.info["step"] == loose_rub_short.step / 2
    for ch in TURBINE_CHANNELS:
        assert _peak_relative_difference(loose_rub_short_result, fine, ch, 0.1) <= 1e-4


@pytest.mark.parametrize("preset,window,min_ratio,finest_tol", [
    # smooth between sparse contact events: asymptotic RK4 (measured ratios 27-35, finest 8e-6)
    ("paper", 0.02, 8.0, 1e-4),
    # the looseness kink and Hertz w^1.5 are nonsmooth at every contact event, so RK4 drops to
    # low order there (measured ratios 2.8-3.7, finest 1.4e-5 .. 4e-5)
    ("loose", 0.01, 2.0, 1e-4),
])
def test_pointwise_convergence_order(preset, window, min_ratio, finest_tol):
    """Steps h/4, h/8, h/16 over a window too short for chaos to amplify: the differences of
    successive halvings shrink, and the finest pair agrees pointwise."""
    h = _default_step(preset)
    runs = [_sim(preset, **{"simulation.duration": window, "simulation.discard": 0.0,
                            "simulation.step": h / 2**k}) for k in (2, 3, 4)]
    for ch in TURBINE_CHANNELS:
        coarse = _peak_relative_difference(runs[0], runs[1], ch, window)
        finest = _peak_relative_difference(runs[1], runs[2], ch, window)
        assert finest <= finest_tol, ch
        assert coarse / finest >= min_ratio, ch


def test_pointwise_agreement_with_blade_rub():
    """With rub the successive halvings agree to a few 1e-4 of the peak over 10 ms but stop
    shrinking regularly: a blade that just grazes the casing at one step may miss it at the
    next, a discrete event (measured h/8 vs h/16: 1.2e-4 .. 3.5e-4; h/16 vs h/32 the same)."""
    h = _default_step("loose_rub")
    runs = [_sim("loose_rub", **{"simulation.duration": 0.01, "simulation.discard": 0.0,
                                 "simulation.step": h / 2**k}) for k in (3, 4)]
    assert max(runs[1].channels["rub_L.contacts"].max(), runs[1].channels["rub_H.contacts"].max()) > 0
    for ch in TURBINE_CHANNELS:
        assert _peak_relative_difference(runs[0], runs[1], ch, 0.01) <= 1e-3, ch


@pytest.mark.slow
@pytest.mark.parametrize("grazing_velocity", [1e-3, 1e-2])
def test_mean_rub_force_converges_under_step_halving(grazing_velocity):
    """docs/model.md section 16.6: halving the step must leave the statistics unchanged.

    From the default grazing floor (1e-3 m/s) up.  Below it the statistics are not
    step-converged: at 1e-4 m/s the mean HP rub force was 8.3 N at h and 12.4 N at h/2 (the
    grazing LN damper is stiffer than the step; see scenario.Rub.grazing_velocity).  8-member
    means over a stationary window (0.6-1.3 s), within 1 %: measured 13.450 +- 0.015 ->
    13.444 +- 0.011 N (1e-3 m/s) and 13.531 +- 0.009 -> 13.480 +- 0.019 N (1e-2 m/s, 0.38 %).
    (Before the gap-limited start a 10 % tolerance was needed for single runs over 0.2-0.5 s;
    from that start single runs there moved 1.2 % and 0.4 %.)
    """
    h = _default_step("loose_rub")
    means = []
    for step in (h, h / 2):
        r = _sim("loose_rub", **{"simulation.duration": 1.3, "simulation.discard": 0.6, "simulation.ensemble.size": 8,
                                 "simulation.step": step, "faults.rub.grazing_velocity": grazing_velocity})
        means.append(np.mean([m["rub_H.force"].mean() for m in r.member_channels()]))
    assert means[0] > 5.0                                  # the HP rub is engaged
    assert means[1] == pytest.approx(means[0], rel=0.01)


# ----------------------------------------------------------------------------- (b) spectral lines
@pytest.mark.slow
def test_steady_line_amplitudes_under_step_halving():
    """Lines at omega_L and omega_H of LP_turbine_disc.x within 1 % between h and h/2.

    The paper preset is used: its response is regular (not chaotic), so single runs are
    representative, which the offset run below checks.  loose_rub is too chaotic for a 1 %
    check in test time: over 4 runs with 3e-12 m offsets its 200 rad/s line (0.8 um) has a
    standard error of 4-6 %, so a 1 % comparison would need ~100 runs per step.
    """
    h = _default_step("paper")
    beat = 2 * np.pi / 40.0                      # common period of the 200 and 240 rad/s lines
    common = {"simulation.discard": 0.2, "simulation.duration": 0.2 + 3 * beat}
    coarse = _sim("paper", **common)
    perturbed = _sim("paper", **common, **{"simulation.initial_offset": 1e-11})
    fine = _sim("paper", **common, **{"simulation.step": h / 2})
    assert fine.info["step"] == pytest.approx(h / 2)
    omegas = (coarse.omega_L, coarse.omega_H)
    amps = [line_amplitudes(r.t, r.channels["LP_turbine_disc.x"], omegas) for r in (coarse, perturbed, fine)]
    assert np.all(amps[0] > 1e-6)                 # both lines present (5 um and 55 um measured)
    # regular response: a 1e-11 m offset moves the lines by < 1e-4 (measured 1e-9), so no ensemble
    np.testing.assert_allclose(amps[1], amps[0], rtol=1e-4)
    # docs/model.md 16.6 asks 0.5 % on peaks; 1 % on lines leaves room for the window (measured 0.1 %)
    np.testing.assert_allclose(amps[2], amps[0], rtol=1e-2)


# ----------------------------------------------------------------------------- (c) linear analytic case
def _no_elements(imb_col, imb_speed_me_phase):
    def e(width, dtype):
        return np.zeros((0, width), dtype)
    imb = np.asarray(imb_speed_me_phase, float).reshape(-1, 3)
    return ForceElements(e(4, np.int64), e(4, np.int64), e(5, float), e(2, np.int64), e(2, np.int64),
                         e(5, float), e(4, np.int64), e(4, np.int64), e(11, float),
                         np.asarray(imb_col, np.int64).reshape(-1, 2), np.ascontiguousarray(imb[:, 1:2]),
                         constant_angles(np.append(imb[:, 0], [0.0, 0.0]), np.append(imb[:, 2], [0.0, 0.0])))


def _advance(s, h, n_samples, steps_per_sample, lin, el, bound, out, method=METHOD_RK4):
    """One member, no rub: the kernel's records around plain arrays; a sample every
    ``steps_per_sample`` steps (on a step's end)."""
    n = s.size // 2
    S = s[None, :].copy()
    buf = np.zeros((1,) + out.shape)
    status = advance(S, Schedule(0.0, h, n_samples * steps_per_sample, 1.0 / (h * steps_per_sample), 0, 0, method),
                     lin, el, contact_state(1, el, n),
                     output_probes(np.eye(out.shape[1], n), bound, np.arange(n)), buf)
    out[:] = buf[0]
    s[:] = S[0]
    return status


class IsotropicOscillator:
    """x and y of a damped mass on isotropic springs, driven by a rotating imbalance
    m e w^2 (cos, sin)(w t + phase): z = x + i y solves z'' + 2 zeta wn z' + wn^2 z = F e^{i(wt + phase)}."""

    m, fn, zeta, w, me, phase = 2.0, 50.0, 0.05, 200.0, 1e-4, 0.3
    z0, v0 = 1e-5 + 2e-6j, -3e-3j

    def __init__(self):
        wn = 2 * np.pi * self.fn
        self.wn = wn
        k, c = self.m * wn**2, 2 * self.zeta * wn * self.m
        self.lin = linear_part(np.array([[k / self.m, 0, c / self.m, 0], [0, k / self.m, 0, c / self.m]]),
                               np.eye(2) / self.m, np.zeros(2))
        self.el = _no_elements([[0, 1]], [[self.w, self.me, self.phase]])

    def exact(self, t):
        wn, zeta, w = self.wn, self.zeta, self.w
        P = self.me * w * w / self.m * np.exp(1j * self.phase) / (wn**2 - w**2 + 2j * zeta * wn * w)
        l1, l2 = -zeta * wn + 1j * wn * np.sqrt(1 - zeta**2), -zeta * wn - 1j * wn * np.sqrt(1 - zeta**2)
        a, b = np.linalg.solve([[1, 1], [l1, l2]], [self.z0 - P, self.v0 - 1j * w * P])
        return P * np.exp(1j * w * t) + a * np.exp(l1 * t) + b * np.exp(l2 * t)

    def integrate(self, fs, n_samples, steps_per_sample, s0=None, method=METHOD_RK4):
        s = np.array([self.z0.real, self.z0.imag, self.v0.real, self.v0.imag]) if s0 is None else s0.copy()
        out = np.zeros((n_samples, 2))
        status = _advance(s, 1.0 / fs / steps_per_sample, n_samples, steps_per_sample, self.lin, self.el, 1e3, out,
                          method)
        return status, out[:, 0] + 1j * out[:, 1]


def test_rk4_fourth_order_on_linear_oscillator():
    osc = IsotropicOscillator()
    fs, ns = 1000.0, 100
    t = (np.arange(ns) + 1) / fs
    z = osc.exact(t)
    errors = []
    for sps in (4, 8, 16, 32):                    # wn h = 0.079 .. 0.0098
        status, got = osc.integrate(fs, ns, sps)
        assert status[0] == 0
        errors.append(np.abs(got - z).max() / np.abs(z).max())
    assert errors[0] < 2e-6                       # (wn h)^4 / 24 scale at wn h = 0.08
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    # asymptotic 2^4 = 16; the next term of the error expansion is O(h), < 10 % here (measured 16.00-16.03)
    np.testing.assert_allclose(ratios, 16.0, rtol=0.1)


def test_samples_inside_steps_keep_fourth_order():
    """Samples that fall inside steps (3.7 steps per sample interval, so at every share of a
    step) come from the cubic Hermite interpolant of the ends' positions and velocities: their
    error still falls 16-fold per halving of the step, as the step ends' own."""
    osc = IsotropicOscillator()
    fs, ns = 1000.0, 100
    z = osc.exact((np.arange(ns) + 1) / fs)
    errors = []
    for per_sample in (3.7, 7.4, 14.8, 29.6):
        h = 1.0 / (fs * per_sample)
        S = np.array([[osc.z0.real, osc.z0.imag, osc.v0.real, osc.v0.imag]])
        buf = np.zeros((1, ns, 2))
        status = advance(S, Schedule(0.0, h, planned_steps(ns / fs, fs, h), fs, 0, 0), osc.lin, osc.el,
                         contact_state(1, osc.el), output_probes(np.eye(2), 1e3, np.arange(2)), buf)
        assert status[:2] == (0, ns)
        errors.append(np.abs(buf[0, :, 0] + 1j * buf[0, :, 1] - z).max() / np.abs(z).max())
    assert errors[0] < 1e-5
    np.testing.assert_allclose(np.array(errors[:-1]) / np.array(errors[1:]), 16.0, rtol=0.15)


@pytest.mark.parametrize("share,bounded", [(0.98, True), (1.03, False)])
def test_rk4_stability_limit_on_imaginary_axis(share, bounded):
    """Undamped oscillator at h wn = share * 2 sqrt(2), the limit the driver's step uses."""
    wn = 2 * np.pi * 100.0
    lin = linear_part(np.array([[wn**2, 0.0]]), np.zeros((1, 0)), np.zeros(1))
    el = _no_elements(np.zeros((0, 2)), np.zeros((0, 3)))
    s = np.array([1e-5, 0.0])
    out = np.zeros((400, 1))
    status = _advance(s, share * RK4_STABILITY / wn, 400, 1, lin, el, 1e-3, out)[0]
    if bounded:
        # |R(i h wn)| = 0.87 < 1 and R(hA) is normal in (x, v/wn): |x| never exceeds its start
        assert status == 0 and np.abs(out).max() <= 1e-5
    else:
        # |R| = 1.23: 400 steps grow by ~1e36, past the 1e-3 bound
        assert status == STATUS_BOUND


def test_generalized_alpha_second_order_on_linear_oscillator():
    """The explicit generalized-alpha method (its force evaluated at the step start's own
    velocity, so the damping acts explicitly): the error falls 4-fold per halving of the step
    (measured 2.4e-4 at 8 steps per sample, ratios 4.10, 4.05, 4.03)."""
    osc = IsotropicOscillator()
    fs, ns = 1000.0, 100
    z = osc.exact((np.arange(ns) + 1) / fs)
    errors = []
    for sps in (8, 16, 32, 64):
        status, got = osc.integrate(fs, ns, sps, method=METHOD_ALPHA)
        assert status[0] == 0
        errors.append(np.abs(got - z).max() / np.abs(z).max())
    assert errors[0] < 5e-4
    np.testing.assert_allclose(np.array(errors[:-1]) / np.array(errors[1:]), 4.0, rtol=0.05)


@pytest.mark.parametrize("share,bounded", [(0.98, True), (1.03, False)])
def test_generalized_alpha_stability_limit(share, bounded):
    """Undamped oscillator at h wn = share * the limit the driver's step uses (1.762 at rho_b =
    0.3, Hulbert & Chung 1996): inside it the method damps the mode it cannot resolve."""
    assert ALPHA_STABILITY == pytest.approx(1.7624, abs=1e-4)
    wn = 2 * np.pi * 100.0
    lin = linear_part(np.array([[wn**2, 0.0]]), np.zeros((1, 0)), np.zeros(1))
    el = _no_elements(np.zeros((0, 2)), np.zeros((0, 3)))
    out = np.zeros((400, 1))
    status = _advance(np.array([1e-5, 0.0]), share * ALPHA_STABILITY / wn, 400, 1, lin, el, 1e-3, out, METHOD_ALPHA)[0]
    if bounded:
        assert status == 0 and np.abs(out[-50:]).max() < 0.7 * np.abs(out[:50]).max()   # measured 4.9e-6 of 1e-5
    else:
        assert status == STATUS_BOUND


# ----------------------------------------------------------------------------- (d) divergence
def test_divergence_names_time_and_channel():
    scenario = build_scenario(preset="paper", overrides={
        "simulation.duration": 0.1, "simulation.discard": 0.0, "simulation.sample_rate": 1000.0,
        "simulation.step": 1e-3})                 # ~30x the stable step: |R| ~ 1e5 per step
    prep = prepare(scenario)
    assert prep.step == 1e-3
    with pytest.raises(SimulationDiverged) as info:
        run(prep)
    exc = info.value
    assert 0.0 < exc.time_s <= 0.1
    assert f"t = {exc.time_s:.6f} s" in str(exc)
    assert exc.channel in prep.coordinate_names and exc.channel in str(exc)
    assert re.fullmatch(r"[A-Za-z0-9_]+\.[xy]", exc.channel)   # a station channel, not "coordinate i"


def test_divergence_check_names_the_first_offending_value_as_the_plain_rule_does():
    """The kernel's one-pass check against the rule it stands for: the first member with a
    non-finite value (anywhere in its state), else with a bounded coordinate beyond the bound."""
    def plain(S, bound, bounded):
        for m in range(S.shape[0]):
            bad = [i for i in range(S.shape[1]) if not math.isfinite(S[m, i])]
            if bad:
                return STATUS_NONFINITE, m, bad[0]
            beyond = [i for i in bounded if abs(S[m, i]) > bound]
            if beyond:
                return STATUS_BOUND, m, beyond[0]
        return STATUS_OK, 0, -1

    rng = np.random.default_rng(11)
    n, bound, bounded = 7, 1e-3, [1, 2, 5]
    probes = output_probes(np.eye(2, n), bound, bounded)
    seen = set()
    for _ in range(400):
        S = rng.uniform(-0.9e-3, 0.9e-3, (3, 2 * n))
        for _ in range(rng.integers(0, 3)):
            m, i = rng.integers(3), rng.integers(2 * n)
            S[m, i] = rng.choice([np.inf, -np.inf, np.nan, 2e-3, -5e-3, 1e300])
        expected = plain(S, bound, bounded)
        assert _diverged(S, probes) == expected, S
        seen.add(expected[0])
    assert seen == {STATUS_OK, STATUS_NONFINITE, STATUS_BOUND}


# ----------------------------------------------------------------------------- (e) progress
def test_progress_shares_increase_to_one(paper_with_progress):
    result, shares = paper_with_progress
    # 0.1 s of steps (the discarded 0.02 s included) in chunks of CHUNK_STEPS
    assert len(shares) == math.ceil(result.info["steps"] / CHUNK_STEPS) >= 2
    assert all(0.0 < s <= 1.0 for s in shares)
    assert all(b > a for a, b in zip(shares, shares[1:]))
    assert shares[-1] == 1.0


# ----------------------------------------------------------------------------- (f) result channels
def _expected_channels():
    return {f"{st}.{d}" for st in OUTPUT_STATIONS for d in ("x", "y")} | set(RUB_CHANNEL_NAMES) | set(PROFILE_CHANNELS)


def test_result_channels_time_base_and_disabled_rub(paper_with_progress):
    result, _ = paper_with_progress
    assert set(result.channels) == _expected_channels()
    fs = result.sample_rate
    assert result.t.size == round((0.1 - 0.02) * fs)
    assert result.t[0] > 0.02 and result.t[0] == pytest.approx(0.02 + 1 / fs, abs=1e-12)
    np.testing.assert_allclose(np.diff(result.t), 1 / fs, rtol=1e-9)
    for name, values in result.channels.items():
        assert values.shape == result.t.shape, name
        assert np.all(np.isfinite(values)), name
    for name in RUB_CHANNEL_NAMES:                # rub disabled in the paper preset
        assert np.all(result.channels[name] == 0.0), name
    assert np.abs(result.channels["LP_turbine_disc.x"]).max() > 1e-6


def test_result_rub_channels_when_rub_enabled(loose_rub_short, loose_rub_short_result):
    result = loose_rub_short_result
    assert set(result.channels) == _expected_channels()
    assert result.t[0] == pytest.approx(1e-4, abs=1e-12)
    for rotor in ("L", "H"):
        n_blades = int(loose_rub_short.el.rub_par[("LH").index(rotor), RUB_N])
        contacts = result.channels[f"rub_{rotor}.contacts"]
        force = result.channels[f"rub_{rotor}.force"]
        assert np.all(contacts == np.round(contacts)) and contacts.min() >= 0 and contacts.max() <= n_blades
        assert np.all(force >= 0.0)
        assert np.all((force > 0) == (contacts > 0))   # a force exactly when a blade pushes
    n_bearings = loose_rub_short.el.bearing_dof.shape[0]
    ph = np.zeros((kinematics_rows(loose_rub_short.el.angles), 4))
    angle_phases(loose_rub_short.el.angles, 0.0, ph)
    assert ph[n_bearings + 1, KIN_SPEED] == 240.0
    assert np.mean(result.channels["rub_H.contacts"] > 0) > 0.05     # HP blades rub (21 % measured)


# ----------------------------------------------------------------------------- (g) CLI
def _cli():
    exe = shutil.which("dualrotor")
    return [exe] if exe else [sys.executable, "-m", "dualrotor.cli"]


CLI_SETS = ["--preset", "paper", "--set", "simulation.duration=0.1", "--set", "simulation.discard=0.02"]


def test_cli_simulate_writes_npz(tmp_path):
    out = tmp_path / "F.npz"
    proc = subprocess.run(_cli() + ["simulate", *CLI_SETS, "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"wrote {out} (t and "), proc.stdout     # the path, absolute
    with np.load(out, allow_pickle=False) as data:
        files = set(data.files)
        assert {"t", "scenario"} | _expected_channels() <= files
        t = data["t"]
        scenario = json.loads(str(data["scenario"]))
        x = data["LP_turbine_disc.x"]
    assert t.size == 800 and x.shape == t.shape
    assert scenario["simulation"]["duration"] == 0.1 and scenario["simulation"]["discard"] == 0.02
    assert scenario["name"] == "paper"
    assert SimulationResult.from_npz(str(out)).channels.keys() >= _expected_channels()


def test_cli_simulate_json_summary(monkeypatch, capsys):
    import importlib.util

    from dualrotor import cli

    if importlib.util.find_spec("sim_core.signatures") is None:
        # the fingerprint lands with sim_core.signatures; until then it is not tested here
        monkeypatch.setattr(cli, "_fingerprint", lambda result: {})
    assert cli.main(["simulate", *CLI_SETS, "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary["channels"]) == _expected_channels()
    for name, facts in summary["channels"].items():
        assert facts["peak"] >= facts["rms"] >= 0.0, name
    assert summary["channels"]["LP_turbine_disc.x"]["peak"] > 1e-6
    for rotor in ("rub_L", "rub_H"):
        assert summary["rub"][rotor] == {"rms_force_N": 0.0, "contact_fraction": 0.0, "peak_force_N": 0.0}
    assert summary["wall_time_s"] > 0.0
    assert summary["step_s"] > 0.0
    # every step up to the last sample at 0.1 s (discarded part included) is counted: the
    # last one may end past it
    assert 0.1 - 1e-9 * summary["step_s"] <= summary["steps"] * summary["step_s"] < 0.1 + summary["step_s"]


# ----------------------------------------------------------------------------- (h) reduction vs full mesh
@pytest.mark.slow
@pytest.mark.parametrize("preset,step_divisor,tol", [
    # the reduced run at h/4 isolates the reduction: measured <= 1.0 % over 0.02 s.  At the
    # default step the difference is 6 % (LP) / 4.6 % (HP), mostly the reduced run's own step
    # error (see test_pointwise_convergence_order); on the paper preset 1.5 % at the default step.
    ("loose_rub", 4, 0.02),
])
def test_reduced_model_follows_full_mesh_over_short_window(preset, step_divisor, tol):
    """Craig-Bampton (interior modes <= 3 kHz) vs the full mesh, pointwise over the first 0.02 s.

    Only a short window is compared pointwise: the response is chaotic (a 1e-12 m offset
    grows ~1e4-fold per 0.1 s in loose_rub), so the two models separate after that and agree
    only in statistics (checked in bench/simulate.py).  The dropped modes above 3 kHz perturb
    each contact impact slightly, hence a few per cent rather than the 1e-4 of step halving.
    """
    window = 0.02
    common = {"simulation.duration": window, "simulation.discard": 0.0}
    h = _default_step(preset)
    reduced = _sim(preset, **common, **{"simulation.step": h / step_divisor})
    full = _sim(preset, **common, **{"simulation.reduction.enabled": False})
    assert full.info["reduction"]["modes"] == 0 and reduced.info["reduction"]["modes"] > 0
    for ch in TURBINE_CHANNELS:
        assert _peak_relative_difference(reduced, full, ch, window) <= tol, ch


# ----------------------------------------------------------------------------- (i) dead-zone crossings
def test_hermite_root_matches_numpy_roots():
    """The crossing share is the root in [0, 1] of the cubic Hermite interpolant (numpy twin:
    np.roots of the same cubic)."""
    rng = np.random.default_rng(7)
    found = 0
    for _ in range(200):
        g0, g1 = rng.normal(size=2)
        if g0 * g1 >= 0.0:
            continue
        m0, m1 = rng.normal(0.0, 0.5, 2)
        # the same cubic in monomial form: (2g0 + m0 - 2g1 + m1) x^3 + (-3g0 - 2m0 + 3g1 - m1) x^2 + m0 x + g0
        roots = np.roots([2 * g0 + m0 - 2 * g1 + m1, -3 * g0 - 2 * m0 + 3 * g1 - m1, m0, g0])
        real = np.sort(roots[(np.abs(roots.imag) < 1e-12) & (roots.real >= 0) & (roots.real <= 1)].real)
        if real.size != 1:                        # bisection finds one of several roots: skip those
            continue
        assert hermite_root(g0, g1, m0, m1) == pytest.approx(real[0], abs=1e-8)
        found += 1
    assert found > 50


class DeadZoneOscillator:
    """A mass on the loose-pedestal law against a fixed coordinate: k_p2 outside the dead zone
    [0, delta_1], nothing inside, damping c_p2 outside only, so the damping force jumps at each
    edge.  Driven by a rotating imbalance in x, it crosses the edges ~4 times per period."""

    m, k_p2, c_p2, delta_1, w, me = 1.0, 4e6, 200.0, 5e-5, 900.0, 2e-4

    def __init__(self):
        # coordinates: 0 = mass (x), 1 = fixed casing; the loose force acts in column 0 / 1
        self.lin = linear_part(np.zeros((2, 4)), np.array([[1.0 / self.m, 0.0], [0.0, 0.0]]), np.zeros(2))
        el = _no_elements([[0, 1]], [[self.w, self.me, 0.0]])
        fields = el._asdict()
        fields.update(loose_dof=np.array([[0, 1]], np.int64), loose_col=np.array([[0, 1]], np.int64),
                      loose_par=np.array([[0.0, 0.0, self.k_p2, self.c_p2, self.delta_1]]))
        self.el = ForceElements(**fields)

    def integrate(self, steps_per_sample, n_samples=300, fs=2000.0, method=METHOD_RK4):
        s = np.array([-2e-5, 0.0, 0.0, 0.0])
        out = np.zeros((n_samples, 2))
        status = _advance(s, 1.0 / fs / steps_per_sample, n_samples, steps_per_sample, self.lin, self.el, 1.0, out,
                          method)
        assert status[0] == 0
        return out[:, 0]


def test_dead_zone_crossings_keep_fourth_order():
    """Splitting the step at each crossing restores RK4's order: over three halvings the error
    falls ~10-fold per halving (measured 3.6e-4, 2.1e-5, 5.2e-6, 3.3e-7 at 16..128 steps per
    sample; 16 would be asymptotic RK4; the slower halvings are steps in which the pedestal
    touches an edge and turns back, two crossings that end in the same branch).  Without the
    split the jump in the damping force leaves a first-order error at every crossing."""
    osc = DeadZoneOscillator()
    ref = osc.integrate(1024)
    assert ref.min() < 0.0 < osc.delta_1 < ref.max()          # both edges are crossed
    errors = [np.abs(osc.integrate(sps) - ref).max() / np.abs(ref).max() for sps in (16, 32, 64, 128)]
    mean_ratio = (errors[0] / errors[-1]) ** (1.0 / 3.0)
    assert mean_ratio > 8.0, errors                           # second order would give 4
    assert errors[-1] < 1e-6


def test_dead_zone_crossings_keep_generalized_alpha_second_order():
    """The generalized-alpha method splits its steps at the crossings too, and starts again at
    each one from the acceleration in the new branch: its error falls ~4-fold per halving once
    the steps resolve the grazing crossings (measured 9.4e-3, 2.4e-3, 5.3e-4 at 64..256 steps per
    sample; at 16-32 a grazing touch of an edge is decided differently, 0.06-0.12).  RK4 at the
    same steps is ~1000x more accurate: the method is for runs whose statistics its step check
    accepts (docs/validation.md, "Step convergence")."""
    osc = DeadZoneOscillator()
    ref = osc.integrate(1024)
    assert np.abs(osc.integrate(1024, method=METHOD_ALPHA) - ref).max() < 1e-4 * np.abs(ref).max()
    errors = [np.abs(osc.integrate(sps, method=METHOD_ALPHA) - ref).max() / np.abs(ref).max()
              for sps in (64, 128, 256)]
    assert (errors[0] / errors[-1]) ** 0.5 > 3.5, errors
    assert errors[-1] < 1e-3


# ----------------------------------------------------------------------------- (j) ensembles, step check, warnings
ENSEMBLE_RUN = {"simulation.duration": 0.3, "simulation.discard": 0.1}


@pytest.fixture(scope="module")
def loose_ensemble():
    return _sim("loose", **ENSEMBLE_RUN, **{"simulation.ensemble.size": 3})


@pytest.mark.parametrize("method", ["rk4", "generalized_alpha"])
@pytest.mark.parametrize("preset", ["rub", "loose"])
def test_ensemble_member_one_is_the_single_run(preset, method):
    """Member 1 starts unperturbed and is integrated in the same kernel call as the others,
    yet exactly as the single run: the same operations, and a step split at a dead-zone
    crossing is redone for the crossing member alone (with looseness every member crosses
    edges at its own instants)."""
    common = {"simulation.duration": 0.05, "simulation.discard": 0.0, "simulation.method": method}
    single = _sim(preset, **common)
    ensemble = _sim(preset, **common, **{"simulation.ensemble.size": 3})
    for name, values in single.channels.items():
        np.testing.assert_array_equal(ensemble.channels[name], values)
    for member in ensemble.members:
        assert np.abs(member["HP_turbine_disc.x"] - single.channels["HP_turbine_disc.x"]).max() > 0.0


def test_loose_ensemble_members_separate(loose_ensemble):
    # the perturbed loose members separate (chaotic response) but stay of one size
    x = [m["bearing3_pedestal.x"] for m in loose_ensemble.member_channels()]
    assert np.abs(x[1] - x[0]).max() > 1e-3 * np.abs(x[0]).max()
    assert np.std(x[1]) == pytest.approx(np.std(x[0]), rel=0.5)


def test_ensemble_fingerprint_carries_spread(loose_ensemble):
    from sim_core.ensemble import member_fingerprints

    ef = loose_ensemble.info["ensemble_fingerprint"]
    fps = member_fingerprints(loose_ensemble)
    values = [fp["bearing3_pedestal.x.rms"] for fp in fps]
    entry = ef["bearing3_pedestal.x.rms"]
    assert entry["mean"] == pytest.approx(np.mean(values), rel=1e-12)
    assert entry["std"] == pytest.approx(np.std(values), rel=1e-12)
    assert entry["min"] == min(values) and entry["max"] == max(values)
    assert entry["std"] > 0.0
    assert ef["rub_H.class"] == {"mode": "none", "values": ["none"]}


def test_a_job_s_fingerprint_is_its_result_s_computed_once():
    """``simulate_and_fingerprint`` hands back member 1's fingerprint from the members' (an
    ensemble computes them for its statistics; a job does not compute it again): bit for bit
    what ``fingerprint`` gives for the result, and for the single run, which member 1 is; a
    signal's phase-line fit does not depend on the other signals fitted with it."""
    from sim_core.signatures import fingerprint
    from sim_core.simulate import simulate_and_fingerprint

    common = {**ENSEMBLE_RUN, "simulation.duration": 0.2}
    ensemble, job_fingerprint = simulate_and_fingerprint(build_scenario("rub", None, {
        **common, "simulation.ensemble.size": 3}))
    single, single_fingerprint = simulate_and_fingerprint(build_scenario("rub", None, common))
    assert job_fingerprint == fingerprint(ensemble) == single_fingerprint == fingerprint(single)
    assert sum(1 for key in job_fingerprint if key.endswith("_phase") and job_fingerprint[key] is not None) >= 8


def test_ensemble_npz_round_trip_and_old_files(loose_ensemble):
    back = SimulationResult.from_npz(loose_ensemble.to_npz_bytes())
    assert back.ensemble_size == 3 and back.warnings == loose_ensemble.warnings
    np.testing.assert_array_equal(back.members[1]["inner_casing.x"], loose_ensemble.members[1]["inner_casing.x"])
    assert set(back.channels) == set(loose_ensemble.channels)
    # a file written before ensembles and warnings: one member, no warnings
    import io
    buf = io.BytesIO()
    np.savez(buf, t=loose_ensemble.t, **loose_ensemble.channels, scenario=np.array(json.dumps(loose_ensemble.scenario)),
             info=np.array("{}"))
    old = SimulationResult.from_npz(buf.getvalue())
    assert old.ensemble_size == 1 and old.warnings == [] and set(old.channels) == set(loose_ensemble.channels)


def test_multistable_from_rub_classes_and_two_groups():
    from sim_core.ensemble import multistable_reasons
    from sim_core.signatures import FINGERPRINT_KEYS

    def fp(cls, rms):
        out = dict.fromkeys(FINGERPRINT_KEYS)
        out.update({"rub_H.class": cls, "rub_L.class": "none", "rub_H.rms_force": rms})
        return out

    assert multistable_reasons([fp("partial", 19.0), fp("partial", 19.5), fp("partial", 18.8)]) == []
    assert "rub_H members in classes full_annular, partial" in multistable_reasons(
        [fp("partial", 19.0), fp("full_annular", 19.2)])
    reasons = multistable_reasons([fp("partial", 19.0), fp("partial", 19.4), fp("partial", 46.6)])
    assert len(reasons) == 1 and reasons[0].startswith("rub_H.rms_force in two groups")


def test_check_step_reports_differences_and_warns():
    """check_step runs the h/2 twin; differences beyond 1 % raise step_not_converged.  At
    1.15x the default step (0.92 of the RK4 limit) the healthy preset moves by more than 1 %."""
    h = _default_step("paper")
    r = _sim("paper", **{"simulation.duration": 0.2, "simulation.discard": 0.1, "simulation.sample_rate": 2000.0,
                         "simulation.check_step": True, "simulation.step": 1.2 * h})
    check = r.info["step_check"]
    assert check["half_step_s"] == pytest.approx(check["step_s"] / 2)
    assert check["max_relative"] > 0.01 and check["not_converged"]
    codes = [w["code"] for w in r.warnings]
    assert codes == ["step_not_converged"]
    assert set(r.warnings[0]) == {"code", "message", "time_s", "channel"}
    # its window starts at 0.1 s, long before the start transient has decayed: the message says so
    assert "before the slowest linear mode has decayed to 10 % (0.54 s)" in r.warnings[0]["message"]
    d = check["differences"]["LP_turbine_disc.x.rms"]
    assert d["relative"] == pytest.approx(abs(d["h_half"] - d["h"]) / max(abs(d["h"]), abs(d["h_half"])))


def test_ensemble_size_on_the_cli():
    proc = subprocess.run(_cli() + ["simulate", *CLI_SETS, "--set", "simulation.ensemble.size=2", "--json", "--quiet"],
                          capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["ensemble_size"] == 2
    assert set(summary["ensemble_fingerprint"]["LP_turbine_disc.x.rms"]) == {"mean", "std", "min", "max"}


# ----------------------------------------------------------------------------- (k) the start
def _initial_gap_share(prep):
    """Largest initial disc-casing distance of each rub over its gap (from the start state)."""
    out = []
    for rub in prep.model.rubs:
        c = {d: prep.reduction.T[getattr(rub.disc, d)] - prep.reduction.T[getattr(rub.casing, d)] for d in "xy"}
        n = prep.n_coordinates
        out.append(math.hypot(c["x"] @ prep.s0[:n], c["y"] @ prep.s0[:n]) / rub.gap)
    return out


def test_gap_limited_start_stays_inside_the_gaps():
    common = {"simulation.duration": 0.01, "simulation.discard": 0.0}
    linear = prepare(build_scenario(preset="loose_rub", overrides={**common, "simulation.initial_state": "linear_steady"}))
    limited = prepare(build_scenario(preset="loose_rub", overrides=common))
    assert limited.info["initial_state"] == "gap_limited"
    # the unlimited linear orbit passes through the casing (measured at 200/240 rad/s: HP disc
    # 1.85 gaps out at t = 0, orbit radius bound 2.6 gaps; 4.6 gaps in rub at 250/250 rad/s)
    assert max(_initial_gap_share(linear)) > 1.5
    assert 1.0 / limited.info["initial_orbit_scale"] > 2.5
    assert max(_initial_gap_share(limited)) <= 0.9 + 1e-9
    assert 0.0 < limited.info["initial_orbit_scale"] < 1.0
    # without rub the gap-limited start is the linear steady state
    paper = prepare(build_scenario(preset="paper", overrides=common))
    paper_linear = prepare(build_scenario(preset="paper", overrides={**common, "simulation.initial_state": "linear_steady"}))
    assert paper.info["initial_orbit_scale"] == 1.0
    np.testing.assert_array_equal(paper.s0, paper_linear.s0)


@pytest.mark.slow
def test_rub_attractor_from_default_start_matches_rest():
    """rub at eta = 1, omega_L = 250 rad/s: the default start lands where a start from rest
    does (measured: full annular, HP RMS force 19.2-19.3 N from both, 3-4 members each), not on
    the partial rub the unlimited linear start selected (RMS 38-45 N), or the result says
    multistable."""
    common = {"operating.omega_L": 250.0, "operating.eta": 1.0, "simulation.ensemble.size": 3}
    runs = {start: _sim("rub", **common, **{"simulation.initial_state": start}) for start in ("gap_limited", "rest")}
    stats = {}
    for start, r in runs.items():
        ef = r.info["ensemble_fingerprint"]
        stats[start] = (ef["rub_H.class"]["values"], ef["rub_H.rms_force"])
    if any(w["code"] == "multistable" for r in runs.values() for w in r.warnings):
        return
    assert stats["gap_limited"][0] == stats["rest"][0]
    a, b = stats["gap_limited"][1], stats["rest"][1]
    spread = max(a["max"] - a["min"], b["max"] - b["min"], 0.01 * a["mean"])
    assert abs(a["mean"] - b["mean"]) <= 2.0 * spread


# ----------------------------------------------------------------------------- (l) step halving per preset family
# every fingerprint value of each preset family under halving: tests/test_sim_core/test_step_convergence.py
@pytest.mark.slow
def test_step_halving_loose_within_the_ensemble_spread():
    """loose at 200/200 rad/s, 8 members: the loose pedestal's mean, 1X and 2X lines and the
    inner casing's peak-to-peak at h and h/2 agree within the ensemble's spread (the previous
    integrator moved the 1X line by +17 % under halving, far outside it).  Measured with 8
    members: mean 24.3 +- 1.1 -> 23.6 +- 0.7 um, 1X 5.93 +- 0.24 -> 6.23 +- 0.17 um, 2X 0.21 +-
    0.04 -> 0.15 +- 0.03 um, p-p 0.202 +- 0.023 -> 0.213 +- 0.023 um (+- standard error)."""
    h = _default_step("loose")
    stats = []
    for step in (h, h / 2):
        r = _sim("loose", **{"operating.omega_H": 200.0, "simulation.step": step, "simulation.ensemble.size": 8})
        rows = []
        for m in r.member_channels():
            x = m["bearing3_pedestal.x"]
            rows.append([x.mean(), *line_amplitudes(r.t, x - x.mean(), (200.0, 400.0)), np.ptp(m["inner_casing.x"])])
        stats.append(np.array(rows))
    a, b = stats
    # the members scatter (chaotic response): the means agree within three combined standard
    # errors (a 0.3 % chance of a false alarm per statistic), or within 1 %
    sem = np.hypot(a.std(0, ddof=1), b.std(0, ddof=1)) / math.sqrt(len(a))
    assert np.all(sem > 0.0)
    diff = np.abs(a.mean(0) - b.mean(0))
    assert np.all(diff <= np.maximum(3.0 * sem, 0.01 * np.abs(a.mean(0)))), (a.mean(0), b.mean(0), sem)


def test_cli_run_up_of_the_issue_with_a_progress_bar(tmp_path):
    """The run-up command of issue 17 at a tenth of its duration (the full 10 s: docs/model.md
    section 17): the progress bar reaches 100 % and the file carries the speed channels."""
    out = tmp_path / "runup.npz"
    proc = subprocess.run(_cli() + [
        "simulate", "--preset", "paper", "--set", "operating.omega_L=150", "--set", "operating.omega_H=180",
        "--set", "operating.profile.kind=ramp", "--set", "operating.profile.omega_L_end=350",
        "--set", "operating.profile.omega_H_end=420", "--set", "simulation.duration=1", "--out", str(out)],
        capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    assert "simulating" in proc.stderr and "100%" in proc.stderr
    result = SimulationResult.from_npz(str(out))
    assert result.channels["speed_L"][-1] == pytest.approx(350.0) and result.channels["speed_H"][-1] == pytest.approx(420.0)
    assert result.channels["keyphasor_H"].sum() > 0 and "speed_varies" in {w["code"] for w in result.warnings}


def test_cli_refuses_a_bad_profile_naming_the_field():
    proc = subprocess.run(_cli() + ["simulate", *CLI_SETS, "--set", "operating.profile.kind=table",
                                    "--set", "operating.profile.t=[0,0.05]", "--set", "operating.profile.omega_L=[200,300]",
                                    "--set", "operating.profile.omega_H=[240,240]"],
                          capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert proc.returncode == 2, proc.stderr
    assert "operating.profile.t.1" in proc.stderr and "simulation.duration" in proc.stderr
    assert "Traceback" not in proc.stderr


# ----------------------------------------------------------------------------- (k) generalized-alpha on the model
def test_generalized_alpha_chunks_do_not_change_a_run():
    """The acceleration the generalized-alpha method carries from step to step is part of the
    run's state between the driver's chunks: chunks of 256 steps give the single call's run to
    rounding of the chunks' start times (paper, regular: measured 4.4e-14 of the peak), while
    starting the method afresh at every chunk would move the run (5.2e-4)."""
    prep = prepare(build_scenario(preset="paper", overrides={
        "simulation.duration": 0.1, "simulation.discard": 0.0, "simulation.method": "generalized_alpha"}))
    fs = prep.scenario.simulation.sample_rate
    steps = planned_steps(0.1, fs, prep.step)
    probes = output_probes(prep.R, 1.0, prep.bound_idx)

    def channels(chunk, fresh_start):
        S, contacts = prep.S0.copy(), contact_state(1, prep.el, prep.n_coordinates)
        out = np.zeros((1, int(round(0.1 * fs)), prep.R.shape[0] + 2))
        done, sample = 0, 0
        while done < steps:
            count = min(chunk, steps - done)
            if fresh_start:
                contacts.accel[:] = np.nan
            status, sample, *_ = advance(S, Schedule(done * prep.step, prep.step, count, fs, sample, 0, METHOD_ALPHA),
                                         prep.lin, prep.el, contacts, probes, out)
            assert status == 0
            done += count
        return out[0, :, :prep.R.shape[0]]

    whole = channels(steps, False)
    peak = np.abs(whole).max()
    chunked = np.abs(channels(256, False) - whole).max() / peak
    fresh = np.abs(channels(256, True) - whole).max() / peak
    assert chunked < 1e-12 and fresh > 100 * max(chunked, 1e-15), (chunked, fresh)


def test_generalized_alpha_step_and_agreement_with_rk4():
    """The generalized-alpha step is 0.8 of its limit 1.762 / omega_max (0.62 of RK4's); on the
    regular paper response its steady 1X lines of the turbine discs agree with RK4's within
    0.05 % (measured <= 0.007 %)."""
    common = {"simulation.duration": 0.9, "simulation.discard": 0.5}
    rk4 = _sim("paper", **common)
    alpha = _sim("paper", **common, **{"simulation.method": "generalized_alpha"})
    assert alpha.info["step"] == pytest.approx(rk4.info["step"] * ALPHA_STABILITY / RK4_STABILITY, rel=1e-12)
    assert alpha.info["stability_share"] == pytest.approx(0.8) and "generalized-alpha" in alpha.info["method"]
    omegas = [200.0, 240.0]
    for channel in TURBINE_CHANNELS:
        a = line_amplitudes(rk4.t, rk4.channels[channel], omegas)
        b = line_amplitudes(alpha.t, alpha.channels[channel], omegas)
        np.testing.assert_allclose(b, a, rtol=5e-4, err_msg=channel)


def test_output_probes_hold_every_non_zero_entry_of_the_output_rows_by_coordinate():
    """A sample adds R's non-zero entries alone, coordinate by coordinate: the records give R
    back, and each coordinate's channels come in increasing order (the dense product's order)."""
    rng = np.random.default_rng(7)
    R = rng.standard_normal((5, 9)) * (rng.random((5, 9)) < 0.3)
    R[:, 4] = 0.0                                         # a coordinate no channel reads
    probes = output_probes(R, 1e-3, [0, 2])
    dense = np.zeros_like(R)
    for i in range(R.shape[1]):
        rows = slice(probes.R_start[i], probes.R_start[i + 1])
        assert np.all(np.diff(probes.R_channel[rows]) > 0)
        dense[probes.R_channel[rows], i] = probes.R_weight[rows]
    np.testing.assert_array_equal(dense, R)
    assert probes.n_out == 5 and probes.R_start[4] == probes.R_start[5] and probes.R_weight.size == np.count_nonzero(R)
