"""Beat of a signal: low-passed Hilbert envelope, its period and modulation depth."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy  # its submodules load on first use (see the package docstring)

from ..json_safe import JsonRecord
from .spectrum import _as_signal, amplitude_spectrum

#: envelope low-pass cut-off as a share of the carrier (dominant) frequency: beat harmonics
#: below it pass, envelope ripple at the carrier (e.g. from a 2X harmonic) is cut ~30-fold
BEAT_CUTOFF_RATIO = 0.7
#: Butterworth order of the (zero-phase, sosfiltfilt) envelope low-pass
BEAT_FILTER_ORDER = 8
#: samples the zero-phase filter pads each end with (scipy's default for these sections);
#: a shorter record is left unfiltered
BEAT_FILTER_PADDING = 3 * (BEAT_FILTER_ORDER + 1)
#: share of the record ignored at each end (Hilbert and filter end effects)
BEAT_TRIM_FRACTION = 0.05
#: normalised envelope autocorrelation a beat period must reach; no beat (None) below
BEAT_MIN_CORRELATION = 0.5


@dataclass(frozen=True, eq=False)
class BeatAnalysis(JsonRecord):
    """Envelope of a signal and its beat.

    The signal is tapered over BEAT_TRIM_FRACTION of the record at each end (Tukey) before the
    Hilbert transform, which keeps the envelope error of the finite record below ~0.2 % of the
    amplitude in between (Bedrosian); only that middle part is analysed and returned.
    ``period`` is the first maximum of the envelope's autocorrelation after its first zero
    crossing, searched up to half the analysed length (None if there is none or it is below
    BEAT_MIN_CORRELATION); ``depth`` is
    ``(max - min)/(max + min)`` of the envelope.  The low-pass removes beat harmonics above
    ``cutoff_hz``: a two-tone beat of depth <= 0.5 reads within ~1 % while the beat frequency
    is <= 0.2 times the carrier; deeper beats (depth -> 1) need more harmonics and read low.
    """

    envelope: np.ndarray       # [signal unit] low-passed Hilbert envelope of the analysed part
    start_index: int           # sample index of envelope[0] in the signal
    period: float | None       # [s]
    frequency_hz: float | None  # [Hz] 1/period
    depth: float | None        # [-] None for a zero envelope
    envelope_max: float
    envelope_min: float
    cutoff_hz: float           # [Hz] envelope low-pass cut-off (0 = not filtered)


@lru_cache(maxsize=8)
def _taper(n: int) -> np.ndarray:
    """Read-only Tukey window, cosine tapers over BEAT_TRIM_FRACTION of n at each end."""
    w = scipy.signal.windows.tukey(n, 2.0 * BEAT_TRIM_FRACTION)
    w.setflags(write=False)
    return w


def _autocorrelation_period(values: np.ndarray, sample_rate: float) -> float | None:
    e = values - values.mean()
    m = e.size
    if not np.any(e):
        return None
    n_fft = scipy.fft.next_fast_len(2 * m)
    spectrum = scipy.fft.rfft(e, n_fft)
    r = scipy.fft.irfft(spectrum.real ** 2 + spectrum.imag ** 2, n_fft)[: m // 2]
    r = r / (m - np.arange(r.size))
    r = r / r[0]
    below = np.flatnonzero(r < 0.0)
    if below.size == 0:
        return None
    above = below[0] + np.flatnonzero(r[below[0]:] >= 0.0)
    if above.size == 0:
        return None
    start = int(above[0])
    after = start + np.flatnonzero(r[start:] < 0.0)
    stop = int(after[0]) if after.size else r.size
    k = start + int(np.argmax(r[start:stop]))
    if r[k] < BEAT_MIN_CORRELATION:
        return None
    offset = 0.0
    if 0 < k < r.size - 1:
        curvature = r[k - 1] - 2.0 * r[k] + r[k + 1]
        if curvature < 0.0:
            offset = 0.5 * (r[k - 1] - r[k + 1]) / curvature
    return (k + offset) / sample_rate


def butter_lowpass_sos(order: int, cutoff_hz: float, sample_rate: float) -> np.ndarray:
    """Digital Butterworth low-pass of even ``order`` as second-order sections, equal to
    ``scipy.signal.butter(order, cutoff_hz, fs=sample_rate, output='sos')`` (its twin in the
    tests): conjugate pole pairs with two zeros at z = -1 each, ordered by pole radius (closest
    to the unit circle last), the gain in the first.  scipy's general pole-zero pairing costs
    ~0.5-1 ms, a tenth of a fingerprint; this is ~0.1 ms.
    """
    if order < 2 or order % 2:
        raise ValueError(f"order must be even and >= 2, not {order}")
    _, poles, gain = scipy.signal.butter(order, cutoff_hz, fs=sample_rate, output="zpk")
    pairs = sorted((p for p in poles if p.imag > 0.0), key=abs)
    sos = np.array([[1.0, 2.0, 1.0, 1.0, -2.0 * p.real, abs(p) ** 2] for p in pairs])
    sos[0, :3] *= gain
    return sos


def beat(signal: Any, sample_rate: float, cutoff_hz: float | None = None) -> BeatAnalysis:
    """Envelope (Hilbert transform of the mean-removed signal, zero-phase Butterworth
    low-pass), beat period and modulation depth.

    ``cutoff_hz`` defaults to BEAT_CUTOFF_RATIO times the signal's dominant frequency; the
    envelope is not filtered (``cutoff_hz`` 0) when that is not below Nyquist or the record has
    at most BEAT_FILTER_PADDING samples.
    """
    x = _as_signal(signal)
    if cutoff_hz is None:
        omega, _ = amplitude_spectrum(x, sample_rate).dominant()
        cutoff_hz = BEAT_CUTOFF_RATIO * omega / (2.0 * math.pi)
    envelope = np.abs(scipy.signal.hilbert((x - x.mean()) * _taper(x.size)))
    if 0.0 < cutoff_hz < 0.5 * sample_rate and x.size > BEAT_FILTER_PADDING:
        envelope = scipy.signal.sosfiltfilt(butter_lowpass_sos(BEAT_FILTER_ORDER, cutoff_hz, sample_rate), envelope)
    else:
        cutoff_hz = 0.0
    trim = int(math.ceil(BEAT_TRIM_FRACTION * x.size))
    steady = envelope[trim: x.size - trim]
    e_max, e_min = float(steady.max()), float(steady.min())
    period = _autocorrelation_period(steady, sample_rate)
    return BeatAnalysis(envelope=steady, start_index=trim, period=period,
                        frequency_hz=None if period is None else 1.0 / period,
                        depth=(e_max - e_min) / (e_max + e_min) if e_max + e_min > 0.0 else None,
                        envelope_max=e_max, envelope_min=e_min, cutoff_hz=float(cutoff_hz))
