"""Element matrices of the rotor model (paper Section 2.1, eqs. 5-12).

All plane matrices act on one bending plane, ``[x_A, phi_A, x_B, phi_B]`` for the
vertical plane and identically on ``[y_A, psi_A, y_B, psi_B]`` for the lateral plane,
where ``phi = theta_y = dx/dz`` and ``psi = -theta_x = dy/dz`` (eqs. 1-4).

Spin sense: a positive speed turns the rotor from x towards y (right-handed about +z).
With that sense the gyroscopic term of eq. 13 reads ``+G`` in the x-plane equations
(coupling to y-plane velocities) and ``-G`` in the y-plane equations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def hollow_section(outer_radius: float, inner_radius: float) -> tuple[float, float]:
    """Area [m^2] and second moment of area [m^4] of a hollow circle."""
    area = np.pi * (outer_radius**2 - inner_radius**2)
    second_moment = np.pi / 4.0 * (outer_radius**4 - inner_radius**4)
    return area, second_moment


@dataclass(frozen=True)
class BeamMatrices:
    """Plane matrices (4x4) of one Rayleigh beam element."""

    mass: np.ndarray       # translational + rotary inertia, eq. 5
    stiffness: np.ndarray  # Euler-Bernoulli bending, eq. 9
    gyro: np.ndarray       # gyroscopic matrix per unit spin speed, eq. 7 with omega = 1


def rayleigh_beam(length: float, outer_radius: float, inner_radius: float,
                  youngs_modulus: float, density: float) -> BeamMatrices:
    """Rayleigh beam element (eqs. 5, 7, 9): consistent mass, rotary inertia, gyroscopics.

    ``m_b`` of the paper is the mass per unit length ``rho A``; ``(R^2 + r^2)/4`` is the
    squared radius of gyration of the hollow section.
    """
    l = length
    area, second_moment = hollow_section(outer_radius, inner_radius)
    m_per_length = density * area
    translational = m_per_length * l / 420.0 * np.array([
        [156.0, 22 * l, 54.0, -13 * l],
        [22 * l, 4 * l**2, 13 * l, -3 * l**2],
        [54.0, 13 * l, 156.0, -22 * l],
        [-13 * l, -3 * l**2, -22 * l, 4 * l**2],
    ])
    rotary_pattern = np.array([
        [36.0, 3 * l, -36.0, 3 * l],
        [3 * l, 4 * l**2, -3 * l, -(l**2)],
        [-36.0, -3 * l, 36.0, -3 * l],
        [3 * l, -(l**2), -3 * l, 4 * l**2],
    ])
    r2 = outer_radius**2 + inner_radius**2
    rotary = m_per_length * r2 / (120.0 * l) * rotary_pattern
    gyro = m_per_length * r2 / (60.0 * l) * rotary_pattern
    stiffness = youngs_modulus * second_moment / l**3 * np.array([
        [12.0, 6 * l, -12.0, 6 * l],
        [6 * l, 4 * l**2, -6 * l, 2 * l**2],
        [-12.0, -6 * l, 12.0, -6 * l],
        [6 * l, 2 * l**2, -6 * l, 4 * l**2],
    ])
    return BeamMatrices(mass=translational + rotary, stiffness=stiffness, gyro=gyro)


@dataclass(frozen=True)
class DiscInertia:
    mass: float        # [kg]
    diametral: float   # J_d [kg m^2]
    polar: float       # J_p [kg m^2]


def rigid_disc(outer_radius: float, inner_radius: float, thickness: float, density: float) -> DiscInertia:
    """Rigid disc (eqs. 11-12) from its annulus geometry (docs/model.md section 3.2)."""
    mass = density * np.pi * (outer_radius**2 - inner_radius**2) * thickness
    diametral = mass * (3.0 * (outer_radius**2 + inner_radius**2) + thickness**2) / 12.0
    polar = mass * (outer_radius**2 + inner_radius**2) / 2.0
    return DiscInertia(mass=float(mass), diametral=float(diametral), polar=float(polar))
