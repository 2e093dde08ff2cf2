"""Looseness indicators: harmonic ratios to 1X, mean offset, crest factor and kurtosis."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..json_safe import JsonRecord, finite_or_none
from ..result import SimulationResult
from .channels import LOOSENESS_CHANNELS
from .spectrum import Spectrum, _as_signal, amplitude_spectrum

#: harmonic orders of the looseness ratios (amplitude at order * omega_ref over 1X)
LOOSENESS_ORDERS = (0.5, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0)
#: stations referred to the HP speed by :func:`reference_omega`; all others to the LP speed
HP_SIDE_STATIONS = frozenset({"HP_compressor_disc", "HP_turbine_disc", "bearing3_ring",
                              "bearing3_pedestal", "inner_casing"})


@dataclass(frozen=True, eq=False)
class LoosenessIndicators(JsonRecord):
    omega_ref: float                    # [rad/s] |reference speed|
    amplitude_1X: float | None          # [signal unit] line at omega_ref
    ratios: dict[str, float | None]     # '0.5X', '1.5X', '2X', ... '7X': amplitude / 1X amplitude
    mean_offset: float                  # [signal unit] mean of the signal
    rms: float                          # [signal unit] of the mean-removed signal
    crest_factor: float | None          # [-] max |s - mean| / rms
    kurtosis: float | None              # [-] Pearson (normal = 3) of the mean-removed signal


def order_name(order: float) -> str:
    """``0.5 -> '0.5X'``, ``2.0 -> '2X'``."""
    return f"{order:g}X"


def reference_omega(station: str, omega_L: float, omega_H: float) -> float:
    """|speed| a station's harmonics are referred to: HP for HP_SIDE_STATIONS, else LP."""
    return abs(omega_H if station in HP_SIDE_STATIONS else omega_L)


def _crest_and_kurtosis(centred: np.ndarray) -> list[tuple[float, float | None, float | None]]:
    """(RMS, crest factor, Pearson kurtosis m4 / m2^2) of each row of mean-removed signals;
    crest and kurtosis are None for a zero row."""
    squares = centred * centred
    m2 = squares.mean(axis=1)
    m4 = np.einsum("ij,ij->i", squares, squares) / centred.shape[1]
    peak = np.abs(centred).max(axis=1)
    return [(math.sqrt(v), float(p) / math.sqrt(v) if v > 0 else None, finite_or_none(q / v ** 2) if v > 0 else None)
            for v, p, q in zip(m2, peak, m4)]


def _harmonic_ratios(spectrum: Spectrum, omega_ref: float) -> tuple[float | None, dict[str, float | None]]:
    """1X amplitude at ``omega_ref`` and the LOOSENESS_ORDERS amplitudes over it."""
    fundamental = spectrum.line(omega_ref)
    base = fundamental[1] if fundamental else None
    ratios: dict[str, float | None] = {}
    for order in LOOSENESS_ORDERS:
        line = spectrum.line(order * omega_ref)
        ratios[order_name(order)] = line[1] / base if line and base else None
    return base, ratios


def channel_looseness(signal: Any, sample_rate: float, omega_ref: float,
                      spectrum: Spectrum | None = None) -> LoosenessIndicators:
    """Looseness indicators of one signal; ``spectrum`` may pass its amplitude spectrum."""
    x = _as_signal(signal)
    spectrum = spectrum if spectrum is not None else amplitude_spectrum(x, sample_rate)
    omega_ref = abs(float(omega_ref))
    base, ratios = _harmonic_ratios(spectrum, omega_ref)
    mean = float(x.mean())
    rms, crest, kurt = _crest_and_kurtosis((x - mean)[None, :])[0]
    return LoosenessIndicators(omega_ref=omega_ref, amplitude_1X=base, ratios=ratios, mean_offset=mean,
                               rms=rms, crest_factor=crest, kurtosis=kurt)


def _steady_slice(t: np.ndarray, steady_window: tuple[float, float] | None) -> slice:
    if steady_window is None:
        return slice(None)
    start, stop = steady_window
    i0, i1 = int(np.searchsorted(t, start, "left")), int(np.searchsorted(t, stop, "right"))
    if i1 - i0 < 8:
        raise ValueError(f"steady_window {steady_window} holds fewer than 8 samples")
    return slice(i0, i1)


def looseness_indicators(result: SimulationResult, channels: Sequence[str] = LOOSENESS_CHANNELS,
                         steady_window: tuple[float, float] | None = None) -> dict[str, LoosenessIndicators]:
    """:func:`channel_looseness` of each channel, referred to :func:`reference_omega` of its station."""
    window = _steady_slice(result.t, steady_window)
    return {name: channel_looseness(result.channels[name][window], result.sample_rate,
                                    reference_omega(name.rsplit(".", 1)[0], result.omega_L, result.omega_H))
            for name in channels}
