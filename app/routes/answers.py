"""The answers a simulation result and a measurement share: channels over time, the amplitude
spectrum with labelled peaks, the full spectrum and the orbit, and the run-up answers (Bode and
polar, cascade, full cascade, shaft centreline), with the same options.

Each function takes what :func:`sim_core.signatures.fingerprint` reads (``t``, ``channels``,
``sample_rate``, ``omega_L``, ``omega_H``, ``info``): a :class:`~sim_core.result.SimulationResult`
or a :class:`~services.ingest.MeasuredRecord`.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

import numpy as np
from fastapi import Query

from sim_core.result import channel_unit
from sim_core.signatures import WINDOWS, amplitude_spectrum, bearing_lines, find_peaks_labelled, full_spectrum, jsonable
from sim_core.signatures import orbit as orbit_shape
from sim_core.signatures.order_tracking import M_PER_MIL, rad_s_to_rpm
from sim_core.signatures.runup import (SPEED_UNITS, RotorKeyphasor, bode_data, cascade, full_cascade,
                                       keyphasor_inputs, rotor_keyphasor, shaft_centerline)

from ..common import channel_points
from ..errors import validation_error
from ..resample import minmax, peak_hold
from ..schemas_runup import Rotor

Window = Literal[WINDOWS]  # type: ignore[valid-type]
OrbitFilter = Literal["raw", "1X_L", "1X_H"]
MaxPoints = Annotated[int | None, Query(ge=10, le=1_000_000, description="most points per channel returned "
                                        "(at most DUALROTOR_MAX_CHANNEL_POINTS; default 2000 for time series and "
                                        "orbits, 5000 for spectra, or that limit if lower)", examples=[2000])]
MaxFrequency = Annotated[float | None, Query(gt=0.0, le=1e6, description="highest frequency returned [Hz] "
                                             "(default: Nyquist)", examples=[500.0])]
WindowQuery = Annotated[Window, Query(description="window of the FFT")]
FilterQuery = Annotated[OrbitFilter, Query(description="raw, or the 1X component of the LP or HP rotor")]
#: default points of time series and orbits, and of spectra
SERIES_POINTS, SPECTRUM_POINTS = 2000, 5000
#: most rows of a cascade, and default rows and bins per row
MAX_CASCADE_WINDOWS, CASCADE_WINDOWS, CASCADE_BINS = 400, 100, 500


def channels_answer(owner_id: str, record: Any, max_points: int, names: list[str] | None = None) -> dict[str, Any]:
    """The ``names`` channels of ``record`` (all when None) over time, min/max per bucket
    beyond ``max_points``, with the keyphasor events of both rotors."""
    wanted = {n: record.channels[n] for n in (names if names is not None else record.channels)}
    t, values, bucket = minmax(record.t, wanted, max_points)
    return jsonable({"id": owner_id, "sample_rate": record.sample_rate, "n_samples": int(record.t.size),
                     "downsampled": bucket > 1, "bucket_size": bucket, "t": t,
                     "channels": {n: {"unit": channel_unit(n), "values": v} for n, v in values.items()},
                     "keyphasor": _marks(record, float(record.t[0]), float(record.t[-1]), max_points)})


def spectrum_answer(owner_id: str, record: Any, channel: str, window: str, max_frequency_hz: float | None,
                    max_points: int) -> dict[str, Any]:
    """Peak-amplitude spectrum of one channel, its peaks labelled by the speed combinations
    and the bearing lines of the record (a measurement has none)."""
    spectrum = amplitude_spectrum(record.channels[channel], record.sample_rate, window)
    table = find_peaks_labelled(spectrum, record.omega_L, record.omega_H, extra_lines=bearing_lines(record.info))
    keep = spectrum.frequency_hz <= (max_frequency_hz if max_frequency_hz is not None else np.inf)
    frequency, amplitude, shrunk = peak_hold(spectrum.frequency_hz[keep], spectrum.amplitude[keep], max_points)
    peaks = [p.to_dict() for p in table.peaks if max_frequency_hz is None or p.frequency_hz <= max_frequency_hz]
    return jsonable({"id": owner_id, "channel": channel, "unit": channel_unit(channel), "window": window,
                     "sample_rate": spectrum.sample_rate, "n_samples": spectrum.n_samples, "mean": spectrum.mean,
                     "omega_L": record.omega_L, "omega_H": record.omega_H, "downsampled": shrunk,
                     "frequency_hz": frequency, "amplitude": amplitude, "peaks": peaks,
                     "noise_floor": table.noise_floor, "amplitude_threshold": table.amplitude_threshold})


def full_spectrum_answer(owner_id: str, record: Any, station: str, window: str, max_frequency_hz: float | None,
                         max_points: int) -> dict[str, Any]:
    """Spectrum of ``x + i y`` of one station (positive frequencies whirl forward)."""
    fs = full_spectrum(record.channels[f"{station}.x"], record.channels[f"{station}.y"], record.sample_rate, window)
    keep = np.abs(fs.frequency_hz) <= (max_frequency_hz if max_frequency_hz is not None else np.inf)
    frequency, amplitude, shrunk = peak_hold(fs.frequency_hz[keep], fs.amplitude[keep], max_points)
    return jsonable({"id": owner_id, "station": station, "unit": "m", "window": window, "sample_rate": fs.sample_rate,
                     "n_samples": fs.n_samples, "downsampled": shrunk, "frequency_hz": frequency,
                     "amplitude": amplitude, "mean_x": fs.mean_x, "mean_y": fs.mean_y,
                     "forward_share": fs.forward_share, "backward_share": fs.backward_share})


def orbit_answer(owner_id: str, record: Any, station: str, filter: str, max_points: int) -> dict[str, Any]:
    """The orbit of a station, raw or filtered to one rotor's 1X, with its shape; the latest
    ``max_points`` samples.  422 when the filter's rotor stands still."""
    speed = {"raw": 1.0, "1X_L": record.omega_L, "1X_H": record.omega_H}[filter]
    if speed == 0.0:
        raise validation_error([(("query", "filter"), f"filter {filter} needs a turning rotor: its speed is 0 "
                                 "in this result", "value_error")])
    shape = orbit_shape(record.channels[f"{station}.x"], record.channels[f"{station}.y"], record.sample_rate,
                        filter=None if filter == "raw" else filter, omega_L=record.omega_L, omega_H=record.omega_H)
    start = max(0, shape.x.size - max_points)
    marks = _marks(record, float(record.t[start]), float(record.t[-1]), max_points,
                   orbit=(record.t[start:], shape.x[start:], shape.y[start:]))
    return jsonable({"keyphasor": marks, "id": owner_id, "station": station, "filter": filter, "unit": "m",
                     "n_samples": int(shape.x.size - start), "t_start": float(record.t[start]),
                     "x": shape.x[start:], "y": shape.y[start:], "major": shape.major, "minor": shape.minor,
                     "inclination": shape.inclination, "whirl": shape.whirl, "whirl_vs_rotor": shape.whirl_vs_rotor,
                     "forward_radius": shape.forward_radius, "backward_radius": shape.backward_radius,
                     "omega": shape.omega})


