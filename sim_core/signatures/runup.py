"""Run-up and coast-down signatures: the keyphasor of a result or measurement, cascades (spectra
of successive windows against speed), full cascades and the shaft centreline.

Keyphasor of a record (:func:`rotor_keyphasor`)
    A result or a measurement may carry, per rotor ``L``/``H``, a speed channel ``speed_L``
    [rad/s per sample] and a keyphasor channel ``keyphasor_L`` (a once-per-turn pulse: 1.0 on
    the first sample at or after each event in a simulated result, any pulse train of a
    measured keyphasor).  The events come from, in order of preference:

    0. a simulated result's speed profile (:func:`~.order_tracking.result_keyphasor`: the closed
       form of the angle its ``speed_L``/``speed_H`` channels sample; exact);
    1. the speed channel, integrated (:func:`~.order_tracking.rotation_angle`): sub-sample
       exact between samples; its angle at the first sample is set by the pulses of the
       keyphasor channel when there is one (the offset that puts every event inside the sample
       interval where its pulse rose: within a fraction of one sample), else taken as 0 (the
       phase reference is then the first sample, stated in ``phase_reference``);
    2. the keyphasor channel alone (rising edges, :func:`~.order_tracking.keyphasor_from_pulses`,
       each within half a sample interval; the event times against their revolution count
       are smoothed by a cubic Savitzky-Golay filter over ``DEJITTER_REVOLUTIONS``, which
       follows any speed that is smooth over that many turns and divides the jitter of the
       speed per revolution by about three);
    3. the constant speed of the record: a constant-speed result's scenario angle
       (:func:`~.order_tracking.steady_keyphasor`), or a measurement's constant speed from its
       first sample (an arbitrary phase reference).

Cascade (:func:`cascade`, :func:`full_cascade`)
    Windows of ``window_s`` seconds, evenly spaced from the start to the end of the record
    (half overlapping, further apart when that would exceed ``max_windows``); each row is
    :func:`~.spectrum.amplitude_spectrum` (peak amplitude) or :func:`~.spectrum.full_spectrum`
    (whirl radius, > 0 Hz forward) of its window, with the window's mean speed of the chosen
    rotor (revolutions counted from the keyphasor events over the window's duration).  On the
    order axis every row is read at the same orders ``f / f_rotor`` (linear interpolation of
    its bins), up to the highest order every row reaches.

Shaft centreline (:func:`shaft_centerline`)
    The mean x and y over each group of whole revolutions (between keyphasor events: the
    trapezoidal integral of the samples, interpolated at the events, over the group's
    duration), against its mean speed: the journal's static position as the speed changes.
    It moves with the load only when gravity (or another static load) is applied.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
import scipy  # its submodules load on first use (see the package docstring)

from ..result import channel_unit
from .order_tracking import (keyphasor_from_angle, keyphasor_from_pulses, keyphasor_from_speed, m_peak_to_mils_pk_pk,
                             m_peak_to_um_pk_pk, rad_s_to_rpm, result_keyphasor, revolutions_per_window,
                             rotation_angle, steady_keyphasor, track_orders)
from ..speed_profile import scenario_profiles
from .spectrum import amplitude_spectrum, full_spectrum

ROTOR_KEYS = ("L", "H")
#: where the events of a keyphasor came from (see the module docstring)
FROM_SPEED, FROM_PULSES, FROM_CONSTANT = "speed channel", "keyphasor channel", "constant speed"
#: cascade rows and their overlap: windows at least half a window apart
DEFAULT_MAX_WINDOWS = 100
#: revolutions of the smoothing of pulse-channel events (odd) [-]
DEJITTER_REVOLUTIONS = 9
MIN_HOP_FRACTION = 0.5


def speed_channel(rotor: str) -> str:
    """Name of the speed channel of rotor ``'L'`` or ``'H'`` [rad/s]."""
    return f"speed_{rotor}"


def keyphasor_channel(rotor: str) -> str:
    """Name of the once-per-turn pulse channel of rotor ``'L'`` or ``'H'`` [-]."""
    return f"keyphasor_{rotor}"


def keyphasor_inputs(available: list[str] | tuple[str, ...] | Mapping[str, Any], rotor: str) -> list[str]:
    """The channels :func:`rotor_keyphasor` reads for ``rotor``, of those ``available``: a
    reader decodes only these."""
    return [name for name in (speed_channel(rotor), keyphasor_channel(rotor)) if name in available]


@dataclass(frozen=True)
class RotorKeyphasor:
    """Keyphasor events of one rotor and where they came from."""

    rotor: str                 # 'L' or 'H'
    events: np.ndarray         # event times [s], increasing
    source: str                # FROM_SPEED, FROM_PULSES or FROM_CONSTANT
    phase_reference: str       # what phase 0 means for this record

    def revolutions_at(self, t: np.ndarray | float) -> np.ndarray:
        """Revolutions counted from the first event at times ``t`` (linear between events,
        continued at the end periods beyond them)."""
        e = self.events
        k = np.arange(e.size, dtype=float)
        t = np.asarray(t, float)
        inside = np.interp(t, e, k)
        before = (t - e[0]) / (e[1] - e[0])
        after = k[-1] + (t - e[-1]) / (e[-1] - e[-2])
        return np.where(t < e[0], before, np.where(t > e[-1], after, inside))

    def mean_speed(self, start: np.ndarray, stop: np.ndarray) -> np.ndarray:
        """Mean speed magnitude [rad/s] over each interval [start, stop] [s]."""
        return 2.0 * np.pi * (self.revolutions_at(stop) - self.revolutions_at(start)) / (np.asarray(stop) - start)


def rotor_keyphasor(record: Any, rotor: str) -> RotorKeyphasor:
    """Keyphasor events of rotor ``'L'`` or ``'H'`` of a result or measurement (``t``,
    ``channels``, ``omega_L``/``omega_H``, and ``scenario`` for a result): from its speed
    channel, else its keyphasor channel, else its constant speed (module docstring).
    ValueError (``rotor: ...``) when the rotor has none, or fewer than two events."""
    keyphasor = _keyphasor(record, rotor)
    if keyphasor.events.size < 2:
        raise ValueError(f"rotor: the record holds {keyphasor.events.size} keyphasor event(s) of the {rotor} rotor; "
                         "at least two (one whole revolution) are needed")
    return keyphasor


def _samples_profile(record: Any, rotor: str, speed: np.ndarray) -> bool:
    """Whether ``speed`` is the record's scenario speed profile at its samples (a simulated
    result's channel is; a record assembled otherwise may carry a scenario it was not run from)."""
    scenario = getattr(record, "scenario", None) or {}
    if "profile" not in scenario.get("operating", {}):
        return False
    profile = scenario_profiles(scenario)[rotor].speed(np.asarray(record.t, float))
    return bool(np.allclose(profile, speed, rtol=1e-9, atol=1e-9 * max(float(np.abs(speed).max()), 1.0)))


