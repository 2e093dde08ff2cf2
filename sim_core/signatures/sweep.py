"""Aggregates over the points of a sweep: waterfall, impact curve and grid, max displacement."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..json_safe import JsonRecord
from ..result import SimulationResult
from .channels import ROTORS, STATIONS
from .rub import blade_count, rotor_speed, rub_indicators
from .spectrum import amplitude_spectrum

def _check_length(items: Sequence[Any], axis_values: Any) -> np.ndarray:
    axis = np.asarray(axis_values, dtype=float)
    if axis.ndim != 1 or axis.size != len(items):
        raise ValueError(f"results ({len(items)}) and axis values ({axis.size}) must match")
    return axis


@dataclass(frozen=True, eq=False)
class Waterfall(JsonRecord):
    channel: str
    axis_values: np.ndarray    # one per result
    frequency_hz: np.ndarray   # common grid [Hz]
    omega: np.ndarray          # [rad/s]
    amplitude: np.ndarray      # [signal unit] shape (len(axis_values), len(frequency_hz))
    window: str


def waterfall(results: Sequence[SimulationResult], axis_values: Any, channel: str, max_frequency_hz: float,
              window: str = "hann") -> Waterfall:
    """Amplitude spectra of ``channel`` stacked along the sweep axis on a common grid.

    The grid spacing is the coarsest bin width among the results and ends at the lower of
    ``max_frequency_hz`` and the lowest Nyquist frequency; a finer spectrum is peak-held onto
    it (max over the bins within half a grid step), equal grids are used as they are.
    """
    axis = _check_length(results, axis_values)
    spectra = [amplitude_spectrum(r.channels[channel], r.sample_rate, window) for r in results]
    step = max(s.sample_rate / s.n_samples for s in spectra)
    top = min([max_frequency_hz] + [s.frequency_hz[-1] for s in spectra])
    grid = np.arange(int(math.floor(top / step + 1e-9)) + 1) * step
    rows = []
    for s in spectra:
        if math.isclose(s.sample_rate / s.n_samples, step, rel_tol=1e-9):
            rows.append(s.amplitude[: grid.size])
            continue
        starts = np.searchsorted(s.frequency_hz, grid - step / 2, "left")
        stop = int(np.searchsorted(s.frequency_hz, grid[-1] + step / 2, "left"))
        rows.append(np.maximum.reduceat(s.amplitude[:stop], np.minimum(starts, stop - 1)))
    return Waterfall(channel=channel, axis_values=axis, frequency_hz=grid, omega=2.0 * math.pi * grid,
                     amplitude=np.vstack(rows), window=window)


def _rub_summary(item: SimulationResult | Mapping[str, Any], rotor: str) -> tuple[float, float, str, float]:
    """(peak force, contact fraction, class, RMS force) from a result or its fingerprint."""
    if isinstance(item, Mapping):
        r = f"rub_{rotor}"
        return (float(item[f"{r}.peak_force"]), float(item[f"{r}.contact_fraction"]), str(item[f"{r}.class"]),
                float(item[f"{r}.rms_force"]))
    rub = rub_indicators(item.channels[f"rub_{rotor}.force"], item.channels[f"rub_{rotor}.contacts"],
                         item.sample_rate, rotor_speed(item, rotor), blade_count(item.scenario, rotor))
    return rub.peak_force, rub.contact_fraction, rub.rub_class, rub.rms_force


@dataclass(frozen=True, eq=False)
class ImpactCurve(JsonRecord):
    axis_values: np.ndarray
    peak_force: dict[str, np.ndarray]         # rotor 'L'/'H' -> [N] per point
    contact_fraction: dict[str, np.ndarray]   # rotor -> [-] per point
    rub_class: dict[str, tuple[str, ...]]     # rotor -> class per point
    rms_force: dict[str, np.ndarray]          # rotor -> [N] per point (robust, unlike the peak)


def impact_vs_axis(results: Sequence[SimulationResult | Mapping[str, Any]], axis_values: Any) -> ImpactCurve:
    """RMS and peak rub force, contact fraction and rub class per rotor along a 1-D sweep
    (results or their fingerprints)."""
    axis = _check_length(results, axis_values)
    summaries = {rotor: [_rub_summary(item, rotor) for item in results] for rotor in ROTORS}
    return ImpactCurve(axis_values=axis,
                       peak_force={r: np.array([s[0] for s in v]) for r, v in summaries.items()},
                       contact_fraction={r: np.array([s[1] for s in v]) for r, v in summaries.items()},
                       rub_class={r: tuple(s[2] for s in v) for r, v in summaries.items()},
                       rms_force={r: np.array([s[3] for s in v]) for r, v in summaries.items()})


@dataclass(frozen=True, eq=False)
class ImpactMap(JsonRecord):
    axis1_values: np.ndarray
    axis2_values: np.ndarray
    peak_force: dict[str, np.ndarray]        # rotor -> [N], shape (len(axis1), len(axis2)); NaN if not given
    contact_fraction: dict[str, np.ndarray]  # rotor -> [-], same shape
    rub_class: dict[str, tuple[tuple[str | None, ...], ...]]  # rotor -> classes, same shape; None if not given
    rms_force: dict[str, np.ndarray]         # rotor -> [N], same shape; NaN if not given


def impact_map(results: Sequence[Any], axis1_values: Any, axis2_values: Any,
               indices: Sequence[int] | None = None) -> ImpactMap:
    """:func:`impact_vs_axis` over a 2-D sweep, as (len(axis1), len(axis2)) grids.

    ``results`` is nested (``results[i][j]`` at ``axis1[i], axis2[j]``) or flat in that
    row-major order; items are results or fingerprints.  For a sweep still running, ``indices``
    gives the row-major point index of each flat item: cells without an item are NaN (force,
    fraction) and None (class).
    """
    axis1, axis2 = np.asarray(axis1_values, dtype=float), np.asarray(axis2_values, dtype=float)
    flat = [item for row in results for item in row] if results and isinstance(results[0], (list, tuple)) \
        else list(results)
    shape = (axis1.size, axis2.size)
    size = shape[0] * shape[1]
    if indices is None:
        if len(flat) != size:
            raise ValueError(f"{len(flat)} results for a {shape[0]} x {shape[1]} sweep")
        indices = range(size)
    elif len(indices) != len(flat) or not all(0 <= i < size for i in indices):
        raise ValueError(f"indices must give one point of the {shape[0]} x {shape[1]} sweep per result")
    peak, fraction, classes, rms = {}, {}, {}, {}
    for rotor in ROTORS:
        forces, fractions, names, rms_forces = np.full(size, np.nan), np.full(size, np.nan), [None] * size, \
            np.full(size, np.nan)
        for index, item in zip(indices, flat):
            forces[index], fractions[index], names[index], rms_forces[index] = _rub_summary(item, rotor)
        peak[rotor], fraction[rotor], rms[rotor] = forces.reshape(shape), fractions.reshape(shape), \
            rms_forces.reshape(shape)
        classes[rotor] = tuple(tuple(names[i * shape[1]:(i + 1) * shape[1]]) for i in range(shape[0]))
    return ImpactMap(axis1_values=axis1, axis2_values=axis2, peak_force=peak, contact_fraction=fraction,
                     rub_class=classes, rms_force=rms)


@dataclass(frozen=True, eq=False)
class MaxDisplacement(JsonRecord):
    axis_values: np.ndarray
    direction: str                     # 'x' or 'y'
    values: dict[str, np.ndarray]      # station -> [m] max |displacement| per point


def max_displacement(results: Sequence[SimulationResult | Mapping[str, Any]], axis_values: Any,
                     stations: Sequence[str] = STATIONS, direction: str = "x") -> MaxDisplacement:
    """Max |x| (or |y|) of each station per sweep point (results or fingerprints)."""
    axis = _check_length(results, axis_values)
    if direction not in ("x", "y"):
        raise ValueError("direction must be 'x' or 'y'")

    def peak(item: SimulationResult | Mapping[str, Any], station: str) -> float:
        name = f"{station}.{direction}"
        if isinstance(item, Mapping):
            return float(item[f"{name}.max_abs"])
        return float(np.abs(item.channels[name]).max())

    return MaxDisplacement(axis_values=axis, direction=direction,
                           values={s: np.array([peak(item, s) for item in results]) for s in stations})
