"""sim_core.order_tracking on synthetic signals with known amplitude and phase.

Signals are sampled at 10 kHz like the simulation's default; the rotor turns at 200-500
rad/s (32-80 Hz, 125-310 samples per revolution).  Tolerances are stated with their reason.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim_core import order_tracking as ot

FS = 10_000.0                       # [Hz]
OMEGA = 300.0                       # [rad/s]
# (order, amplitude [m peak], phase lag [deg]) of the steady test signal
COMPONENTS = ((1.0, 20e-6, 40.0), (2.0, 5e-6, 250.0), (0.5, 3e-6, 120.0))
# Cubic-spline resampling of a 48 Hz (2X: 96 Hz) sinusoid sampled at 10 kHz is exact to
# ~(2 pi f / fs)^4 / 384 ~ 1e-8; the angle-domain DFT of an integer number of cycles is exact.
# 1e-6 relative and 1e-4 deg leave room for round-off and are far below any physical effect.
STEADY_RTOL, STEADY_DEG = 1e-6, 1e-4


def _signal(theta: np.ndarray, components=COMPONENTS, offset: float = 7e-6) -> np.ndarray:
    """sum of A cos(n theta - phase): each component's positive peak sits ``phase`` degrees
    of its own cycle after every keyphasor event (theta = 2 pi k)."""
    return offset + sum(a * np.cos(n * theta - np.radians(p)) for n, a, p in components)


def _phase_error(measured: np.ndarray, expected: float) -> np.ndarray:
    return np.abs((np.asarray(measured) - expected + 180.0) % 360.0 - 180.0)


def test_steady_orders_recover_amplitude_and_phase():
    t = np.arange(0.0, 1.0, 1.0 / FS)
    events = ot.keyphasor_from_speed(t, OMEGA)
    tracks = ot.track_orders(t, _signal(OMEGA * t), events)
    assert set(tracks) == {1.0, 2.0, 0.5}
    for order, amplitude, phase in COMPONENTS:
        track = tracks[order]
        assert track.revolutions == 2            # 0.5X is tracked: two-revolution windows
        n_rev = int(OMEGA * t[-1] / (2 * np.pi))
        assert track.amplitude.size == n_rev // 2
        np.testing.assert_allclose(track.amplitude, amplitude, rtol=STEADY_RTOL)
        assert _phase_error(track.phase_lag_deg, phase).max() < STEADY_DEG
        np.testing.assert_allclose(track.speed, OMEGA, rtol=1e-9)   # events from exact speed
        assert np.all((track.phase_lag_deg >= 0) & (track.phase_lag_deg < 360))


@pytest.mark.parametrize("speed", [OMEGA, -OMEGA])
def test_phase_lag_is_the_delay_to_the_next_positive_peak(speed):
    """A response delayed by tau behind the once-per-turn reference cos(omega t) (the
    x-force of an imbalance of phase 0) has a 1X phase lag of |omega| tau in degrees, for
    either sense of rotation: larger lag = later peak."""
    t = np.arange(0.0, 0.5, 1.0 / FS)
    events = ot.keyphasor_from_speed(t, speed)
    for delay_deg in (10.0, 100.0, 300.0):
        tau = np.radians(delay_deg) / abs(speed)
        x = 1e-5 * np.cos(speed * (t - tau))
        track = ot.track_orders(t, x, events, orders=(1.0,))[1.0]
        assert _phase_error(track.phase_lag_deg, delay_deg).max() < STEADY_DEG
        # and the sampled signal really peaks that far after the first event
        first_peak = t[np.argmax(x[t < events[1]])]
        assert abs(np.degrees(abs(speed) * (first_peak - events[0])) - delay_deg) < \
            np.degrees(abs(speed) / FS)                   # one sample of rotation


def test_linear_chirp_amplitude_and_phase_per_revolution():
    """Speed ramps 200 -> 500 rad/s in 2 s (150 rad/s^2); the 1X amplitude grows linearly in
    time, the phase lag is constant.  Resampled in angle, the signal is periodic except for
    that growth; a growth of a = dA/dtheta per radian leaks a / 2 into the order (the
    conjugate term of a ramp times cos: (1 / 2 pi) int (theta - pi) exp(-2 i theta) = i / 2),
    so the amplitude is within a / 2 (+1 %) of A at the window centre and the phase within
    atan(a / 2A).  The same growth leaks a into 2X ((1 / 2 pi) int (theta - pi) exp(-i theta)
    = i), the bound on the constant 2X amplitude."""
    w0, accel, growth = 200.0, 150.0, 10e-6          # [rad/s], [rad/s^2], dA/dt [m/s]
    t = np.arange(0.0, 2.0, 1.0 / FS)
    theta = w0 * t + 0.5 * accel * t**2
    amplitude = 10e-6 + growth * t
    x = amplitude * np.cos(theta - np.radians(75.0)) + 2e-6 * np.cos(2 * theta - np.radians(310.0))
    events = ot.keyphasor_from_angle(t, theta)
    tracks = ot.track_orders(t, x, events, orders=(1.0, 2.0))
    one = tracks[1.0]
    assert one.revolutions == 1
    leak = 0.5 * growth / one.speed                   # a / 2 [m]
    expected = 10e-6 + growth * one.time
    assert np.all(np.abs(one.amplitude - expected) <= 1.01 * leak)
    assert np.all(_phase_error(one.phase_lag_deg, 75.0) <= 1.01 * np.degrees(np.arctan(leak / expected)))
    assert np.all(np.abs(tracks[2.0].amplitude - 2e-6) <= 1.01 * 2 * leak)
    # the mean speed over a revolution is, for a linear ramp, the speed half-way in time
    # between its events (exact; 1e-3 rad/s covers the interpolated event instants)
    mid = 0.5 * (events[:-1] + events[1:])[:one.speed.size]
    np.testing.assert_allclose(one.speed, w0 + accel * mid, atol=1e-3)


def test_keyphasor_from_a_ramped_speed_channel():
    """Events of a speed channel ramping 150 -> 350 rad/s in 1 s match the exact instants
    t_k of w0 t + a t^2 / 2 = 2 pi k.  Trapezoidal integration is exact for a linear speed;
    the linear interpolation of the angle between samples errs by a dt^2 / (8 w) < 1e-9 s."""
    w0, accel = 150.0, 200.0
    t = np.arange(0.0, 1.0, 1.0 / FS)
    events = ot.keyphasor_from_speed(t, w0 + accel * t)
    k = np.arange(events.size)
    exact = (-w0 + np.sqrt(w0**2 + 4 * np.pi * accel * k)) / accel
    assert events.size == int((w0 * t[-1] + 0.5 * accel * t[-1] ** 2) / (2 * np.pi)) + 1
    np.testing.assert_allclose(events, exact, atol=1e-9)


def test_keyphasor_from_pulses_and_tracking_against_it():
    """A rectangular once-per-turn pulse (10 deg wide, rising at theta = 2 pi k) on the
    same ramp: the rising edge is found within one sample (the edge falls between two
    samples, interpolation puts it half-way), so the 1X phase lag is within the rotation of
    one sample, omega / fs ~ 2 deg at 350 rad/s.  That jitter makes the angle grid uneven by
    up to ~1 deg in 360, which moves the amplitude by a few 0.1 %: tolerance 0.5 %."""
    w0, accel = 150.0, 200.0
    t = np.arange(0.0, 1.0, 1.0 / FS)
    theta = w0 * t + 0.5 * accel * t**2
    pulse = 5.0 * (np.mod(theta, 2 * np.pi) < np.radians(10.0))
    events = ot.keyphasor_from_pulses(t, pulse)
    k = np.arange(1, events.size + 1)
    exact = (-w0 + np.sqrt(w0**2 + 4 * np.pi * accel * k)) / accel
    assert events.size == exact.size
    assert np.max(np.abs(events - exact)) <= 1.0 / FS
    x = 8e-6 * np.cos(theta - np.radians(200.0))
    one = ot.track_orders(t, x, events, orders=(1.0,))[1.0]
    assert _phase_error(one.phase_lag_deg, 200.0).max() < np.degrees(350.0 / FS)
    np.testing.assert_allclose(one.amplitude, 8e-6, rtol=5e-3)


def test_half_order_is_referenced_to_every_other_event():
    """0.5X phase is read from the first event of each two-revolution window (events 0, 2,
    4, ...): a half-order signal then keeps one phase along the run."""
    t = np.arange(0.0, 1.0, 1.0 / FS)
    x = 4e-6 * np.cos(0.5 * OMEGA * t - np.radians(30.0))
    half = ot.track_orders(t, x, ot.keyphasor_from_speed(t, OMEGA), orders=(0.5,))[0.5]
    assert _phase_error(half.phase_lag_deg, 30.0).max() < STEADY_DEG


def test_unit_conversions():
    assert ot.m_peak_to_um_pk_pk(1e-6) == pytest.approx(2.0)
    assert ot.m_peak_to_mils_pk_pk(25.4e-6) == pytest.approx(2.0)
    assert ot.rad_s_to_rpm(2 * np.pi) == pytest.approx(60.0)
    np.testing.assert_allclose(ot.wrap_degrees([-90.0, 360.0, 725.0]), [270.0, 0.0, 5.0])


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(orders=(0.3333,)), "orders"),
    (dict(orders=(1.0, 20.0)), "samples_per_rev"),
])
def test_bad_arguments_name_the_parameter(kwargs, message):
    t = np.arange(0.0, 0.2, 1.0 / FS)
    with pytest.raises(ValueError, match=message):
        ot.track_orders(t, np.cos(OMEGA * t), ot.keyphasor_from_speed(t, OMEGA), **kwargs)


def test_too_few_events_is_refused():
    t = np.arange(0.0, 0.02, 1.0 / FS)
    with pytest.raises(ValueError, match="keyphasor"):
        ot.track_orders(t, np.cos(OMEGA * t), ot.keyphasor_from_speed(t, OMEGA))


def test_other_rotor_line_leaks_unless_the_window_is_long_enough():
    """A dual-rotor probe: LP 1X (8 um, 40 deg) under the HP 1X at 1.2 orders of the LP
    speed (20 um).  In one revolution the HP line leaks |sinc(0.2)| = 94 % of itself into the
    LP 1X; over 5 revolutions (0.2 x 5 = 1 whole cycle apart) it is orthogonal and the LP 1X
    is exact (tolerances of the steady test)."""
    t = np.arange(0.0, 1.0, 1.0 / FS)
    theta = OMEGA * t
    x = 8e-6 * np.cos(theta - np.radians(40.0)) + 20e-6 * np.cos(1.2 * theta - np.radians(75.0))
    events = ot.keyphasor_from_speed(t, OMEGA)
    short = ot.track_orders(t, x, events, orders=(1.0,))[1.0]
    assert np.abs(short.amplitude - 8e-6).max() > 8e-6          # one revolution: swamped
    long = ot.track_orders(t, x, events, orders=(1.0,), revolutions=5)[1.0]
    assert long.revolutions == 5
    np.testing.assert_allclose(long.amplitude, 8e-6, rtol=STEADY_RTOL)
    assert _phase_error(long.phase_lag_deg, 40.0).max() < STEADY_DEG


def test_revolutions_must_hold_whole_cycles_of_every_order():
    t = np.arange(0.0, 0.5, 1.0 / FS)
    with pytest.raises(ValueError, match="revolutions: 3 is not a positive multiple of 2"):
        ot.track_orders(t, np.cos(OMEGA * t), ot.keyphasor_from_speed(t, OMEGA), revolutions=3)


def test_keyphasor_of_an_angle_that_does_not_start_at_the_mark():
    """Angle 1 rad at t[0]: the first event is where the angle reaches 2 pi, not t[0]; a
    counter-rotating angle (-1 rad, decreasing) reaches -2 pi at the same instant."""
    t = np.arange(0.0, 0.2, 1.0 / FS)
    first = (2 * np.pi - 1.0) / OMEGA
    for sign in (1.0, -1.0):
        events = ot.keyphasor_from_speed(t, sign * OMEGA, angle0=sign * 1.0)
        np.testing.assert_allclose(events[:3], first + 2 * np.pi / OMEGA * np.arange(3), atol=1e-9)


def _steady_result(t0: float, omega_L: float, omega_H: float, channels: dict, profile: dict | None = None):
    from sim_core.result import SimulationResult

    operating = {"omega_L": omega_L, "omega_H": omega_H}
    if profile is not None:
        operating["profile"] = profile
    t = t0 + np.arange(0.0, 0.5, 1.0 / FS)
    return SimulationResult(t=t, channels={k: f(t) for k, f in channels.items()},
                            scenario={"operating": operating, "simulation": {"sample_rate": FS}})


def test_steady_keyphasor_counts_the_angle_from_the_simulation_start():
    """A stored result starts after the discarded transient (here t = 0.3 s); its rotors'
    angles are omega t from t = 0, as the imbalance force's.  A response delayed by 60 deg
    of rotation, cos(omega (t - tau)) with |omega| tau = 60 deg, then reads a 60 deg lag
    against either rotor, the HP one counter-rotating."""
    def delayed(omega):
        return lambda t: 5e-6 * np.cos(omega * (t - np.radians(60.0) / abs(omega)))

    result = _steady_result(0.3, OMEGA, -1.5 * OMEGA, {"LP_turbine_disc.x": delayed(OMEGA),
                                                        "HP_turbine_disc.x": delayed(-1.5 * OMEGA)})
    for rotor, channel in (("L", "LP_turbine_disc.x"), ("H", "HP_turbine_disc.x")):
        events = ot.steady_keyphasor(result, rotor)
        assert events[0] > result.t[0]
        one = ot.track_orders(result.t, result.channels[channel], events, orders=(1.0,))[1.0]
        assert _phase_error(one.phase_lag_deg, 60.0).max() < STEADY_DEG


@pytest.mark.parametrize(("rotor", "profile", "message"), [
    ("L", {"kind": "ramp"}, "not constant"),
    ("X", None, "expected 'L' or 'H'"),
])
def test_steady_keyphasor_refuses_what_it_cannot_know(rotor, profile, message):
    result = _steady_result(0.0, OMEGA, 1.2 * OMEGA, {}, profile)
    with pytest.raises(ValueError, match=message):
        ot.steady_keyphasor(result, rotor)