def _keyphasor(record: Any, rotor: str) -> RotorKeyphasor:
    if rotor not in ROTOR_KEYS:
        raise ValueError(f"rotor: expected 'L' or 'H', got {rotor!r}")
    t, channels = np.asarray(record.t, float), record.channels
    speed_name, pulse_name = speed_channel(rotor), keyphasor_channel(rotor)
    if speed_name in channels and _samples_profile(record, rotor, np.asarray(channels[speed_name], float)):
        # a simulated result: its speed channel is the scenario's profile, whose angle is known
        # in closed form (exact, where integrating the samples is exact only to their spacing)
        return RotorKeyphasor(rotor, result_keyphasor(record, rotor), FROM_SPEED,
                              f"the scenario's speed profile, the {speed_name} channel's exact integral (angle 0 "
                              f"where the {rotor} imbalance of phase 0 points along +x)")
    pulse = np.asarray(channels[pulse_name], float) if pulse_name in channels else None
    if speed_name in channels:
        speed = np.asarray(channels[speed_name], float)
        if not np.any(speed != 0.0):
            raise ValueError(f"rotor: the {rotor} rotor does not turn ({speed_name} is 0); it has no keyphasor")
        angle = rotation_angle(t, speed)
        if pulse is not None and pulse.max() > pulse.min():
            angle0 = _start_angle(t, angle, pulse)
            reference = f"the {pulse_name} pulses (the {speed_name} channel integrated between them)"
        else:
            angle0 = 0.0
            reference = (f"arbitrary: the {rotor} rotor's angle at the first sample is taken as 0 "
                         f"(no {pulse_name} channel)")
        return RotorKeyphasor(rotor, keyphasor_from_angle(t, angle + angle0), FROM_SPEED, reference)
    if pulse is not None:
        events = keyphasor_from_pulses(t, pulse)
        if events.size >= DEJITTER_REVOLUTIONS:
            events = scipy.signal.savgol_filter(events, DEJITTER_REVOLUTIONS, 3)
        return RotorKeyphasor(rotor, events, FROM_PULSES,
                              f"the rising edges of the {pulse_name} pulses (within half a sample interval)")
    if hasattr(record, "scenario"):
        return RotorKeyphasor(rotor, steady_keyphasor(record, rotor), FROM_CONSTANT,
                              f"the {rotor} imbalance along +x (the scenario's constant speed, angle 0 at t = 0)")
    omega = {"L": record.omega_L, "H": record.omega_H}[rotor]
    if not omega:
        raise ValueError(f"rotor: the {rotor} rotor does not turn; it has no keyphasor")
    return RotorKeyphasor(rotor, keyphasor_from_speed(t, omega), FROM_CONSTANT,
                          f"arbitrary: the first sample (constant speed omega_{rotor}, no {speed_name} or "
                          f"{pulse_name} channel)")


