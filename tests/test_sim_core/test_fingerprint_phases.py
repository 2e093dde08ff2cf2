"""The fingerprint's 1X/2X phase lags (``{channel}.{line}_phase``) and how ensembles and the
step check treat them as angles modulo 360 deg."""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from sim_core.ensemble import (angle_standard_errors, circular_standard_error, ensemble_fingerprint, rayleigh_p,
                               statistic_differences)
from sim_core.result import SimulationResult
from sim_core.signatures import FINGERPRINT_KEYS, SPECTRAL_CHANNELS, fingerprint
from sim_core.signatures.order_tracking import (CONSTANT_PERIOD_TOLERANCE, GRAM_CONDITION_LIMIT,
                                               keyphasor_from_speed, line_vectors, revolution_times,
                                               revolutions_at)

FS = 10_000.0                                        # [Hz]
OMEGA_L, OMEGA_H = 200.0, -240.0                     # counter-rotating HP [rad/s]
#: line -> (order, rotor speed [rad/s], amplitude [m peak], phase lag [deg])
LINES = {"1X_L": (1, OMEGA_L, 2e-5, 30.0), "1X_H": (1, OMEGA_H, 1e-5, 355.0),
         "2X_L": (2, OMEGA_L, 3e-6, 100.0), "2X_H": (2, OMEGA_H, 1e-6, 200.0)}
PHASE_KEYS = [k for k, (unit, _) in FINGERPRINT_KEYS.items() if k.endswith("_phase")]


def _phase_error(measured: float, expected: float) -> float:
    return abs((measured - expected + 180.0) % 360.0 - 180.0)


def _record(omega_L=OMEGA_L, omega_H=OMEGA_H, lines=LINES, duration=1.0) -> SimulationResult:
    """A constant-speed record whose every x channel is 1e-6 + sum A cos(n |omega| t - phase):
    against the scenario angle omega t (keyphasor at t = 0, +k turns) each line's phase lag is
    its ``phase``.  It starts at 0.3 s, as a result after its discarded transient does."""
    t = 0.3 + np.arange(int(FS * duration)) / FS
    x = 1e-6 + sum((a * np.cos(n * abs(w) * t - math.radians(p)) for n, w, a, p in lines.values()),
                   np.zeros_like(t))
    channels = {name: x for name in SPECTRAL_CHANNELS}
    scenario = {"operating": {"omega_L": omega_L, "omega_H": omega_H}, "simulation": {"sample_rate": FS},
                "structure": {}}
    return SimulationResult(t=t, channels=channels, scenario=scenario, info={})


def test_phase_keys_name_every_spectral_channel_and_line_in_degrees():
    assert len(PHASE_KEYS) == 4 * len(SPECTRAL_CHANNELS)
    assert {FINGERPRINT_KEYS[k][0] for k in PHASE_KEYS} == {"deg"}
    assert all("next positive peak" in FINGERPRINT_KEYS[k][1] for k in PHASE_KEYS)


def test_fingerprint_recovers_the_phase_of_each_line_of_both_rotors():
    """Lines at 200, 240, 400, 480 rad/s over 1 s: the least-squares fit holds each phase to
    round-off (1e-6 deg is 1e-8 rad, far below any physical effect)."""
    fp = fingerprint(_record())
    for name in SPECTRAL_CHANNELS:
        for line, (_, _, _, phase) in LINES.items():
            assert _phase_error(fp[f"{name}.{line}_phase"], phase) < 1e-6, (name, line)