# ------------------------------------------------------------------ run-up answers
RotorQuery = Annotated[Rotor, Query(description="reference rotor: its keyphasor and speed (LP or HP)")]
OrderQuery = Annotated[float, Query(gt=0.0, le=16.0, allow_inf_nan=False,
                                    description="order n of nX tracked: 0.5, 1, 2, ... (a ratio of small integers)",
                                    examples=[1.0])]
RevolutionsQuery = Annotated[int | None, Query(ge=1, le=10_000, description="revolutions per vector (default: the "
                                               "fewest holding whole cycles of the order, more when the record "
                                               "would give more than max_points vectors)")]
CascadeAxis = Annotated[Literal["hz", "order"], Query(description="bins in Hz, or in orders of the rotor")]
WindowSeconds = Annotated[float | None, Query(gt=0.0, le=100.0, allow_inf_nan=False, description="length of each "
                                              "spectrum's window [s] (default: 16 revolutions of the rotor at its "
                                              "mean speed)", examples=[0.1])]
MaxWindows = Annotated[int, Query(ge=1, le=MAX_CASCADE_WINDOWS, description="most windows (rows) returned; "
                                  "windows are half-overlapping, further apart beyond this")]
#: API rotor names, and the default window of a cascade [revolutions]
ROTORS = {"LP": "L", "HP": "H"}
CASCADE_REVOLUTIONS = 16
_MARKS_ROTORS = ("LP", "HP")