def _start_angle(t: np.ndarray, angle: np.ndarray, pulse: np.ndarray) -> float:
    """Angle [rad] at ``t[0]`` that puts each whole turn of ``angle + angle0`` inside the
    sample interval (t[i-1], t[i]] where a pulse rose: the middle of the offsets every pulse
    allows (their circular mean if noise leaves none common)."""
    sense = -1.0 if angle[-1] < angle[0] else 1.0
    turns = sense * angle / (2.0 * np.pi)
    below = pulse < 0.5 * (pulse.min() + pulse.max())
    rising = np.flatnonzero(below[:-1] & ~below[1:]) + 1
    if rising.size == 0:
        return 0.0
    low = np.mod(-turns[rising], 1.0)             # offsets putting a whole turn at t[i] ...
    width = turns[rising] - turns[rising - 1]     # ... up to one sample earlier
    low = low - np.round(low - low[0])
    lo, hi = float(low.max()), float((low + width).min())
    if lo <= hi:
        offset = 0.5 * (lo + hi)
    else:
        offset = float(np.angle(np.mean(np.exp(2j * np.pi * (low + 0.5 * width))))) / (2.0 * np.pi)
    return sense * 2.0 * np.pi * offset


# ----------------------------------------------------------------------------- Bode and polar
#: the phase convention every phase answer states (see :mod:`.order_tracking`)
PHASE_CONVENTION = ("phase lag [deg, 0-360): the angle, in degrees of the order's own cycle, from the keyphasor "
                    "event to the next positive peak of the order (ADRE / System 1 convention); it grows as the "
                    "response lags further behind the imbalance, as through a critical")
#: units of the speed axis of every run-up answer
SPEED_UNITS = {"time_s": "s", "speed_rad_s": "rad/s", "speed_rpm": "rpm"}


