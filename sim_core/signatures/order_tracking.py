"""Keyphasor events and per-revolution order tracking (1X, 2X, 0.5X amplitude and phase).

Condition-monitoring tools (Bently Nevada ADRE and System 1 and the plant suites built on
them) read a machine through keyphasor-referenced vectors.  This module computes them from
sampled signals, at steady or varying speed.

Keyphasor
    One event per revolution of a rotor: when its rotation angle (0 at the keyphasor mark),
    counted in its own sense of rotation, passes a whole number of turns
    (:func:`keyphasor_from_angle`, :func:`keyphasor_from_speed`), or the rising edges of a
    once-per-turn pulse channel (:func:`keyphasor_from_pulses`).  For a simulated rotor the
    event is the instant its imbalance (of phase 0) points along +x
    (:func:`result_keyphasor` for any simulated result, exact from its speed profile;
    :func:`steady_keyphasor` for a constant-speed one).

Order tracking (:func:`track_orders`)
    The rotation angle between events is the cubic interpolation of (event time, 2 pi k),
    so a varying speed is followed inside each revolution.  The probe signal is resampled at
    ``samples_per_rev`` equal angle steps per revolution and, over consecutive windows of N
    whole revolutions from the first event, the order n is the angle-domain DFT coefficient
    ``c_n = 2 / (N M) sum_j x_j exp(-i n theta_j)`` (theta from the window's first event),
    so that ``x ~ |c_n| cos(n theta - phase)`` inside the window.  N is the least common
    multiple of the orders' denominators (1 for 1X and 2X, 2 once 0.5X is tracked): every
    tracked order then fits a whole number of cycles and none leaks into another (a 0.5X
    component would swing a one-revolution 1X by its own amplitude).  An amplitude that
    changes along the window leaks into the order by at most half its change per radian.
    A line that is not an order of this rotor (the other rotor's 1X in a dual-rotor engine,
    at ``r = |omega_other / omega|`` orders) leaks into order n by
    ``|sinc((r - n) N)|``: 94 % for r = 1.2 and N = 1.  Pass ``revolutions`` (a longer
    window, N with ``(r - n) N`` whole: 5 for r = 1.2, or large) to read one rotor's orders
    under the other's lines; a steady dual-rotor run needs it, a run-up trades it against
    speed resolution.

Steady vectors (:func:`line_vectors`)
    The rotation angle at any sample is ``2 pi`` times the inverse of the same interpolation
    (:func:`revolutions_at`); one least-squares fit of a constant and the cos/sin of every
    line's angle over a whole window gives each line's vector at once (the fingerprint's
    1X/2X phases of both rotors).

Phase convention (as in ADRE / System 1)
    **phase lag** = the angle, in degrees of the filtered order's own cycle, from the
    keyphasor event to the next positive peak of that order: ``phase = -arg(c_n)`` wrapped to
    [0, 360).  A response that lags further behind the imbalance (as through a critical)
    has a *larger* phase lag.  For 0.5X the reference is the window's first event (windows
    hold an even number of revolutions, so every other event from the first one).

Units
    Amplitudes are in the signal's unit, peak (m peak for displacement channels);
    :func:`m_peak_to_um_pk_pk` and :func:`m_peak_to_mils_pk_pk` give the peak-to-peak units
    analysts read, :func:`rad_s_to_rpm` the speed in rpm.  Times in s, speeds in rad/s.
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import scipy  # its submodules load on first use (see the package docstring)

from ..speed_profile import scenario_profiles

#: orders tracked by default: 1X, 2X and 0.5X [-]
DEFAULT_ORDERS = (1.0, 2.0, 0.5)
#: angle samples per revolution of the resampled signal (resolves orders up to 16X) [-]
SAMPLES_PER_REV = 64
#: one mil (a thousandth of an inch) [m]
M_PER_MIL = 25.4e-6


def rad_s_to_rpm(omega: np.ndarray | float) -> np.ndarray | float:
    """Speed [rad/s] -> [rpm]."""
    return np.asarray(omega) * 60.0 / (2.0 * np.pi)


def m_peak_to_um_pk_pk(amplitude: np.ndarray | float) -> np.ndarray | float:
    """Amplitude [m peak] of a sinusoid -> [um pk-pk]."""
    return 2e6 * np.asarray(amplitude)


def m_peak_to_mils_pk_pk(amplitude: np.ndarray | float) -> np.ndarray | float:
    """Amplitude [m peak] of a sinusoid -> [mils pk-pk] (1 mil = 25.4 um)."""
    return 2.0 * np.asarray(amplitude) / M_PER_MIL


def wrap_degrees(phase_deg: np.ndarray | float) -> np.ndarray:
    """Angle [deg] wrapped to [0, 360)."""
    return np.mod(np.asarray(phase_deg, dtype=float), 360.0)


def phase_lag_deg(coefficient: np.ndarray | complex) -> np.ndarray:
    """Phase lag [deg, 0-360) of ``x = Re(c exp(i n theta))``: the keyphasor convention."""
    return wrap_degrees(-np.degrees(np.angle(coefficient)))


# ----------------------------------------------------------------------------- keyphasor
def keyphasor_from_angle(t: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Event times [s] where the rotation angle passes a whole number of turns.

    ``angle`` [rad] is the rotor's rotation angle at ``t``, 0 at its keyphasor mark,
    monotonic, of either sign (a counter-rotating rotor counts in its own sense); crossing
    instants are linear interpolations between samples, and ``t[0]`` is an event when the
    angle there is a whole number of turns.
    """
    t, angle = np.asarray(t, float), np.asarray(angle, float)
    _check_series(t, angle, "angle")
    sense = -1.0 if angle[-1] < angle[0] else 1.0
    turns = sense * angle / (2.0 * np.pi)
    whole = np.floor(turns)
    crossing = np.flatnonzero(np.diff(whole) > 0)
    if np.any(np.diff(whole)[crossing] > 1):
        raise ValueError("angle: more than one revolution between two samples; sample faster")
    target = whole[crossing + 1]
    s = (target - turns[crossing]) / (turns[crossing + 1] - turns[crossing])
    events = t[crossing] + s * (t[crossing + 1] - t[crossing])
    return np.concatenate([[t[0]], events]) if turns[0] == whole[0] else events


