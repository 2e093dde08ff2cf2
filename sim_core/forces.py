"""Nonlinear force laws as small numba kernels: ``(relative state, parameters) -> force``.

Each kernel has a plain-numpy twin in :mod:`sim_core.forces_numpy` that the tests compare
against.  Angles are measured from x towards y, the spin sense of eq. 13 (docs/model.md section 10):
a ball or blade at angle ``a`` has the outward unit vector ``(cos a, sin a)`` and, for a
positive speed, moves along ``(-sin a, cos a)``.  Equal spacing is handled by rotating
``(cos, sin)`` by the pitch, so each kernel evaluates two trigonometric functions.
"""

from __future__ import annotations

import math

from .jit import kernel


@kernel
def ball_bearing_force(dx: float, dy: float, cage_angle: float, n_balls: int,
                       clearance: float, contact_stiffness: float) -> tuple[float, float]:
    """Hertz ball forces of eqs. 17-20 for the relative displacement ``inner - outer``.

    Returns ``(Fx, Fy)`` of eq. 20: the outer member gets ``+F``, the inner ``-F``.
    Ball ``j`` sits at ``cage_angle + 2 pi j / n_balls``.
    """
    c, s = math.cos(cage_angle), math.sin(cage_angle)
    pitch = 2.0 * math.pi / n_balls
    cp, sp = math.cos(pitch), math.sin(pitch)
    fx = 0.0
    fy = 0.0
    for _ in range(n_balls):
        w = dx * c + dy * s - clearance                       # eq. 17
        if w > 0.0:
            f = contact_stiffness * w * math.sqrt(w)          # eqs. 18-19
            fx += f * c
            fy += f * s
        c, s = c * cp - s * sp, s * cp + c * sp
    return fx, fy


@kernel
def looseness_force(d: float, d_rate: float, k_p1: float, c_p1: float, k_p2: float, c_p2: float,
                    delta_1: float) -> float:
    """Tri-linear restoring plus switched damping force of the loose pedestal link.

    ``d = x_pedestal - x_casing``; continuous form of eq. 21 (ref. [39], docs/model.md section 5):
    ``k_p2 d`` below 0, ``k_p1 d`` in ``[0, delta_1]``, ``k_p1 delta_1 + k_p2 (d - delta_1)``
    above; damping ``c_p1`` inside the gap, ``c_p2`` outside (eq. 22 on x, not y).
    The pedestal gets ``-F``, the casing ``+F``.
    """
    if d < 0.0:
        return k_p2 * d + c_p2 * d_rate
    if d <= delta_1:
        return k_p1 * d + c_p1 * d_rate
    return k_p1 * delta_1 + k_p2 * (d - delta_1) + c_p2 * d_rate


@kernel
def blade_penetration(dx: float, dy: float, vx: float, vy: float, angle: float,
                      gap: float) -> tuple[float, float]:
    """Penetration and its rate of one blade at ``angle`` (eqs. 25-26)."""
    c, s = math.cos(angle), math.sin(angle)
    return dx * c + dy * s - gap, vx * c + vy * s


@kernel
def blade_rub_force(dx: float, dy: float, vx: float, vy: float, first_blade_angle: float,
                    omega: float, n_blades: int, gap: float, stiffness: float, friction: float,
                    restitution: float, tip_radius: float, grazing_velocity: float,
                    onset_velocity, in_contact) -> tuple[float, float, float, float, int]:
    """Blade-casing rub force on the disc (eqs. 24-32) for disc-minus-casing motion.

    ``onset_velocity[i]`` is blade i's approach velocity recorded when its contact began
    (``in_contact[i]`` true); a blade found penetrating without a record uses its present
    approach velocity.  Returns ``(Fx, Fy, Nx, Ny, blades_in_contact)``: the total force on
    the disc (the casing gets the opposite, the action-reaction that eq. 23 misprints) and
    the resultant of the normal forces alone.
    """
    c, s = math.cos(first_blade_angle), math.sin(first_blade_angle)
    pitch = 2.0 * math.pi / n_blades
    cp, sp = math.cos(pitch), math.sin(pitch)
    hysteresis = 0.75 * (1.0 - restitution * restitution)
    fx = 0.0
    fy = 0.0
    nx = 0.0
    ny = 0.0
    count = 0
    for i in range(n_blades):
        delta = dx * c + dy * s - gap                          # eqs. 25-26
        if delta > 0.0:
            rate = vx * c + vy * s
            v0 = onset_velocity[i] if in_contact[i] else max(rate, grazing_velocity)
            normal = stiffness * delta * math.sqrt(delta) * (1.0 + hysteresis * rate / v0)  # eqs. 27-28
            if normal > 0.0:
                slide = omega * tip_radius - vx * s + vy * c      # eq. 30
                tangential = friction * normal * (1.0 if slide > 0.0 else (-1.0 if slide < 0.0 else 0.0))
                # eqs. 31-32: normal push inwards, friction against the blade's sliding
                fx += -normal * c + tangential * s
                fy += -normal * s - tangential * c
                nx -= normal * c
                ny -= normal * s
                count += 1
        c, s = c * cp - s * sp, s * cp + c * sp
    return fx, fy, nx, ny, count
