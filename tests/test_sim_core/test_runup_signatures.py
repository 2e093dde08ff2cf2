"""sim_core.signatures.runup on a synthetic run-up through one critical (tests/signal_helpers.py
``ResonanceRunup``: known amplitude and phase lag at every speed, keyphasor pulses from the
integrated speed), and on constant-speed records.  Tolerances are stated with their reason.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from signal_helpers import ResonanceRunup
from sim_core.result import SimulationResult
from sim_core.signatures import runup
from sim_core.signatures.order_tracking import track_orders

FS = 5000.0
ANGLE0 = 0.9                        # the rotor's angle at the first sample [rad]


@pytest.fixture(scope="module")
def ramp():
    return ResonanceRunup(sample_rate=FS, angle0=ANGLE0)


def _record(ramp, channels, **speeds):
    return SimpleNamespace(t=ramp.t, channels={"x": ramp.x, **channels}, omega_L=speeds.get("omega_L", 250.0),
                           omega_H=speeds.get("omega_H", 0.0))


def _phase_error(measured, expected):
    return np.abs((np.asarray(measured) - expected + 180.0) % 360.0 - 180.0)


def _bode(ramp, keyphasor):
    track = track_orders(ramp.t, ramp.x, keyphasor.events, (1.0,))[1.0]
    speed = np.interp(track.time, ramp.t, ramp.speed)       # the true speed at each window centre
    return track, speed


# Speed channel + pulses: the angle is exact, so only the amplitude's change within one
# revolution (at most ~1 % per turn at the critical at 25 rad/s^2) separates the vector from
# the quasi-static response at the window's centre: 1 % and 0.5 degree.
def test_the_speed_channel_with_pulses_recovers_the_resonance_curve_and_the_phase_swing(ramp):
    keyphasor = runup.rotor_keyphasor(_record(ramp, {"speed_L": ramp.speed, "keyphasor_L": ramp.pulse}), "L")
    assert keyphasor.source == runup.FROM_SPEED and "pulses" in keyphasor.phase_reference
    track, speed = _bode(ramp, keyphasor)
    np.testing.assert_allclose(track.speed, speed, rtol=1e-3)
    np.testing.assert_allclose(track.amplitude, ramp.amplitude(speed), rtol=0.01)
    assert _phase_error(track.phase_lag_deg, ramp.phase_lag_deg(speed)).max() < 0.5
    assert track.phase_lag_deg.max() - track.phase_lag_deg.min() > 150.0     # the swing through the critical
    peak = track.speed[np.argmax(track.amplitude)]
    assert peak == pytest.approx(ramp.omega_n, rel=0.01)


# Pulses alone: each event is known within half a sample, 0.5 x 350 / 5000 rad = 2 degrees at
# the top speed; smoothing leaves the speed axis within 0.5 % and the amplitude within 1 %.
def test_the_pulse_channel_alone_gives_the_phase_within_half_a_sample(ramp):
    keyphasor = runup.rotor_keyphasor(_record(ramp, {"keyphasor_L": ramp.pulse}), "L")
    assert keyphasor.source == runup.FROM_PULSES
    track, speed = _bode(ramp, keyphasor)
    np.testing.assert_allclose(track.speed, speed, rtol=0.005)
    np.testing.assert_allclose(track.amplitude, ramp.amplitude(speed), rtol=0.01)
    assert _phase_error(track.phase_lag_deg, ramp.phase_lag_deg(speed)).max() < 2.0


# The speed channel alone has no phase reference: angle 0 at the first sample, so every lag
# is the true one less the rotor's angle there (ANGLE0), as stated in phase_reference.
def test_the_speed_channel_alone_references_the_first_sample(ramp):
    keyphasor = runup.rotor_keyphasor(_record(ramp, {"speed_L": ramp.speed}), "L")
    assert keyphasor.source == runup.FROM_SPEED and keyphasor.phase_reference.startswith("arbitrary")
    track, speed = _bode(ramp, keyphasor)
    expected = ramp.phase_lag_deg(speed) - np.degrees(ANGLE0)
    assert _phase_error(track.phase_lag_deg, expected).max() < 0.5


def test_a_constant_speed_result_takes_its_scenario_angle():
    from sim_core.presets import preset_dict
    scenario = preset_dict("paper")
    omega = scenario["operating"]["omega_L"]
    t = 0.3 + np.arange(4000) / 10_000.0
    result = SimulationResult(t=t, channels={"x": np.cos(omega * t - 1.0)}, scenario=scenario)
    keyphasor = runup.rotor_keyphasor(result, "L")
    assert keyphasor.source == runup.FROM_CONSTANT
    np.testing.assert_allclose(np.cos(omega * keyphasor.events), 1.0, atol=1e-9)     # the imbalance along +x
    track = track_orders(t, result.channels["x"], keyphasor.events, (1.0,))[1.0]
    assert _phase_error(track.phase_lag_deg, np.degrees(1.0)).max() < 1e-3


def test_a_measurement_without_keyphasor_falls_back_to_its_constant_speed():
    t = np.arange(5000) / FS
    record = SimpleNamespace(t=t, channels={}, omega_L=200.0, omega_H=-240.0)
    keyphasor = runup.rotor_keyphasor(record, "H")
    assert keyphasor.source == runup.FROM_CONSTANT and keyphasor.events[0] == t[0]
    np.testing.assert_allclose(np.diff(keyphasor.events), 2 * np.pi / 240.0, rtol=1e-9)
    with pytest.raises(ValueError, match="^rotor: the H rotor does not turn"):
        runup.rotor_keyphasor(SimpleNamespace(t=t, channels={}, omega_L=200.0, omega_H=0.0), "H")
    with pytest.raises(ValueError, match="^rotor: expected"):
        runup.rotor_keyphasor(record, "LP")


def test_keyphasor_inputs_list_only_what_is_there():
    assert runup.keyphasor_inputs(["a.x", "speed_H", "keyphasor_H"], "H") == ["speed_H", "keyphasor_H"]
    assert runup.keyphasor_inputs(["keyphasor_L"], "L") == ["keyphasor_L"] and runup.keyphasor_inputs([], "L") == []


# Hann-windowed 0.2 s windows: 5 Hz bins; the largest bin of a line lies within half a bin of
# it, plus the speed's drift over half a window (25 rad/s^2 x 0.1 s = 0.4 Hz).
def test_the_cascade_peak_follows_the_order_line(ramp):
    keyphasor = runup.rotor_keyphasor(_record(ramp, {"speed_L": ramp.speed, "keyphasor_L": ramp.pulse}), "L")
    hz = runup.cascade(ramp.t, ramp.x, FS, keyphasor, 0.2, "hz", max_windows=50)
    assert hz.amplitude.shape == (50, hz.bins.size) and hz.bins[1] - hz.bins[0] == pytest.approx(5.0)
    peak_hz = hz.bins[np.argmax(hz.amplitude, axis=1)]
    assert np.abs(peak_hz - hz.speed / (2 * np.pi)).max() < 2.5 + 0.4
    orders = runup.cascade(ramp.t, ramp.x, FS, keyphasor, 0.2, "order", max_windows=50)
    step = orders.bins[1] - orders.bins[0]
    assert np.abs(orders.bins[np.argmax(orders.amplitude, axis=1)] - 1.0).max() < 0.5 * 5.0 / (150 / 2 / np.pi) + step


def test_the_full_cascade_tells_forward_from_backward_whirl(ramp):
    keyphasor = runup.rotor_keyphasor(_record(ramp, {"speed_L": ramp.speed}), "L")
    forward = runup.full_cascade(ramp.t, ramp.x, ramp.y, FS, keyphasor, 0.2, max_windows=20)
    backward = runup.full_cascade(ramp.t, ramp.x, -ramp.y, FS, keyphasor, 0.2, "order", max_windows=20)
    assert forward.forward_share.min() > 0.99 and backward.backward_share.min() > 0.99
    assert np.all(forward.bins[np.argmax(forward.amplitude, axis=1)] > 0)
    assert np.all(backward.bins[np.argmax(backward.amplitude, axis=1)] < 0)


# The mean over whole revolutions removes the whirl but for its change within one turn and the
# trapezoidal rule: at most 2 % of the largest whirl radius (~ 1e-4 m here).
def test_the_centerline_is_the_mean_position_per_revolution(ramp):
    keyphasor = runup.rotor_keyphasor(_record(ramp, {"speed_L": ramp.speed, "keyphasor_L": ramp.pulse}), "L")
    line = runup.shaft_centerline(ramp.t, ramp.x, ramp.y, keyphasor, revolutions=2)
    radius = ramp.amplitude(ramp.omega_n)
    assert np.abs(line.x - ramp.offset).max() < 0.02 * radius and np.abs(line.y).max() < 0.02 * radius
    assert line.revolutions == 2 and line.time.size == (keyphasor.events.size - 1) // 2
    with pytest.raises(ValueError, match="^revolutions"):
        runup.shaft_centerline(ramp.t, ramp.x, ramp.y, keyphasor, revolutions=10_000)


def test_windows_are_capped_and_checked():
    assert runup.window_starts(1000, 100, 5).tolist() == [0, 225, 450, 675, 900]
    assert runup.window_starts(1000, 100, 1000).size == 19            # half-overlapping at most
    with pytest.raises(ValueError, match="^window_s"):
        runup.window_starts(100, 200, 5)