def test_line_vectors_recover_amplitude_and_phase_from_keyphasor_events():
    """The angle from the events alone (revolutions_at, the inverse of track_orders' spline)
    gives amplitude and phase to round-off at constant speed, with a window of no whole turns."""
    t = 0.3 + np.arange(7_777) / FS
    x = 1e-6 + sum(a * np.cos(n * abs(w) * t - math.radians(p)) for n, w, a, p in LINES.values())
    theta = {rotor: 2 * np.pi * revolutions_at(keyphasor_from_speed(t, w, angle0=w * t[0]), t)
             for rotor, w in (("L", OMEGA_L), ("H", OMEGA_H))}
    vectors = line_vectors({"x": x, "-2x": -2.0 * x}, {line: n * theta[line[-1]] for line, (n, *_) in LINES.items()})
    for line, (_, _, amplitude, phase) in LINES.items():
        c = vectors["x"][line]
        assert abs(c) == pytest.approx(amplitude, rel=1e-9)
        assert _phase_error(-math.degrees(np.angle(c)) % 360.0, phase) < 1e-6
        assert vectors["-2x"][line] == pytest.approx(-2.0 * c, rel=1e-12)   # one solve, each signal its own fit


def test_line_vectors_solve_as_the_svd_least_squares_well_and_ill_conditioned():
    """The normal equations give the SVD least squares' vectors to round-off where the lines
    are apart (a resolution, or 0.03 of it: condition number 1.4e3); two lines 1e-4 of the
    window's resolution apart make them ill-conditioned (1e8), and the fit is then the SVD one
    (no round-off amplified by the squared condition number), each signal's its own (bit for bit
    as if fitted alone)."""
    rng = np.random.default_rng(3)
    t = np.arange(8_000) / FS
    x = rng.standard_normal((t.size, 3))

    resolution = 2 * np.pi / (t[-1] - t[0])
    for spacing, rel in ((1.0, 1e-12), (0.03, 1e-10), (1e-4, 0.0)):
        angles = {"a": 200.0 * t, "b": (200.0 + spacing * resolution) * t, "c": 480.0 * t}
        design = np.column_stack([np.ones(t.size)] + [f(phi) for phi in angles.values() for f in (np.cos, np.sin)])
        assert (np.linalg.cond(design.T @ design) < GRAM_CONDITION_LIMIT) == (spacing > 1e-4)
        c = np.column_stack([np.linalg.lstsq(design, x[:, k], rcond=None)[0] for k in range(3)])   # each signal alone
        svd_vectors = [{line: complex(c[1 + 2 * i, k], -c[2 + 2 * i, k]) for i, line in enumerate(angles)}
                       for k in range(3)]
        vectors = line_vectors({k: x[:, k] for k in range(3)}, angles)
        for k, expected in enumerate(svd_vectors):
            for line, c in expected.items():
                assert abs(vectors[k][line] - c) <= rel * max(abs(v) for v in expected.values()), (spacing, line)


def test_revolutions_at_inverts_the_event_interpolation_at_constant_and_varying_speed():
    """Equally spaced events take the straight line, others Newton's inversion of the spline:
    either way ``revolution_times(events)(revolutions_at(events, t)) == t`` to round-off, also
    before the first and after the last event."""
    t = 0.3 + np.arange(5_000) / FS
    constant = keyphasor_from_speed(t, OMEGA_L, angle0=OMEGA_L * t[0])
    accelerating = np.sqrt(0.05 + np.arange(40) * 0.01)       # events of a uniformly accelerating rotor
    around = np.linspace(accelerating[0] - 0.01, accelerating[-1] + 0.01, 3_000)
    for events, times in ((constant, t), (accelerating, around)):
        rev = revolutions_at(events, times)
        assert np.max(np.abs(revolution_times(events)(rev) - times)) < 1e-12
    periods = np.diff(constant)
    assert np.ptp(periods) <= CONSTANT_PERIOD_TOLERANCE * periods.mean()
    assert np.ptp(np.diff(accelerating)) > CONSTANT_PERIOD_TOLERANCE * np.diff(accelerating).mean()


def test_a_measurement_without_keyphasor_refers_to_its_first_sample():
    """No scenario, no speed or keyphasor channel, constant speeds (a measured record): the
    keyphasor is the first sample (rotor_keyphasor's arbitrary reference)."""
    t = 12.0 + np.arange(10_000) / FS
    x = sum(a * np.cos(n * abs(w) * (t - t[0]) - math.radians(p)) for n, w, a, p in LINES.values())
    record = SimpleNamespace(t=t, channels={name: x for name in SPECTRAL_CHANNELS}, omega_L=OMEGA_L,
                             omega_H=OMEGA_H, sample_rate=FS, info={})
    fp = fingerprint(record)
    for line, (_, _, _, phase) in LINES.items():
        assert _phase_error(fp[f"{SPECTRAL_CHANNELS[-1]}.{line}_phase"], phase) < 1e-6, line