def rotation_angle(t: np.ndarray, speed: np.ndarray | float, angle0: float = 0.0) -> np.ndarray:
    """Rotation angle [rad] of a speed [rad/s] (a constant or one value per sample), from
    ``angle0`` at ``t[0]`` (trapezoidal integration, exact for a speed linear between samples)."""
    t = np.asarray(t, float)
    w = np.broadcast_to(np.asarray(speed, float), t.shape)
    return angle0 + np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(t))])


def keyphasor_from_speed(t: np.ndarray, speed: np.ndarray | float, angle0: float = 0.0) -> np.ndarray:
    """Keyphasor event times [s] of a rotor turning at ``speed`` [rad/s] (constant or per
    sample) whose rotation angle at ``t[0]`` is ``angle0`` [rad] (0: an event at ``t[0]``)."""
    return keyphasor_from_angle(t, rotation_angle(t, speed, angle0))


def steady_keyphasor(result, rotor: str) -> np.ndarray:
    """Keyphasor event times [s] of rotor ``'L'`` or ``'H'`` of a constant-speed
    :class:`~sim_core.result.SimulationResult`: its angle is ``omega t`` from the start of
    the simulation (t = 0, before the discarded transient), as its imbalance force's is."""
    profile = result.scenario["operating"].get("profile") or {"kind": "constant"}
    if profile.get("kind", "constant") != "constant":
        raise ValueError(f"rotor: the result's speed profile is '{profile['kind']}', not constant; "
                         "take the keyphasor from its keyphasor or speed channel")
    omega = {"L": result.omega_L, "H": result.omega_H}.get(rotor)
    if omega is None:
        raise ValueError(f"rotor: expected 'L' or 'H', got {rotor!r}")
    if omega == 0.0:
        raise ValueError(f"rotor: the {rotor} rotor does not turn; it has no keyphasor")
    return keyphasor_from_speed(result.t, omega, angle0=omega * float(result.t[0]))