def bode_data(record: Any, channel: str, rotor: str, order: float = 1.0, revolutions: int | None = None,
              max_points: int | None = None) -> dict[str, Any]:
    """Bode (and polar) data of one order of one channel against rotor ``'L'``/``'H'``'s
    keyphasor: per window of ``revolutions`` (default the fewest holding whole cycles of the
    order, more when that gives over ``max_points`` windows) its speed [rad/s, rpm], amplitude
    [channel unit peak; um and mils pk-pk for a displacement] and phase lag [deg], with the
    units and the convention.  ValueError ``field: reason`` (rotor, order, revolutions, channel)."""
    if channel not in record.channels:
        raise ValueError(f"channel: {channel!r} is not in this record (it has {', '.join(record.channels)})")
    keyphasor = rotor_keyphasor(record, rotor)
    try:
        fewest = revolutions_per_window((order,))
    except ValueError as exc:
        raise ValueError(f"order: {str(exc).partition(': ')[2]}") from None
    if revolutions is None:
        windows = max(keyphasor.events.size - 1, 1) // fewest
        revolutions = fewest * max(1, math.ceil(windows / (max_points or windows or 1)))
    try:
        track = track_orders(record.t, record.channels[channel], keyphasor.events, (order,),
                             revolutions=revolutions)[float(order)]
    except ValueError as exc:
        field, _, message = str(exc).partition(": ")
        raise ValueError(f"{field if field == 'revolutions' else 'rotor'}: {message}") from None
    if max_points is not None and track.time.size > max_points:
        raise ValueError(f"revolutions: {revolutions} revolutions per vector give {track.time.size} vectors; "
                         f"at most {max_points}")
    unit = channel_unit(channel)
    metres = unit == "m"
    other = record.omega_H if rotor == "L" else record.omega_L
    note = None
    if other and revolutions == fewest:
        note = ("the other rotor's lines leak into this order over windows of few revolutions: "
                "pass more revolutions to read one rotor's order under the other's")
    return {"channel": channel, "rotor": rotor, "order": float(order), "unit": unit,
            "revolutions_per_window": track.revolutions, "n_points": int(track.time.size),
            "time_s": track.time, "speed_rad_s": track.speed, "speed_rpm": rad_s_to_rpm(track.speed),
            "amplitude": track.amplitude,
            "amplitude_um_pk_pk": m_peak_to_um_pk_pk(track.amplitude) if metres else None,
            "amplitude_mils_pk_pk": m_peak_to_mils_pk_pk(track.amplitude) if metres else None,
            "phase_lag_deg": track.phase_lag_deg, "phase_convention": PHASE_CONVENTION,
            "keyphasor": {"source": keyphasor.source, "phase_reference": keyphasor.phase_reference}, "note": note,
            "units": {**SPEED_UNITS, "amplitude": f"{unit} peak", "amplitude_um_pk_pk": "um pk-pk",
                      "amplitude_mils_pk_pk": "mils pk-pk", "phase_lag_deg": "deg"}}


# ----------------------------------------------------------------------------- cascades
@dataclass(frozen=True)
class Cascade:
    """Spectra of successive windows against the chosen rotor's speed."""

    time: np.ndarray          # window centres [s]
    speed: np.ndarray         # mean speed of the rotor over each window [rad/s]
    axis: str                 # 'hz' or 'order'
    bins: np.ndarray          # frequency [Hz] (two-sided for a full cascade) or order [-]
    amplitude: np.ndarray     # (windows, bins) [signal unit] peak, or whirl radius [m]
    window_s: float           # window length [s]
    n_samples: int            # samples per window
    forward_share: np.ndarray | None = None    # per window, full cascade only
    backward_share: np.ndarray | None = None


