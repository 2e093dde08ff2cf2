"""Reference measurements for the tests and the paper-claims bench: a line's amplitude by least
squares at an exact frequency, the period of a signal's strongest envelope modulation, and a
synthetic run-up through one critical with known amplitude, phase and keyphasor
(:class:`ResonanceRunup`)."""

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


class ResonanceRunup:
    """A synthetic run-up through one critical: a rotor ramped linearly from ``omega_start``
    to ``omega_end`` [rad/s] whose station whirls forward at the single-mode imbalance
    response, ``x + i y = A(w) exp(i (theta - phi(w)))`` with
    ``A = e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2)``, ``phi = atan2(2 zeta r, 1 - r^2)``
    (r = w / omega_n; the quasi-static response: phi swings from 0 to 180 degrees of lag
    through the critical), plus ``offset`` [m] in x.  theta is the integrated speed from
    ``angle0`` at t = 0; the keyphasor pulse is 1.0 on the first sample at or after each whole
    turn (the simulated results' channel format)."""

    def __init__(self, duration=8.0, sample_rate=5000.0, omega_start=150.0, omega_end=350.0, omega_n=250.0,
                 zeta=0.05, eccentricity=10e-6, offset=-30e-6, angle0=0.0):
        self.omega_n, self.zeta, self.eccentricity = omega_n, zeta, eccentricity
        self.t = np.arange(0.0, duration, 1.0 / sample_rate)
        self.speed = omega_start + (omega_end - omega_start) * self.t / duration
        self.angle = angle0 + omega_start * self.t + 0.5 * (omega_end - omega_start) / duration * self.t ** 2
        whirl = self.amplitude(self.speed) * np.exp(1j * (self.angle - np.radians(self.phase_lag_deg(self.speed))))
        self.x, self.y = offset + whirl.real, whirl.imag
        turns = np.floor(self.angle / (2.0 * np.pi))
        self.pulse = np.zeros_like(self.t)
        self.pulse[np.flatnonzero(np.diff(turns) > 0) + 1] = 1.0
        self.offset = offset

    def amplitude(self, omega):
        r = np.asarray(omega) / self.omega_n
        return self.eccentricity * r ** 2 / np.sqrt((1.0 - r ** 2) ** 2 + (2.0 * self.zeta * r) ** 2)

    def phase_lag_deg(self, omega):
        r = np.asarray(omega) / self.omega_n
        return np.degrees(np.arctan2(2.0 * self.zeta * r, 1.0 - r ** 2))