def test_phases_are_none_without_rotation_or_amplitude():
    """An HP at rest has no keyphasor: its lines' phases are None, the LP's are still read; a
    zero signal has no phase at all."""
    lp_only = {k: v for k, v in LINES.items() if k.endswith("_L")}
    fp = fingerprint(_record(omega_H=0.0, lines=lp_only))
    name = SPECTRAL_CHANNELS[0]
    assert fp[f"{name}.1X_H_phase"] is None and fp[f"{name}.2X_H_phase"] is None
    assert _phase_error(fp[f"{name}.1X_L_phase"], 30.0) < 1e-6
    silent = _record(lines={})
    assert all(fingerprint(silent)[k] is None for k in PHASE_KEYS)


def test_coincident_lines_have_no_phase():
    """2X_L at 400 rad/s and 1X_H at 400 rad/s cannot be told apart in one channel: both None."""
    fp = fingerprint(_record(omega_H=400.0, lines={"1X_L": LINES["1X_L"]}))
    name = SPECTRAL_CHANNELS[0]
    assert fp[f"{name}.2X_L_phase"] is None and fp[f"{name}.1X_H_phase"] is None
    assert _phase_error(fp[f"{name}.1X_L_phase"], 30.0) < 1e-6


def _members(key_values: dict[str, list[float]]) -> list[dict]:
    n = len(next(iter(key_values.values())))
    return [{**dict.fromkeys(FINGERPRINT_KEYS), **{k: v[i] for k, v in key_values.items()}} for i in range(n)]


def test_ensemble_phase_mean_is_circular_across_the_wrap():
    key = "HP_turbine_disc.x.1X_H_phase"
    stats = ensemble_fingerprint(_members({key: [358.0, 2.0, 359.0, 1.0]}))[key]
    assert _phase_error(stats["mean"], 0.0) < 1e-9 and 0.0 <= stats["mean"] < 360.0
    assert stats["min"] == pytest.approx(-2.0) and stats["max"] == pytest.approx(2.0)
    assert stats["std"] == pytest.approx(math.sqrt((4 + 4 + 1 + 1) / 4))
    assert ensemble_fingerprint(_members({key: [10.0, 20.0]}))[key]["mean"] == pytest.approx(15.0)


def _stat(mean: float) -> dict:
    return {"mean": mean, "std": 0.0, "min": mean, "max": mean}


def test_step_check_compares_a_phase_as_the_move_of_its_vector():
    """359 -> 1 deg is 2 deg (0.0349 rad): on a 1e-5 m line that moves the vector by 3.5e-7 m,
    3.5 % of the amplitude; on a 1e-9 m line under a 1e-5 m station RMS the floor (1e-7 m)
    makes the same swing 0.035 %, not significant."""
    phase, amp, rms = "HP_turbine_disc.x.1X_H_phase", "HP_turbine_disc.x.1X_H_amp", "HP_turbine_disc.x.rms"
    a = {phase: _stat(359.0), amp: _stat(1e-5), rms: _stat(1e-5)}
    b = {**a, phase: _stat(1.0)}
    d = statistic_differences(a, b, 1)[phase]
    assert d["relative"] == pytest.approx(math.radians(2.0)) and d["significant"]
    weak_a, weak_b = {**a, amp: _stat(1e-9)}, {**b, amp: _stat(1e-9)}
    d = statistic_differences(weak_a, weak_b, 1)[phase]
    assert d["relative"] == pytest.approx(1e-9 * math.radians(2.0) / 1e-7) and not d["significant"]


