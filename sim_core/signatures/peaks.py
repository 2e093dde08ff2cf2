"""Spectral peaks labelled with the speed combination or named line they sit on.

A peak is named after a line only when it stands out of the local noise floor (the running
median of the spectrum over NOISE_FLOOR_BINS bins) by LABEL_MARGIN_DB, plus
LABEL_MARGIN_PER_ORDER_DB for each order of a speed combination beyond 2: combinations up to
order 8 lie a few Hz apart, so a bump in a broadband stretch nearly always sits within the
tolerance of one of them.  Every other peak is named by its frequency (``"1.02 Hz"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import scipy  # its submodules load on first use (see the package docstring)

from ..json_safe import JsonRecord, finite_or_none
from .spectrum import TOLERANCE_BINS, TOLERANCE_RELATIVE, Spectrum, _interpolate, label_tolerance

#: a spectral peak must reach this share of the largest peak (-60 dB) ...
PEAK_RELATIVE_THRESHOLD = 1e-3
#: ... and this multiple of the noise floor (median amplitude of the non-DC bins, +20 dB) ...
PEAK_NOISE_FACTOR = 10.0
#: ... and a prominence of this share of its height (>= 6 dB above its higher base)
PEAK_MIN_PROMINENCE = 0.5
#: at most this many peaks are returned, largest first
MAX_PEAKS = 64
#: rank of a named (bearing) line among combinations ranked by total order |m| + |n|:
#: 1X, 2X, sum and difference lines win over it, third and higher orders lose to it
NAMED_LINE_ORDER = 2.5
#: the noise floor under a peak is the running median of the amplitude over this many bins
#: (wide enough that a line and its window's main lobe do not raise it)
NOISE_FLOOR_BINS = 65
#: a peak takes a line's name only this far [dB] above the noise floor ...
LABEL_MARGIN_DB = 15.0
#: ... plus this much [dB] per order |m| + |n| beyond 2 of a speed combination (a named
#: bearing line counts as NAMED_LINE_ORDER)
LABEL_MARGIN_PER_ORDER_DB = 6.0


def _canonical(m: int, n: int) -> tuple[int, int]:
    return (-m, -n) if n < 0 or (n == 0 and m < 0) else (m, n)


def line_name(m: int, n: int) -> str:
    """Name of the line ``|m omega_L + n omega_H|`` (see the module conventions)."""
    m, n = _canonical(m, n)
    if n == 0:
        return f"{m}X_L"
    if m == 0:
        return f"{n}X_H"
    lp = "X_L" if abs(m) == 1 else f"{abs(m)}X_L"
    hp = "X_H" if n == 1 else f"{n}X_H"
    return f"{lp}+{hp}" if m > 0 else f"{hp}-{lp}"


@dataclass(frozen=True)
class _Combinations:
    omega: np.ndarray   # [rad/s] folded line frequencies
    order: np.ndarray   # |m| + |n|
    m: np.ndarray
    n: np.ndarray


def _combinations(omega_L: float, omega_H: float, max_order: int) -> _Combinations:
    """Distinct canonical (m, n), |m|, |n| <= max_order, with a non-zero line frequency."""
    m, n = np.meshgrid(np.arange(-max_order, max_order + 1), np.arange(0, max_order + 1), indexing="ij")
    m, n = m.ravel(), n.ravel()
    keep = (n > 0) | (m > 0)
    if omega_L == 0.0:
        keep &= m == 0
    if omega_H == 0.0:
        keep &= n == 0
    omega = np.abs(m * omega_L + n * omega_H)
    keep &= omega > 1e-9 * (abs(omega_L) + abs(omega_H))
    m, n, omega = m[keep], n[keep], omega[keep]
    return _Combinations(omega=omega, order=np.abs(m) + np.abs(n), m=m, n=n)


def _label(omega: float, tolerance: float, combinations: _Combinations,
           extra_lines: Mapping[str, float]) -> tuple[str, int | None, int | None, float | None]:
    """(label, m, n, line omega) of the best line within ``tolerance``; ranked by total order
    (named lines at NAMED_LINE_ORDER), then by distance."""
    best: tuple[float, float, str, int | None, int | None, float | None] | None = None
    deviation = np.abs(combinations.omega - omega)
    for i in np.flatnonzero(deviation <= tolerance):
        candidate = (float(combinations.order[i]), float(deviation[i]),
                     line_name(int(combinations.m[i]), int(combinations.n[i])),
                     int(combinations.m[i]), int(combinations.n[i]), float(combinations.omega[i]))
        if best is None or candidate[:2] < best[:2]:
            best = candidate
    for name, line_omega in extra_lines.items():
        distance = abs(abs(line_omega) - omega)
        if distance <= tolerance and (best is None or (NAMED_LINE_ORDER, distance) < best[:2]):
            best = (NAMED_LINE_ORDER, distance, name, None, None, abs(float(line_omega)))
    if best is None:
        return "unlabelled", None, None, None
    return best[2], best[3], best[4], best[5]


@dataclass(frozen=True, eq=False)
class Peak(JsonRecord):
    omega: float              # [rad/s] interpolated
    frequency_hz: float       # [Hz]
    amplitude: float          # [signal unit] interpolated
    label: str                # line name, extra-line name, or the frequency ("1.02 Hz")
    m: int | None             # combination orders (None for named lines and frequency names)
    n: int | None
    line_omega: float | None  # [rad/s] frequency of the matched line; None for a frequency name
    deviation: float | None   # [rad/s] peak minus line frequency
    tolerance: float          # [rad/s] matching half-width used for this peak
    floor_margin_db: float | None  # [dB] above the noise floor at the peak (None: zero floor)


@dataclass(frozen=True, eq=False)
class PeakTable(JsonRecord):
    """Labelled peaks, largest first, with the rules that produced them."""

    peaks: tuple[Peak, ...]
    omega_L: float
    omega_H: float
    extra_lines: dict[str, float]
    max_order: int
    tolerance_bins: float
    tolerance_relative: float
    relative_threshold: float
    noise_factor: float
    noise_floor: float           # [signal unit] median non-DC amplitude
    noise_floor_bins: int        # running-median width of the floor under each peak
    label_margin_db: float       # [dB] LABEL_MARGIN_DB used
    label_margin_per_order_db: float  # [dB] LABEL_MARGIN_PER_ORDER_DB used
    amplitude_threshold: float   # [signal unit] max(relative * largest, factor * noise floor)

    def by_label(self, label: str) -> Peak | None:
        """The largest peak with this label, or None."""
        return next((p for p in self.peaks if p.label == label), None)


def noise_floor_of(spectrum: Spectrum) -> np.ndarray:
    """Noise floor [signal unit] under each bin: the running median of the amplitude over
    NOISE_FLOOR_BINS bins (reflected at the ends)."""
    return scipy.ndimage.median_filter(spectrum.amplitude, size=NOISE_FLOOR_BINS, mode="reflect")


def label_margin_db(order: float) -> float:
    """Margin [dB] above the noise floor a peak needs to take the name of a line of total
    order ``order``: LABEL_MARGIN_DB, plus LABEL_MARGIN_PER_ORDER_DB per order beyond 2."""
    return LABEL_MARGIN_DB + LABEL_MARGIN_PER_ORDER_DB * max(order - 2.0, 0.0)


def frequency_label(frequency_hz: float) -> str:
    """Name of a peak that matches no line clearly: its frequency, ``"1.02 Hz"``."""
    return f"{frequency_hz:.2f} Hz"


def find_peaks_labelled(spectrum: Spectrum, omega_L: float, omega_H: float,
                        extra_lines: Mapping[str, float] | None = None, max_order: int = 8,
                        tolerance_bins: float = TOLERANCE_BINS,
                        tolerance_relative: float = TOLERANCE_RELATIVE,
                        relative_threshold: float = PEAK_RELATIVE_THRESHOLD,
                        noise_factor: float = PEAK_NOISE_FACTOR, max_peaks: int = MAX_PEAKS) -> PeakTable:
    """Peaks of ``spectrum``, each labelled with the nearest speed combination or named line.

    A peak is a local maximum (DC excluded) at or above ``max(relative_threshold * largest
    peak, noise_factor * median amplitude)`` whose prominence is at least PEAK_MIN_PROMINENCE
    of its height.  Its frequency and amplitude are interpolated (:func:`amplitude_spectrum`).
    It matches a line ``|m omega_L + n omega_H|`` (``|m|, |n| <= max_order``) or an
    ``extra_lines`` entry (name -> rad/s, e.g. ``"bearing1.VC"``) lying within
    ``max(tolerance_bins * bin width, tolerance_relative * omega)``; among matches the lowest
    total order ``|m| + |n|`` wins (named lines rank NAMED_LINE_ORDER), then the nearest.
    The match names the peak only if the peak clears :func:`noise_floor` by
    :func:`label_margin_db` of the match's order; otherwise, and without a match, the peak is
    named by its frequency (:func:`frequency_label`) with ``m``, ``n``, ``line_omega`` None.
    """
    extra = {str(k): abs(float(v)) for k, v in (extra_lines or {}).items()}
    amplitude = spectrum.amplitude
    noise_floor = float(np.median(amplitude[1:]))
    candidates, _ = scipy.signal.find_peaks(amplitude)
    candidates = candidates[candidates > 0]
    table = dict(omega_L=float(omega_L), omega_H=float(omega_H), extra_lines=extra, max_order=int(max_order),
                 tolerance_bins=float(tolerance_bins), tolerance_relative=float(tolerance_relative),
                 relative_threshold=float(relative_threshold), noise_factor=float(noise_factor),
                 noise_floor=noise_floor, noise_floor_bins=NOISE_FLOOR_BINS, label_margin_db=LABEL_MARGIN_DB,
                 label_margin_per_order_db=LABEL_MARGIN_PER_ORDER_DB)
    if candidates.size == 0:
        return PeakTable(peaks=(), amplitude_threshold=0.0, **table)
    threshold = max(relative_threshold * float(amplitude[candidates].max()), noise_factor * noise_floor)
    candidates = candidates[amplitude[candidates] >= threshold]
    if candidates.size:
        prominence = scipy.signal.peak_prominences(amplitude, candidates)[0]
        candidates = candidates[prominence >= PEAK_MIN_PROMINENCE * amplitude[candidates]]
    candidates = candidates[np.argsort(-amplitude[candidates], kind="stable")][:max_peaks]
    combinations = _combinations(float(omega_L), float(omega_H), int(max_order))
    d_omega = spectrum.bin_width_omega
    floor = noise_floor_of(spectrum)
    peaks = []
    for k in candidates:
        delta, value = _interpolate(amplitude, int(k), spectrum.window)
        omega = (k + delta) * d_omega
        frequency_hz = float(omega / (2.0 * math.pi))
        tolerance = label_tolerance(omega, d_omega, tolerance_bins, tolerance_relative)
        label, m, n, line_omega = _label(omega, tolerance, combinations, extra)
        margin = 20.0 * math.log10(value / floor[k]) if floor[k] > 0.0 else math.inf
        if line_omega is not None:
            order = NAMED_LINE_ORDER if m is None else abs(m) + abs(n)
            if margin < label_margin_db(order):
                line_omega = m = n = None
        if line_omega is None:
            label = frequency_label(frequency_hz)
        peaks.append(Peak(omega=float(omega), frequency_hz=frequency_hz, amplitude=value,
                          label=label, m=m, n=n, line_omega=line_omega,
                          deviation=None if line_omega is None else float(omega - line_omega),
                          tolerance=tolerance, floor_margin_db=finite_or_none(margin)))
    return PeakTable(peaks=tuple(peaks), amplitude_threshold=threshold, **table)


def bearing_lines(info: Mapping[str, Any]) -> dict[str, float]:
    """Named lines [rad/s] from ``info["bearing_frequencies"]``: ``"bearing1.cage"``, ``"bearing1.VC"``."""
    lines: dict[str, float] = {}
    for bearing, frequencies in (info.get("bearing_frequencies") or {}).items():
        for key, suffix in (("cage", "cage"), ("varying_compliance", "VC")):
            value = finite_or_none(frequencies.get(key)) if isinstance(frequencies, Mapping) else None
            if value:
                lines[f"{bearing}.{suffix}"] = abs(value)
    return lines