def result_keyphasor(result, rotor: str) -> np.ndarray:
    """Exact keyphasor event times [s] of rotor ``'L'`` or ``'H'`` of any simulated result, inside
    its time span: from the closed-form angle of its scenario's speed profile
    (:mod:`sim_core.speed_profile`; sub-sample exact, as the sampled ``keyphasor_L``/``_H``
    pulses are not), and from :func:`steady_keyphasor` for a result stored before profiles."""
    if rotor not in ("L", "H"):
        raise ValueError(f"rotor: expected 'L' or 'H', got {rotor!r}")
    if "profile" not in result.scenario["operating"]:
        return steady_keyphasor(result, rotor)
    events = scenario_profiles(result.scenario)[rotor].events(float(result.t[-1]))
    if events.size == 0:
        raise ValueError(f"rotor: the {rotor} rotor does not turn; it has no keyphasor")
    return events[events >= result.t[0]]


def keyphasor_from_pulses(t: np.ndarray, pulse: np.ndarray, threshold: float | None = None) -> np.ndarray:
    """Event times [s] of the rising edges of a once-per-turn pulse channel through
    ``threshold`` (default: half-way between its minimum and maximum), interpolated
    linearly between samples."""
    t, pulse = np.asarray(t, float), np.asarray(pulse, float)
    _check_series(t, pulse, "pulse")
    low, high = float(pulse.min()), float(pulse.max())
    if threshold is None:
        if not high > low:
            raise ValueError("pulse: the channel is constant; no keyphasor events")
        threshold = 0.5 * (low + high)
    below = pulse < threshold
    rising = np.flatnonzero(below[:-1] & ~below[1:])
    s = (threshold - pulse[rising]) / (pulse[rising + 1] - pulse[rising])
    return t[rising] + s * (t[rising + 1] - t[rising])


def _check_series(t: np.ndarray, values: np.ndarray, name: str) -> None:
    if t.ndim != 1 or values.shape != t.shape:
        raise ValueError(f"{name}: expected one value per time sample ({t.size}), got shape {values.shape}")
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t: needs at least two strictly increasing times")


# ----------------------------------------------------------------------------- rotation angle from events
def revolution_times(events: np.ndarray) -> scipy.interpolate.CubicSpline:
    """Time [s] as a smooth function of revolutions counted from the first event (event k at
    k revolutions, angle 2 pi k): the cubic interpolation that follows a varying speed inside
    each revolution, and continues at the ends with the end cubics."""
    events = np.asarray(events, float)
    return scipy.interpolate.CubicSpline(np.arange(events.size, dtype=float), events)


#: :func:`revolutions_at` takes events whose periods differ by at most this share as equally
#: spaced (round-off of event times at a constant speed is ~1e-14 of a period)
CONSTANT_PERIOD_TOLERANCE = 1e-10


