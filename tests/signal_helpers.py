"""Reference measurements for the tests and the paper-claims bench: a line's amplitude by least
squares at an exact frequency, and the period of a signal's strongest envelope modulation."""

from __future__ import annotations

import numpy as np
from scipy.signal import hilbert


def line_amplitude_lsq(x: np.ndarray, t: np.ndarray, omega: float) -> float:
    """Amplitude of the line at exactly omega [rad/s] by least squares (sin, cos and a mean)."""
    basis = np.c_[np.cos(omega * t), np.sin(omega * t), np.ones_like(t)]
    c = np.linalg.lstsq(basis, x, rcond=None)[0]
    return float(np.hypot(c[0], c[1]))


def envelope_period(x: np.ndarray, sample_rate: float) -> float:
    """Period [s] of the strongest Hilbert-envelope modulation between 0.5 and 100 Hz."""
    env = np.abs(hilbert(x - x.mean()))
    env = env - env.mean()
    pad = 16 * env.size                        # zero padding: frequency grid ~0.04 Hz
    spectrum = np.abs(np.fft.rfft(env * np.hanning(env.size), pad))
    freq = np.fft.rfftfreq(pad, 1.0 / sample_rate)
    band = (freq > 0.5) & (freq < 100.0)
    return float(1.0 / freq[band][np.argmax(spectrum[band])])
