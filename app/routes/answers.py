"""The answers a simulation result and a measurement share: channels over time, the amplitude
spectrum with labelled peaks, the full spectrum and the orbit, with the same options.

Each function takes what :func:`sim_core.signatures.fingerprint` reads (``t``, ``channels``,
``sample_rate``, ``omega_L``, ``omega_H``, ``info``): a :class:`~sim_core.result.SimulationResult`
or a :class:`~services.ingest.MeasuredRecord`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import numpy as np
from fastapi import Query

from sim_core.result import channel_unit
from sim_core.signatures import WINDOWS, amplitude_spectrum, bearing_lines, find_peaks_labelled, full_spectrum, jsonable
from sim_core.signatures import orbit as orbit_shape

from ..errors import validation_error
from ..resample import minmax, peak_hold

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


def channels_answer(owner_id: str, record: Any, max_points: int) -> dict[str, Any]:
    """Every channel of ``record`` over time, min/max per bucket beyond ``max_points``."""
    t, values, bucket = minmax(record.t, record.channels, max_points)
    return jsonable({"id": owner_id, "sample_rate": record.sample_rate, "n_samples": int(record.t.size),
                     "downsampled": bucket > 1, "bucket_size": bucket, "t": t,
                     "channels": {n: {"unit": channel_unit(n), "values": v} for n, v in values.items()}})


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
    return jsonable({"id": owner_id, "station": station, "filter": filter, "unit": "m",
                     "n_samples": int(shape.x.size - start), "t_start": float(record.t[start]),
                     "x": shape.x[start:], "y": shape.y[start:], "major": shape.major, "minor": shape.minor,
                     "inclination": shape.inclination, "whirl": shape.whirl, "whirl_vs_rotor": shape.whirl_vs_rotor,
                     "forward_radius": shape.forward_radius, "backward_radius": shape.backward_radius,
                     "omega": shape.omega})