def revolutions_at(events: np.ndarray, t: np.ndarray, tolerance: float = 1e-13) -> np.ndarray:
    """Revolutions from the first event [-] at times ``t`` [s]: the inverse of
    :func:`revolution_times` (Newton steps from the linear interpolation between events), so
    that ``2 pi revolutions_at(events, t)`` is the rotation angle every order here refers to.
    ``tolerance`` is the accepted time error in revolutions [-]."""
    events, t = np.asarray(events, float), np.asarray(t, float)
    periods = np.diff(events)
    if events.size < 2 or np.any(periods <= 0):
        raise ValueError("keyphasor: needs at least two increasing event times")
    period = (events[-1] - events[0]) / (events.size - 1)
    if np.ptp(periods) <= CONSTANT_PERIOD_TOLERANCE * period:
        # constant speed: the interpolation is this straight line (its Newton steps cost 3 ms
        # of a steady fingerprint)
        return (t - events[0]) / period
    time_of_rev = revolution_times(events)
    k = np.arange(events.size, dtype=float)
    rev = np.interp(t, events, k)
    rev = np.where(t < events[0], (t - events[0]) / (events[1] - events[0]), rev)
    rev = np.where(t > events[-1], k[-1] + (t - events[-1]) / (events[-1] - events[-2]), rev)
    rev_speed = time_of_rev.derivative()
    for _ in range(20):
        step = (time_of_rev(rev) - t) / rev_speed(rev)
        rev = rev - step
        if np.max(np.abs(step), initial=0.0) < tolerance:
            break
    return rev


#: the normal equations of :func:`line_vectors` are solved while their matrix's condition number
#: is below this (their relative error is about it x 1e-16); above, the SVD least squares is.
#: Lines a window's resolution apart (the fingerprint's) have nearly orthogonal columns: the
#: solve is then 8x cheaper than the SVD for the same vectors to round-off.
GRAM_CONDITION_LIMIT = 1e6


def line_vectors(signals: Mapping[Hashable, np.ndarray],
                 angles: dict[str, np.ndarray]) -> dict[Hashable, dict[str, complex]]:
    """Vector ``c`` [signal unit] of each line in each of ``signals`` (same samples), by one
    least-squares fit of ``x ~ c0 + sum_l Re(c_l exp(i phi_l))`` per signal over the samples,
    where ``angles[l]`` holds the line's angle ``phi_l`` [rad] at each sample (``n theta`` for
    order n of a rotor at angle theta).  ``|c_l|`` is the amplitude [peak] and
    :func:`phase_lag_deg` of ``c_l`` its phase lag: ``x ~ |c| cos(phi - phase)``.  Unlike one DFT
    window, the fit separates lines that do not fit whole cycles in the samples (another rotor's
    1X, a steady window of any length).  The signals share one design matrix and its factor."""
    names = list(signals)
    if not names:
        return {}
    samples = np.asarray(signals[names[0]]).shape[0]
    lines = list(angles)
    columns = [np.ones(samples)]
    for line in lines:
        phi = np.asarray(angles[line], float)
        if phi.shape != (samples,):
            raise ValueError(f"angles: {line} has shape {phi.shape}, the signals ({samples},)")
        columns += [np.cos(phi), np.sin(phi)]
    design = np.column_stack(columns)
    gram = design.T @ design
    # one signal at a time: a signal's vectors do not depend on which others share the call (an
    # ensemble's member 1 gets its single run's fingerprint bit for bit, sim_core.ensemble)
    if np.linalg.cond(gram) < GRAM_CONDITION_LIMIT:
        factor = scipy.linalg.cho_factor(gram, check_finite=False)

        def fit(x: np.ndarray) -> np.ndarray:
            return scipy.linalg.cho_solve(factor, design.T @ x, check_finite=False)
    else:
        def fit(x: np.ndarray) -> np.ndarray:
            return np.linalg.lstsq(design, x, rcond=None)[0]
    out = {}
    for name in names:
        c = fit(np.asarray(signals[name], float))
        # a cos(phi) + b sin(phi) = Re((a - i b) exp(i phi))
        out[name] = {line: complex(c[1 + 2 * i], -c[2 + 2 * i]) for i, line in enumerate(lines)}
    return out


