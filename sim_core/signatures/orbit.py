"""Orbits of a station (raw or 1X-filtered) and their shape: semi-axes, inclination, whirl."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..json_safe import JsonRecord
from .spectrum import _as_signal, _window

#: an orbit whose minor/major semi-axis ratio is below this is a line: whirl ``none``
ORBIT_LINE_RATIO = 1e-6


@dataclass(frozen=True, eq=False)
class OrbitShape(JsonRecord):
    """An orbit and its shape numbers.

    Raw orbits: semi-axes of the covariance ellipse (``sqrt(2 * eigenvalue)``, exact for an
    elliptical orbit).  Filtered orbits: the ellipse of the fitted 1X component,
    ``x + i y = F e^{i w t} + B e^{-i w t}``: major ``|F| + |B|``, minor ``||F| - |B||``.
    ``whirl`` is 'forward' (counter-clockwise, x towards y), 'backward', or 'none' for a line
    or zero orbit (minor/major < ORBIT_LINE_RATIO or zero swept area).
    """

    x: np.ndarray              # [m] raw or filtered orbit
    y: np.ndarray              # [m]
    filter: str | None         # None, '1X_L' or '1X_H'
    omega: float | None        # [rad/s] signed speed of the filter rotor
    major: float               # [m] major semi-axis
    minor: float               # [m] minor semi-axis
    inclination: float         # [rad] major axis from x towards y, in (-pi/2, pi/2]
    whirl: str                 # relative to the positive spin sense (see above)
    whirl_vs_rotor: str | None   # filtered: relative to the filter rotor's own spin
    forward_radius: float | None   # [m] |F| (filtered only)
    backward_radius: float | None  # [m] |B| (filtered only)


def _wrap_half_pi(angle: float) -> float:
    angle = (angle + math.pi / 2.0) % math.pi - math.pi / 2.0
    return math.pi / 2.0 if angle == -math.pi / 2.0 else angle


def _whirl(major: float, minor: float, signed_area: float) -> str:
    if major == 0.0 or minor <= ORBIT_LINE_RATIO * major or signed_area == 0.0:
        return "none"
    return "forward" if signed_area > 0.0 else "backward"


def orbit(x: Any, y: Any, sample_rate: float, filter: str | None = None, omega_L: float | None = None,
          omega_H: float | None = None) -> OrbitShape:
    """Raw orbit, or its 1X component of one rotor, with shape numbers.

    ``filter='1X_L'``/``'1X_H'`` fits ``c + a cos(w t) + b sin(w t)`` at exactly
    ``w = |omega_L|``/``|omega_H|`` by Hann-weighted least squares (leakage from lines a few
    bins away is negligible); the returned orbit is that fit.
    """
    x, y = _as_signal(x, "x"), _as_signal(y, "y")
    if x.size != y.size:
        raise ValueError("x and y must have the same length")
    if filter is None:
        centred = np.vstack((x - x.mean(), y - y.mean()))
        eigenvalues, eigenvectors = np.linalg.eigh(np.einsum("in,jn->ij", centred, centred) / x.size)
        major, minor = (math.sqrt(2.0 * max(float(v), 0.0)) for v in eigenvalues[::-1])
        inclination = _wrap_half_pi(math.atan2(eigenvectors[1, 1], eigenvectors[0, 1]))
        xc, yc = centred
        area = 0.5 * float(np.einsum("n,n->", xc[:-1], yc[1:]) - np.einsum("n,n->", xc[1:], yc[:-1]))
        return OrbitShape(x=x, y=y, filter=None, omega=None, major=major, minor=minor, inclination=inclination,
                          whirl=_whirl(major, minor, area), whirl_vs_rotor=None,
                          forward_radius=None, backward_radius=None)
    speeds = {"1X_L": omega_L, "1X_H": omega_H}
    if filter not in speeds:
        raise ValueError(f"filter must be None, '1X_L' or '1X_H', not {filter!r}")
    speed = speeds[filter]
    if speed is None or speed == 0.0:
        raise ValueError(f"filter {filter!r} needs a non-zero rotor speed")
    w = abs(float(speed))
    phase = w * np.arange(x.size) / sample_rate
    basis = np.vstack((np.ones_like(phase), np.cos(phase), np.sin(phase)))
    weighted = basis * _window("hann", x.size)[0]
    # einsum, not BLAS: long-vector BLAS calls stall on thread wake-ups on a busy machine
    coefficients = np.linalg.solve(np.einsum("in,jn->ij", basis, weighted),
                                   np.einsum("in,jn->ij", weighted, np.vstack((x, y))))
    (mean_x, mean_y), (cos_x, cos_y), (sin_x, sin_y) = coefficients
    cos_part, sin_part = complex(cos_x, cos_y), complex(sin_x, sin_y)
    forward, backward = 0.5 * (cos_part - 1j * sin_part), 0.5 * (cos_part + 1j * sin_part)
    major, minor = abs(forward) + abs(backward), abs(abs(forward) - abs(backward))
    whirl = _whirl(major, minor, abs(forward) - abs(backward))
    flipped = {"forward": "backward", "backward": "forward", "none": "none"}
    return OrbitShape(x=mean_x + cos_x * basis[1] + sin_x * basis[2], y=mean_y + cos_y * basis[1] + sin_y * basis[2],
                      filter=filter, omega=float(speed), major=major, minor=minor,
                      inclination=_wrap_half_pi(0.5 * (np.angle(forward) + np.angle(backward))),
                      whirl=whirl, whirl_vs_rotor=whirl if speed > 0 else flipped[whirl],
                      forward_radius=abs(forward), backward_radius=abs(backward))