def test_circular_standard_error_of_the_mean_direction():
    """Concentrated angles: the error of their mean direction is std / sqrt(N) (von Mises,
    large concentration); angles spread evenly round the circle, or that the Rayleigh test
    cannot tell from uniform at 1 %, have no mean direction."""
    rng = np.random.default_rng(3)
    tight = 40.0 + 2.0 * rng.standard_normal(400)
    assert circular_standard_error(tight, 360.0) == pytest.approx(2.0 / math.sqrt(400), rel=0.1)
    assert circular_standard_error(np.arange(8) * 45.0, 360.0) == math.inf
    # an inclination (modulo pi): the same rule on the doubled angle
    assert circular_standard_error(np.array([0.1, -0.1] * 4), math.pi) == pytest.approx(0.1 / math.sqrt(8), rel=0.02)
    # four members have a mean direction only when they agree to about 10 deg (R >= 0.985)
    assert math.isfinite(circular_standard_error(np.array([40.0, 44.0, 37.0, 41.0]), 360.0))
    assert circular_standard_error(np.array([0.1, -0.1] * 2), math.pi) == math.inf       # R = cos 0.2
    # 64 phases scattered round the circle: Fisher's large-sample error would be finite
    scattered = rng.uniform(0.0, 360.0, 64)
    length = abs(np.exp(1j * np.radians(scattered)).mean())
    assert 0.0 < length and rayleigh_p(length, 64) > 0.01
    assert circular_standard_error(scattered, 360.0) == math.inf
    assert rayleigh_p(1.0, 4) < 0.01 < rayleigh_p(1.0, 3)


def test_step_check_does_not_flag_phases_spread_round_the_circle():
    """64 members whose 2X phase lags are spread round the circle (a chaotic line's phase):
    the means at h and h/2 differ by tens of degrees, but the circular standard error of each
    mean is large, so the move is not significant; the same shift of tightly grouped phases is."""
    phase, amp, rms = "HP_turbine_disc.x.2X_H_phase", "HP_turbine_disc.x.2X_H_amp", "HP_turbine_disc.x.rms"
    rng = np.random.default_rng(5)
    line = [1e-5] * 64

    def members(phases):
        return _members({phase: list(phases % 360.0), amp: line, rms: line})

    for spread, significant in ((150.0, False), (2.0, True)):
        coarse = members(100.0 + spread * rng.standard_normal(64))
        fine = members(130.0 + spread * rng.standard_normal(64))
        d = statistic_differences(ensemble_fingerprint(coarse), ensemble_fingerprint(fine), 64,
                                  (angle_standard_errors(coarse), angle_standard_errors(fine)))[phase]
        assert d["significant"] is significant, (spread, d)
        # no mean direction: no resolution, and the check stays strict JSON (the store's, the API's)
        assert (d["resolution"] is None) is not significant and json.loads(json.dumps(d, allow_nan=False)) == d


def test_results_sharing_their_keyphasors_share_one_phase_fit_and_get_their_own_fingerprints():
    """``fingerprints`` fits the phase lines of an ensemble's members (the same times, speeds
    and keyphasors) in one solve: each member's fingerprint is the one it gets alone, and a
    record with keyphasors of its own among them is fitted against its own."""
    from dataclasses import replace

    from sim_core.signatures import fingerprints

    base = _record()
    scaled = {name: -3.0 * x for name, x in base.channels.items()}
    shifted = _record(lines={line: (n, w, a, (p + 90.0) % 360.0) for line, (n, w, a, p) in LINES.items()})
    records = [base, replace(base, channels=scaled), shifted]
    together = fingerprints(records)
    for record, fp in zip(records, together):
        alone = fingerprint(record)
        assert fp.keys() == alone.keys()
        for key in alone:
            if isinstance(alone[key], float):
                assert fp[key] == pytest.approx(alone[key], rel=1e-9, abs=1e-12), key
            else:
                assert fp[key] == alone[key], key
    for line, (_, _, _, phase) in LINES.items():
        name = SPECTRAL_CHANNELS[0]
        assert _phase_error(together[1][f"{name}.{line}_phase"], phase + 180.0) < 1e-6     # -3 x: half a turn
        assert _phase_error(together[2][f"{name}.{line}_phase"], phase + 90.0) < 1e-6