# ----------------------------------------------------------------------------- order tracking
@dataclass(frozen=True)
class OrderTrack:
    """One order of one signal against one keyphasor: a value per window of revolutions."""

    order: float               # n of nX [-]
    revolutions: int           # revolutions per window [-]
    time: np.ndarray           # window centre (in angle) [s]
    speed: np.ndarray          # mean speed over the window, 2 pi N / window duration [rad/s]
    amplitude: np.ndarray      # [signal unit] peak (m peak for displacements)
    phase_lag_deg: np.ndarray  # keyphasor convention, 0-360 [deg]

    @property
    def vector(self) -> np.ndarray:
        """Complex ``c_n`` with ``x ~ Re(c_n exp(i n theta))`` [signal unit]."""
        return self.amplitude * np.exp(-1j * np.radians(self.phase_lag_deg))

    def to_dict(self) -> dict:
        return {"order": self.order, "revolutions_per_window": self.revolutions,
                "time_s": self.time.tolist(), "speed_rad_s": self.speed.tolist(),
                "speed_rpm": rad_s_to_rpm(self.speed).tolist(), "amplitude": self.amplitude.tolist(),
                "phase_lag_deg": self.phase_lag_deg.tolist()}


def revolutions_per_window(orders: tuple[float, ...]) -> int:
    """Fewest whole revolutions holding a whole number of cycles of every order."""
    n = 1
    for order in orders:
        frac = Fraction(order).limit_denominator(16)
        if order <= 0 or abs(float(frac) - order) > 1e-9:
            raise ValueError(f"orders: {order} is not a positive ratio of small integers (e.g. 0.5, 1, 2)")
        n = math.lcm(n, frac.denominator)
    return n


def track_orders(t: np.ndarray, signal: np.ndarray, keyphasor: np.ndarray,
                 orders: tuple[float, ...] = DEFAULT_ORDERS,
                 samples_per_rev: int = SAMPLES_PER_REV, revolutions: int | None = None) -> dict[float, OrderTrack]:
    """Amplitude and phase lag of each order of ``signal`` per window of revolutions.

    ``keyphasor`` holds the event times [s] of the reference rotor (inside ``t``); the
    module docstring states the method and the phase convention.  ``revolutions`` (default
    the fewest, :func:`revolutions_per_window`; else a multiple of it) is the window length.
    """
    t, x = np.asarray(t, float), np.asarray(signal, float)
    _check_series(t, x, "signal")
    N = revolutions_per_window(orders)
    if revolutions is not None:
        if revolutions < 1 or revolutions % N:
            raise ValueError(f"revolutions: {revolutions} is not a positive multiple of {N}, "
                             f"the fewest revolutions holding whole cycles of orders {orders}")
        N = revolutions
    if samples_per_rev < 4 * max(orders):
        raise ValueError(f"samples_per_rev: {samples_per_rev} does not resolve order {max(orders)}")
    events = np.asarray(keyphasor, float)
    events = events[(events >= t[0]) & (events <= t[-1])]
    if events.size < max(3, N + 1) or np.any(np.diff(events) <= 0):
        raise ValueError(f"keyphasor: needs at least {max(3, N + 1)} increasing event times inside the signal")
    time_of_rev = revolution_times(events)
    x_of_t = scipy.interpolate.make_interp_spline(t, x, k=3)
    n_win = (events.size - 1) // N
    rev = np.arange(n_win * N * samples_per_rev) / samples_per_rev
    windows = x_of_t(np.clip(time_of_rev(rev), t[0], t[-1])).reshape(n_win, N * samples_per_rev)
    angle = 2.0 * np.pi * np.arange(N * samples_per_rev) / samples_per_rev
    starts = np.arange(n_win) * N
    centre = time_of_rev(starts + 0.5 * N)
    speed = 2.0 * np.pi * N / (events[starts + N] - events[starts])
    out = {}
    for order in orders:
        c = 2.0 / (N * samples_per_rev) * windows @ np.exp(-1j * order * angle)
        out[float(order)] = OrderTrack(order=float(order), revolutions=N, time=centre, speed=speed,
                                       amplitude=np.abs(c), phase_lag_deg=phase_lag_deg(c))
    return out
