"""Amplitude spectra of one channel and full (two-sided) spectra of an orbit, with the line
look-up and the interpolation that undoes the window's scalloping."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy  # its submodules load on first use (see the package docstring)

from ..json_safe import JsonRecord

#: windows accepted by :func:`amplitude_spectrum` and :func:`full_spectrum` (periodic, DFT-even)
WINDOWS = ("hann", "flattop")

#: line-label tolerance: ``max(TOLERANCE_BINS * bin width, TOLERANCE_RELATIVE * omega)``
TOLERANCE_BINS = 2.0
TOLERANCE_RELATIVE = 0.005


@lru_cache(maxsize=32)
def _window(name: str, n: int) -> tuple[np.ndarray, float]:
    """Read-only periodic window and its sum (the coherent gain times n)."""
    if name not in WINDOWS:
        raise ValueError(f"window must be one of {WINDOWS}, not {name!r}")
    w = scipy.signal.get_window(name, n)
    w.setflags(write=False)
    return w, float(w.sum())


def _as_signal(signal: Any, name: str = "signal") -> np.ndarray:
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1 or x.size < 8:
        raise ValueError(f"{name} must be 1-D with at least 8 samples")
    return x


def _interpolate(amplitude: np.ndarray, k: int, window: str) -> tuple[float, float]:
    """Fractional bin offset and amplitude of the line whose largest bin is ``k``.

    Hann: the exact two-bin ratio of the Hann kernel (Grandke), ``delta = (2a - 1)/(1 + a)``
    with ``a`` the larger neighbour over the peak, amplitude ``peak / W(delta)`` - exact for an
    isolated sine.  Flattop: parabolic offset, the peak bin as amplitude (scalloping < 0.12 %).
    """
    peak = float(amplitude[k])
    if k <= 0 or k >= amplitude.size - 1 or peak <= 0.0:
        return 0.0, peak
    left, right = float(amplitude[k - 1]), float(amplitude[k + 1])
    if window == "hann":
        side = 1.0 if right >= left else -1.0
        ratio = max(left, right) / peak
        delta = min(max((2.0 * ratio - 1.0) / (1.0 + ratio), 0.0), 0.5)
        if delta == 0.0:
            return 0.0, peak
        return side * delta, peak * math.pi * delta * (1.0 - delta ** 2) / math.sin(math.pi * delta)
    curvature = left - 2.0 * peak + right
    offset = 0.5 * (left - right) / curvature if curvature < 0.0 else 0.0
    return min(max(offset, -0.5), 0.5), peak


def label_tolerance(omega: float, bin_width_omega: float, tolerance_bins: float = TOLERANCE_BINS,
                    tolerance_relative: float = TOLERANCE_RELATIVE) -> float:
    """Half-width [rad/s] within which a peak at ``omega`` matches a line."""
    return max(tolerance_bins * bin_width_omega, tolerance_relative * abs(omega))


def _line(amplitude: np.ndarray, omega_bin0: float, d_omega: float, omega: float, window: str,
          dc_index: int) -> tuple[float, float] | None:
    """(omega, amplitude) of the largest bin within the label tolerance of ``omega``.

    Interpolated when that bin is a local maximum, else the raw bin (no line there).
    """
    position = (omega - omega_bin0) / d_omega
    if position < 0.0 or position > amplitude.size - 1:
        return None
    half = label_tolerance(omega, d_omega) / d_omega
    lo = max(int(math.ceil(position - half)), 0)
    hi = min(int(math.floor(position + half)), amplitude.size - 1)
    segment = amplitude[lo:hi + 1].copy()
    if lo <= dc_index <= hi:
        segment[dc_index - lo] = -np.inf
    if not np.isfinite(segment).any():
        return None
    k = lo + int(np.argmax(segment))
    local_max = 0 < k < amplitude.size - 1 and amplitude[k] >= amplitude[k - 1] and amplitude[k] >= amplitude[k + 1]
    delta, value = _interpolate(amplitude, k, window) if local_max else (0.0, float(amplitude[k]))
    return omega_bin0 + (k + delta) * d_omega, value


@dataclass(frozen=True, eq=False)
class Spectrum(JsonRecord):
    """Single-sided amplitude spectrum of a real, mean-removed signal."""

    frequency_hz: np.ndarray   # [Hz]
    omega: np.ndarray          # [rad/s]
    amplitude: np.ndarray      # [signal unit] peak amplitude, coherent gain corrected
    mean: float                # [signal unit] removed before the transform
    sample_rate: float         # [Hz]
    n_samples: int
    window: str

    @property
    def bin_width_omega(self) -> float:
        return 2.0 * math.pi * self.sample_rate / self.n_samples

    def line(self, omega: float) -> tuple[float, float] | None:
        """(omega, amplitude) of the line near ``|omega|`` (within :func:`label_tolerance`).

        None for ``omega = 0`` or beyond Nyquist.
        """
        omega = abs(omega)
        if omega == 0.0:
            return None
        return _line(self.amplitude, 0.0, self.bin_width_omega, omega, self.window, dc_index=0)

    def dominant(self) -> tuple[float, float]:
        """(omega, amplitude) of the largest non-DC line, interpolated."""
        k = 1 + int(np.argmax(self.amplitude[1:]))
        delta, value = _interpolate(self.amplitude, k, self.window)
        return (k + delta) * self.bin_width_omega, value


def amplitude_spectrum(signal: Any, sample_rate: float, window: str = "hann") -> Spectrum:
    """Single-sided amplitude spectrum, corrected by the window's coherent gain.

    The mean is removed first and reported as ``mean``.  A sine on a bin centre reads its
    amplitude exactly at that bin with either window; off-bin, the flattop bin reads it within
    0.12 %, and for Hann :meth:`Spectrum.line`, :meth:`Spectrum.dominant` and
    :func:`find_peaks_labelled` undo the scalloping (exact for an isolated sine, < 1 % with
    neighbours a few bins away).
    """
    x = _as_signal(signal)
    n = x.size
    w, w_sum = _window(window, n)
    mean = float(x.mean())
    amplitude = np.abs(scipy.fft.rfft((x - mean) * w)) * (2.0 / w_sum)
    amplitude[0] *= 0.5
    if n % 2 == 0:
        amplitude[-1] *= 0.5
    frequency = np.arange(amplitude.size) * (sample_rate / n)
    return Spectrum(frequency_hz=frequency, omega=2.0 * math.pi * frequency, amplitude=amplitude,
                    mean=mean, sample_rate=float(sample_rate), n_samples=n, window=window)


@dataclass(frozen=True, eq=False)
class FullSpectrum(JsonRecord):
    """Two-sided amplitude spectrum of ``x + i y``: positive = forward whirl, negative = backward.

    A circular forward orbit of radius r reads r at +omega; an ellipse with semi-axes a >= b
    reads (a + b)/2 on one side and (a - b)/2 on the other.
    """

    frequency_hz: np.ndarray   # [Hz] from -fs/2 upwards
    omega: np.ndarray          # [rad/s]
    amplitude: np.ndarray      # [m] whirl radius of each component
    mean_x: float              # [m]
    mean_y: float              # [m]
    forward_share: float | None    # share of the non-DC energy at f > 0 (Nyquist bin excluded)
    backward_share: float | None   # share at f < 0; both None for a constant orbit
    sample_rate: float
    n_samples: int
    window: str

    def line(self, omega: float) -> tuple[float, float] | None:
        """(signed omega, radius) of the component near the signed ``omega``."""
        if omega == 0.0:
            return None
        d_omega = 2.0 * math.pi * self.sample_rate / self.n_samples
        dc_index = self.n_samples // 2
        return _line(self.amplitude, float(self.omega[0]), d_omega, omega, self.window, dc_index)


def full_spectrum(x: Any, y: Any, sample_rate: float, window: str = "hann") -> FullSpectrum:
    """Full (two-sided) spectrum of the mean-removed orbit ``x + i y``, coherent gain corrected."""
    x, y = _as_signal(x, "x"), _as_signal(y, "y")
    if x.size != y.size:
        raise ValueError("x and y must have the same length")
    n = x.size
    w, w_sum = _window(window, n)
    mean_x, mean_y = float(x.mean()), float(y.mean())
    z = ((x - mean_x) + 1j * (y - mean_y)) * w
    amplitude = np.abs(scipy.fft.fftshift(scipy.fft.fft(z))) / w_sum
    frequency = scipy.fft.fftshift(scipy.fft.fftfreq(n, 1.0 / sample_rate))
    power = amplitude ** 2
    forward = float(power[frequency > 0].sum())
    backward = float(power[(frequency < 0) & (frequency > -sample_rate / 2)].sum())
    total = forward + backward
    return FullSpectrum(frequency_hz=frequency, omega=2.0 * math.pi * frequency, amplitude=amplitude,
                        mean_x=mean_x, mean_y=mean_y,
                        forward_share=forward / total if total > 0 else None,
                        backward_share=backward / total if total > 0 else None,
                        sample_rate=float(sample_rate), n_samples=n, window=window)
