"""Plain-numpy twins of the force kernels in :mod:`sim_core.forces`.

Written for clarity, vectorised over balls and blades with explicit angles; used by the
tests as references, by the static-equilibrium solver and by the ``solve_ivp`` benchmark.
"""

from __future__ import annotations

import numpy as np


def ball_bearing_force(dx, dy, cage_angle, n_balls, clearance, contact_stiffness):
    """(Fx, Fy) at one cage angle, or arrays of them at an array of cage angles."""
    angles = np.asarray(cage_angle, float)[..., None] + 2.0 * np.pi * np.arange(n_balls) / n_balls
    w = dx * np.cos(angles) + dy * np.sin(angles) - clearance
    f = contact_stiffness * np.clip(w, 0.0, None) ** 1.5
    fx, fy = np.sum(f * np.cos(angles), axis=-1), np.sum(f * np.sin(angles), axis=-1)
    return (float(fx), float(fy)) if np.ndim(cage_angle) == 0 else (fx, fy)


def looseness_force(d, d_rate, k_p1, c_p1, k_p2, c_p2, delta_1):
    inside = 0.0 <= d <= delta_1
    spring = k_p2 * min(d, 0.0) + k_p1 * min(max(d, 0.0), delta_1) + k_p2 * max(d - delta_1, 0.0)
    return spring + (c_p1 if inside else c_p2) * d_rate


def blade_rub_force(dx, dy, vx, vy, first_blade_angle, omega, n_blades, gap, stiffness, friction,
                    restitution, tip_radius, grazing_velocity, onset_velocity, in_contact):
    angles = first_blade_angle + 2.0 * np.pi * np.arange(n_blades) / n_blades
    c, s = np.cos(angles), np.sin(angles)
    delta = dx * c + dy * s - gap
    rate = vx * c + vy * s
    touching = delta > 0.0
    v0 = np.where(np.asarray(in_contact[:n_blades], bool), onset_velocity[:n_blades],
                  np.maximum(rate, grazing_velocity))
    normal = stiffness * np.clip(delta, 0.0, None) ** 1.5 * (
        1.0 + 0.75 * (1.0 - restitution**2) * rate / v0)
    normal = np.where(touching, np.clip(normal, 0.0, None), 0.0)
    slide = omega * tip_radius - vx * s + vy * c
    tangential = friction * normal * np.sign(slide)
    fx = np.sum(-normal * c + tangential * s)
    fy = np.sum(-normal * s - tangential * c)
    return (float(fx), float(fy), float(-np.sum(normal * c)), float(-np.sum(normal * s)),
            int(np.count_nonzero(normal > 0.0)))