#: a cascade's values at most: this many times the per-channel limit
CASCADE_VALUES_PER_CHANNEL_LIMIT = 10
NO_GRAVITY = ("gravity is off in this scenario: without a static load the centreline stays near the bearing centres "
              "and shows only what the nonlinear forces shift")


def cascade_points(max_windows: int, max_points: int | None, settings: Any) -> int:
    """Bins per row of a cascade: ``max_points`` (default CASCADE_BINS) within the channel
    limit, fewer when ``max_windows`` rows of them would exceed CASCADE_VALUES_PER_CHANNEL_LIMIT
    x that limit (the rows are then peak-held further, as ``downsampled`` says)."""
    bins = channel_points(max_points, settings, CASCADE_BINS)
    return max(1, min(bins, CASCADE_VALUES_PER_CHANNEL_LIMIT * settings.max_channel_points // max_windows))


def keyphasor_names(available, rotors=_MARKS_ROTORS) -> list[str]:
    """The speed and keyphasor channels of ``rotors`` (API names) among ``available``: what a
    reader decodes for the keyphasor of those rotors."""
    return [n for r in rotors for n in keyphasor_inputs(available, ROTORS[r])]


def keyphasor_of(record: Any, rotor: str) -> RotorKeyphasor:
    """The rotor's keyphasor (:func:`~sim_core.signatures.runup.rotor_keyphasor`); 422 at
    ``rotor`` when it has none."""
    try:
        return rotor_keyphasor(record, ROTORS[rotor])
    except ValueError as exc:
        raise validation_error([(("query", "rotor"), str(exc).removeprefix("rotor: "), "value_error")]) from None


def _source(keyphasor: RotorKeyphasor) -> dict[str, str]:
    return {"source": keyphasor.source, "phase_reference": keyphasor.phase_reference}


def _marks(record: Any, start: float, end: float, max_points: int, orbit: tuple | None = None) -> dict[str, Any]:
    """Keyphasor events of both rotors inside [start, end] [s] (None for a rotor without
    one), at most ``max_points`` each; with ``orbit`` = (t, x, y) the orbit at each event."""
    out: dict[str, Any] = {}
    for rotor in _MARKS_ROTORS:
        try:
            keyphasor = rotor_keyphasor(record, ROTORS[rotor])
        except ValueError:
            out[rotor] = None
            continue
        events = keyphasor.events[(keyphasor.events >= start) & (keyphasor.events <= end)]
        marks = {**_source(keyphasor), "times_s": events[:max_points], "truncated": bool(events.size > max_points)}
        if orbit is not None:
            t, x, y = orbit
            marks.update(x=np.interp(marks["times_s"], t, x), y=np.interp(marks["times_s"], t, y))
        out[rotor] = marks
    return out


def bode_answer(owner_id: str, record: Any, channel: str, rotor: str, order: float, revolutions: int | None,
                max_points: int, plot: str) -> dict[str, Any]:
    """Vectors of one order of one channel against the rotor's keyphasor, per window of
    revolutions (:func:`~sim_core.signatures.runup.bode_data`; the same payload for Bode and
    polar); 422 at the query field a refusal names."""
    try:
        data = bode_data(record, channel, ROTORS[rotor], order, revolutions, max_points)
    except ValueError as exc:
        field, _, message = str(exc).partition(": ")
        raise validation_error([(("query", field), message, "value_error")]) from None
    return jsonable({"id": owner_id, "plot": plot, **data, "rotor": rotor})


def _window_s(window_s: float | None, record: Any, keyphasor: RotorKeyphasor) -> float:
    if window_s is not None:
        return window_s
    mean_speed = float(keyphasor.mean_speed(record.t[:1], record.t[-1:])[0])
    return min(CASCADE_REVOLUTIONS * 2.0 * math.pi / mean_speed, float(record.t[-1] - record.t[0]))


def cascade_answer(owner_id: str, record: Any, rotor: str, axis: str, window_s: float | None, window: str,
                   max_frequency_hz: float | None, max_windows: int, max_points: int, channel: str | None = None,
                   station: str | None = None) -> dict[str, Any]:
    """Spectra of successive windows against the rotor's speed: of ``channel`` (cascade) or
    of the ``station``'s x + i y (full cascade)."""
    keyphasor = keyphasor_of(record, rotor)
    seconds = _window_s(window_s, record, keyphasor)
    try:
        if station is None:
            result = cascade(record.t, record.channels[channel], record.sample_rate, keyphasor, seconds, axis,
                             max_frequency_hz, max_windows, window)
        else:
            result = full_cascade(record.t, record.channels[f"{station}.x"], record.channels[f"{station}.y"],
                                  record.sample_rate, keyphasor, seconds, axis, max_frequency_hz, max_windows, window)
    except ValueError as exc:
        field, _, message = str(exc).partition(": ")
        raise validation_error([(("query", field if field in ("window_s", "axis") else "rotor"), message,
                                 "value_error")]) from None
    rows = [peak_hold(result.bins, row, max_points) for row in result.amplitude]
    bins, shrunk = rows[0][0], rows[0][2]
    unit = "m" if station is not None else channel_unit(channel)
    answer = {"id": owner_id, "channel": channel, "station": station, "rotor": rotor, "axis": axis,
              "unit": unit, "window": window, "window_s": result.window_s,
              "n_samples_per_window": result.n_samples, "n_windows": int(result.time.size), "downsampled": shrunk,
              "time_s": result.time, "speed_rad_s": result.speed, "speed_rpm": rad_s_to_rpm(result.speed),
              "frequency_hz": bins if axis == "hz" else None, "order": bins if axis == "order" else None,
              "amplitude": [row[1] for row in rows], "keyphasor": _source(keyphasor),
              "units": {**SPEED_UNITS, "frequency_hz": "Hz", "order": "-",
                        "amplitude": "m whirl radius" if station is not None else f"{unit} peak"}}
    if station is not None:
        answer.update(forward_share=result.forward_share, backward_share=result.backward_share)
        answer["units"].update(forward_share="-", backward_share="-")
    return jsonable(answer)


def centerline_answer(owner_id: str, record: Any, station: str, rotor: str, revolutions: int | None,
                      max_points: int, gravity: bool | None, note: str | None) -> dict[str, Any]:
    """Mean x and y of a station per group of whole revolutions against the rotor's speed."""
    keyphasor = keyphasor_of(record, rotor)
    if revolutions is None:
        revolutions = max(1, math.ceil((keyphasor.events.size - 1) / max_points))
    try:
        line = shaft_centerline(record.t, record.channels[f"{station}.x"], record.channels[f"{station}.y"],
                                keyphasor, revolutions)
    except ValueError as exc:
        raise validation_error([(("query", "revolutions"), str(exc).removeprefix("revolutions: "),
                                 "value_error")]) from None
    if line.time.size > max_points:
        raise validation_error([(("query", "revolutions"), f"{revolutions} revolutions per point give "
                                 f"{line.time.size} points; at most {max_points} (max_points)", "value_error")])
    return jsonable({"id": owner_id, "station": station, "rotor": rotor, "revolutions_per_point": revolutions,
                     "n_points": int(line.time.size), "time_s": line.time, "speed_rad_s": line.speed,
                     "speed_rpm": rad_s_to_rpm(line.speed), "x_m": line.x, "y_m": line.y, "x_um": 1e6 * line.x,
                     "y_um": 1e6 * line.y, "x_mils": line.x / M_PER_MIL, "y_mils": line.y / M_PER_MIL,
                     "gravity": gravity, "note": note, "keyphasor": _source(keyphasor),
                     "units": {**SPEED_UNITS, "x_m": "m", "y_m": "m", "x_um": "um", "y_um": "um", "x_mils": "mils",
                               "y_mils": "mils"}})