def window_starts(n: int, width: int, max_windows: int) -> np.ndarray:
    """First samples of evenly spaced windows of ``width`` samples over ``n`` samples:
    half-overlapping, fewer (further apart) when that would exceed ``max_windows``."""
    if width > n:
        raise ValueError(f"window_s: the window ({width} samples) is longer than the record ({n} samples)")
    if max_windows < 1:
        raise ValueError("max_windows: must be at least 1")
    hop = max(int(math.ceil(MIN_HOP_FRACTION * width)), 1)
    count = min((n - width) // hop + 1, max_windows)
    return np.round(np.linspace(0, n - width, count)).astype(int) if count > 1 else np.zeros(1, int)


def _rows(t: np.ndarray, sample_rate: float, keyphasor: RotorKeyphasor, window_s: float, max_windows: int,
          spectrum_of: Callable[[int, int], Any]) -> tuple[np.ndarray, np.ndarray, list[Any], int]:
    width = int(round(window_s * sample_rate))
    if width < 8:
        raise ValueError(f"window_s: {window_s} s is {width} samples at {sample_rate:g} Hz; at least 8 are needed")
    starts = window_starts(t.size, width, max_windows)
    begin, end = t[starts], t[starts + width - 1]
    return 0.5 * (begin + end), keyphasor.mean_speed(begin, end), [spectrum_of(a, a + width) for a in starts], width


def _on_axis(frequency: np.ndarray, rows: np.ndarray, speed: np.ndarray, axis: str, max_frequency_hz: float | None,
             two_sided: bool) -> tuple[np.ndarray, np.ndarray]:
    """(bins, amplitude rows) on the Hz axis up to ``max_frequency_hz``, or on a common order
    axis (the finest order step of any row, up to the highest order all rows reach)."""
    top = max_frequency_hz if max_frequency_hz is not None else np.inf
    if axis == "hz":
        keep = np.abs(frequency) <= top
        return frequency[keep], rows[:, keep]
    if axis != "order":
        raise ValueError(f"axis: expected 'hz' or 'order', got {axis!r}")
    f_rot = speed / (2.0 * np.pi)
    if np.any(f_rot <= 0):
        raise ValueError("axis: the rotor stands still in a window; use axis=hz")
    step = (frequency[1] - frequency[0]) / f_rot.max()
    highest = min(float(np.abs(frequency).max()), top) / f_rot.max()
    positive = np.arange(0.0, highest + 0.5 * step, step)
    orders = np.concatenate([-positive[:0:-1], positive]) if two_sided else positive
    return orders, np.stack([np.interp(orders * f, frequency, row) for f, row in zip(f_rot, rows)])


def cascade(t: np.ndarray, signal: np.ndarray, sample_rate: float, keyphasor: RotorKeyphasor, window_s: float,
            axis: str = "hz", max_frequency_hz: float | None = None, max_windows: int = DEFAULT_MAX_WINDOWS,
            window: str = "hann") -> Cascade:
    """Amplitude spectra of successive windows of one channel against the rotor's speed."""
    x = np.asarray(signal, float)
    centre, speed, spectra, width = _rows(np.asarray(t, float), sample_rate, keyphasor, window_s, max_windows,
                                          lambda a, b: amplitude_spectrum(x[a:b], sample_rate, window))
    bins, rows = _on_axis(spectra[0].frequency_hz, np.stack([s.amplitude for s in spectra]), speed, axis,
                          max_frequency_hz, two_sided=False)
    return Cascade(centre, speed, axis, bins, rows, width / sample_rate, width)


def full_cascade(t: np.ndarray, x: np.ndarray, y: np.ndarray, sample_rate: float, keyphasor: RotorKeyphasor,
                 window_s: float, axis: str = "hz", max_frequency_hz: float | None = None,
                 max_windows: int = DEFAULT_MAX_WINDOWS, window: str = "hann") -> Cascade:
    """Full spectra of ``x + i y`` of successive windows (> 0 forward whirl, < 0 backward)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    centre, speed, spectra, width = _rows(np.asarray(t, float), sample_rate, keyphasor, window_s, max_windows,
                                          lambda a, b: full_spectrum(x[a:b], y[a:b], sample_rate, window))
    bins, rows = _on_axis(spectra[0].frequency_hz, np.stack([s.amplitude for s in spectra]), speed, axis,
                          max_frequency_hz, two_sided=True)
    share = [(s.forward_share, s.backward_share) for s in spectra]
    nan = float("nan")
    return Cascade(centre, speed, axis, bins, rows, width / sample_rate, width,
                   forward_share=np.array([nan if f is None else f for f, _ in share]),
                   backward_share=np.array([nan if b is None else b for _, b in share]))


# ----------------------------------------------------------------------------- centreline
@dataclass(frozen=True)
class Centerline:
    """Mean position of a station over groups of whole revolutions against speed."""

    time: np.ndarray           # group centres [s]
    speed: np.ndarray          # mean speed over each group [rad/s]
    x: np.ndarray              # mean x [m]
    y: np.ndarray              # mean y [m]
    revolutions: int           # revolutions per group


def _cumulative(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(t))])


def shaft_centerline(t: np.ndarray, x: np.ndarray, y: np.ndarray, keyphasor: RotorKeyphasor,
                     revolutions: int = 1) -> Centerline:
    """Mean x and y [m] over each group of ``revolutions`` whole revolutions."""
    t = np.asarray(t, float)
    if revolutions < 1:
        raise ValueError("revolutions: must be at least 1")
    events = keyphasor.events[(keyphasor.events >= t[0]) & (keyphasor.events <= t[-1])]
    bounds = events[::revolutions]
    if bounds.size < 2:
        raise ValueError(f"revolutions: the record holds {max(events.size - 1, 0)} whole revolutions of the "
                         f"{keyphasor.rotor} rotor; fewer than one group of {revolutions}")
    duration = np.diff(bounds)
    means = [np.diff(np.interp(bounds, t, _cumulative(t, np.asarray(v, float)))) / duration for v in (x, y)]
    return Centerline(time=0.5 * (bounds[1:] + bounds[:-1]), speed=2.0 * np.pi * revolutions / duration,
                      x=means[0], y=means[1], revolutions=revolutions)
