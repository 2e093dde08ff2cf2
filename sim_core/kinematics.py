"""Frequencies of the lines a result's signatures label, from the speeds and the bearing
geometry alone (no model): the scenario format uses them to refuse a sample rate that would
alias them, the model its cage speeds.
"""

from __future__ import annotations

import math

#: the sample rate must reach this multiple of the highest labelled line [-]: Nyquist then sits
#: 25 % above it, so the line and its Hann-window skirt stay clear of the fold
SAMPLE_RATE_LINE_FACTOR = 2.5


def cage_speed(omega_inner: float, omega_outer: float, outer_race_radius: float, inner_race_radius: float) -> float:
    """eq. 16, all four cases: the mean of the race surface speeds over R_b + r_b [rad/s].

    With signed speeds cases 3 (co-rotation) and 4 (counter-rotation) are one formula; a fixed
    outer ring has ``omega_outer = 0``.
    """
    R, r = outer_race_radius, inner_race_radius
    return (omega_outer * R + omega_inner * r) / (R + r)


def highest_labelled_line(omega_L: float, omega_H: float, n_balls: int, outer_race_radius: float,
                          inner_race_radius: float) -> float:
    """The highest line [rad/s] the fingerprint reports or the peak labels name as a bearing
    line: 2X of either shaft, X_L + X_H, and the ball-pass (varying-compliance) line
    ``n_balls |cage|`` of the support bearings (outer ring fixed) and the inter-shaft bearing
    (inner race LP, outer race HP)."""
    cages = (cage_speed(omega_L, 0.0, outer_race_radius, inner_race_radius),
             cage_speed(omega_H, 0.0, outer_race_radius, inner_race_radius),
             cage_speed(omega_L, omega_H, outer_race_radius, inner_race_radius))
    return max(2.0 * abs(omega_L), 2.0 * abs(omega_H), abs(omega_L + omega_H), abs(omega_L - omega_H),
               max(n_balls * abs(c) for c in cages))


def minimum_sample_rate(omega_L: float, omega_H: float, n_balls: int, outer_race_radius: float,
                        inner_race_radius: float) -> float:
    """SAMPLE_RATE_LINE_FACTOR x the highest labelled line [Hz]."""
    line = highest_labelled_line(omega_L, omega_H, n_balls, outer_race_radius, inner_race_radius)
    return SAMPLE_RATE_LINE_FACTOR * line / (2.0 * math.pi)
