"""Nonlinear force laws as small numba kernels: ``(relative state, parameters) -> force``.

Each kernel has a plain-numpy twin in :mod:`sim_core.forces_numpy` that the tests compare
against.  Angles are measured from x towards y, the spin sense of eq. 13 (docs/model.md section 10):
a ball or blade at angle ``a`` has the outward unit vector ``(cos a, sin a)`` and, for a
positive speed, moves along ``(-sin a, cos a)``.  Equal spacing is handled by rotating
``(cos, sin)`` by the pitch.  The integrator calls the ``*_rotated`` forms: it advances
``(cos, sin)`` of every rotating angle by rotation and keeps the pitch rotation among the
element parameters (named columns below), so a force evaluation calls no trigonometric
function.  The angle forms compute those and call the rotated ones.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import inner_kernel, kernel

# columns of the bearing parameter rows
BEARING_N, BEARING_CLEARANCE, BEARING_STIFFNESS, BEARING_COS_PITCH, BEARING_SIN_PITCH = range(5)
# columns of the loose-pedestal parameter rows
LOOSE_K_P1, LOOSE_C_P1, LOOSE_K_P2, LOOSE_C_P2, LOOSE_DELTA_1 = range(5)
# columns of the blade-rub parameter rows
(RUB_N, RUB_GAP, RUB_K, RUB_MU, RUB_E, RUB_TIP, RUB_VGRAZE, RUB_OFFX, RUB_OFFY, RUB_COS_PITCH,
 RUB_SIN_PITCH) = range(11)


@inner_kernel
def ball_bearing_force_rotated(dx: float, dy: float, c: float, s: float, par) -> tuple[float, float]:
    """Hertz ball forces of eqs. 17-20 for the relative displacement ``inner - outer``.

    ``(c, s)`` is ``(cos, sin)`` of the cage angle (ball 0); ``par`` a bearing parameter row.
    Returns ``(Fx, Fy)`` of eq. 20: the outer member gets ``+F``, the inner ``-F``.
    """
    clearance = par[BEARING_CLEARANCE]
    if dx * dx + dy * dy <= clearance * clearance:              # no ball can be loaded
        return 0.0, 0.0
    stiffness = par[BEARING_STIFFNESS]
    cp, sp = par[BEARING_COS_PITCH], par[BEARING_SIN_PITCH]
    fx = 0.0
    fy = 0.0
    n = int(par[BEARING_N])
    if n % 2 == 0:
        # ball j + n/2 is ball j's opposite: (cos, sin) negated, and at most one of the two is
        # loaded (their approaches sum to -2 clearance <= 0), so one rotation serves both
        for _ in range(n // 2):
            approach = dx * c + dy * s
            w = approach - clearance                          # eq. 17, ball j
            if w > 0.0:
                f = stiffness * w * math.sqrt(w)              # eqs. 18-19
                fx += f * c
                fy += f * s
            else:
                w = -approach - clearance                     # eq. 17, ball j + n/2
                if w > 0.0:
                    f = stiffness * w * math.sqrt(w)
                    fx -= f * c
                    fy -= f * s
            c, s = c * cp - s * sp, s * cp + c * sp
        return fx, fy
    for _ in range(n):
        w = dx * c + dy * s - clearance                       # eq. 17
        if w > 0.0:
            f = stiffness * w * math.sqrt(w)                  # eqs. 18-19
            fx += f * c
            fy += f * s
        c, s = c * cp - s * sp, s * cp + c * sp
    return fx, fy


@kernel
def bearing_parameters(n_balls: int, clearance: float, contact_stiffness: float):
    """The bearing parameter row (named columns ``BEARING_*``)."""
    pitch = 2.0 * math.pi / n_balls
    return np.array([n_balls, clearance, contact_stiffness, math.cos(pitch), math.sin(pitch)])


def ball_bearing_force(dx: float, dy: float, cage_angle: float, n_balls: int,
                       clearance: float, contact_stiffness: float) -> tuple[float, float]:
    """:func:`ball_bearing_force_rotated` at ``cage_angle`` with scalar parameters (the form
    the plain-numpy twin shares; called from Python); ball ``j`` sits at
    ``cage_angle + 2 pi j / n_balls``."""
    return ball_bearing_force_rotated(dx, dy, math.cos(cage_angle), math.sin(cage_angle),
                                      bearing_parameters(n_balls, clearance, contact_stiffness))


@inner_kernel
def looseness_branch(d: float, delta_1: float) -> int:
    """Branch of the tri-linear law: 0 below the gap, 1 inside ``[0, delta_1]``, 2 above."""
    if d < 0.0:
        return 0
    return 1 if d <= delta_1 else 2


@inner_kernel
def looseness_force(d: float, d_rate: float, k_p1: float, c_p1: float, k_p2: float, c_p2: float,
                    delta_1: float) -> float:
    """Tri-linear restoring plus switched damping force of the loose pedestal link.

    ``d = x_pedestal - x_casing``; continuous form of eq. 21 (ref. [39], docs/model.md section 5):
    ``k_p2 d`` below 0, ``k_p1 d`` in ``[0, delta_1]``, ``k_p1 delta_1 + k_p2 (d - delta_1)``
    above; damping ``c_p1`` inside the gap, ``c_p2`` outside (eq. 22 on x, not y).
    The pedestal gets ``-F``, the casing ``+F``.  The damping force jumps at the gap edges,
    so the integrator ends a step at each crossing (:mod:`sim_core.integrator`).
    """
    if d < 0.0:
        return k_p2 * d + c_p2 * d_rate
    if d <= delta_1:
        return k_p1 * d + c_p1 * d_rate
    return k_p1 * delta_1 + k_p2 * (d - delta_1) + c_p2 * d_rate


@inner_kernel
def looseness_force_in_branch(d: float, d_rate: float, par, branch: int) -> float:
    """The law of one branch (:func:`looseness_branch`) of :func:`looseness_force`, with a
    loose-pedestal parameter row (``LOOSE_*`` columns).  The integrator names the branch
    itself on the two sides of a located crossing, where ``d`` sits on the edge."""
    if branch == 0:
        return par[LOOSE_K_P2] * d + par[LOOSE_C_P2] * d_rate
    if branch == 1:
        return par[LOOSE_K_P1] * d + par[LOOSE_C_P1] * d_rate
    delta_1 = par[LOOSE_DELTA_1]
    return par[LOOSE_K_P1] * delta_1 + par[LOOSE_K_P2] * (d - delta_1) + par[LOOSE_C_P2] * d_rate


@inner_kernel
def blade_penetration(dx: float, dy: float, vx: float, vy: float, c: float, s: float,
                      gap: float) -> tuple[float, float]:
    """Penetration and its rate of one blade whose angle has ``(cos, sin) = (c, s)`` (eqs. 25-26)."""
    return dx * c + dy * s - gap, vx * c + vy * s


@inner_kernel
def blade_rub_force_rotated(rel, c: float, s: float, omega: float, par, onset_velocity,
                            in_contact) -> tuple[float, float, float, float, int]:
    """Blade-casing rub force on the disc (eqs. 24-32) for disc-minus-casing motion.

    ``rel = (dx, dy, vx, vy)``; ``(c, s)`` is ``(cos, sin)`` of blade 0's angle, ``omega``
    the rotor speed and ``par`` a rub parameter row (``RUB_*`` columns).
    ``onset_velocity[i]`` is blade i's approach velocity recorded when its contact began
    (``in_contact[i]`` true); a blade found penetrating without a record uses its present
    approach velocity.  Returns ``(Fx, Fy, Nx, Ny, blades_in_contact)``: the total force on
    the disc (the casing gets the opposite, the action-reaction that eq. 23 misprints) and
    the resultant of the normal forces alone.
    """
    dx, dy, vx, vy = rel
    gap = par[RUB_GAP]
    if dx * dx + dy * dy <= gap * gap:                          # no blade reaches the casing
        return 0.0, 0.0, 0.0, 0.0, 0
    stiffness, friction, grazing_velocity = par[RUB_K], par[RUB_MU], par[RUB_VGRAZE]
    slide_tip = omega * par[RUB_TIP]
    cp, sp = par[RUB_COS_PITCH], par[RUB_SIN_PITCH]
    hysteresis = 0.75 * (1.0 - par[RUB_E] * par[RUB_E])
    fx = 0.0
    fy = 0.0
    nx = 0.0
    ny = 0.0
    count = 0
    for i in range(int(par[RUB_N])):
        delta = dx * c + dy * s - gap                          # eqs. 25-26
        if delta > 0.0:
            rate = vx * c + vy * s
            v0 = onset_velocity[i] if in_contact[i] else max(rate, grazing_velocity)
            normal = stiffness * delta * math.sqrt(delta) * (1.0 + hysteresis * rate / v0)  # eqs. 27-28
            if normal > 0.0:
                slide = slide_tip - vx * s + vy * c            # eq. 30
                tangential = friction * normal * (1.0 if slide > 0.0 else (-1.0 if slide < 0.0 else 0.0))
                # eqs. 31-32: normal push inwards, friction against the blade's sliding
                fx += -normal * c + tangential * s
                fy += -normal * s - tangential * c
                nx -= normal * c
                ny -= normal * s
                count += 1
        c, s = c * cp - s * sp, s * cp + c * sp
    return fx, fy, nx, ny, count


@kernel
def rub_parameters(n_blades: int, gap: float, stiffness: float, friction: float, restitution: float,
                   tip_radius: float, grazing_velocity: float, offset):
    """The rub parameter row (named columns ``RUB_*``); ``offset`` = static (x, y) of the disc
    relative to its casing, from which the gap is measured."""
    pitch = 2.0 * math.pi / n_blades
    return np.array([n_blades, gap, stiffness, friction, restitution, tip_radius, grazing_velocity,
                     offset[0], offset[1], math.cos(pitch), math.sin(pitch)])


def blade_rub_force(dx: float, dy: float, vx: float, vy: float, first_blade_angle: float,
                    omega: float, n_blades: int, gap: float, stiffness: float, friction: float,
                    restitution: float, tip_radius: float, grazing_velocity: float,
                    onset_velocity, in_contact) -> tuple[float, float, float, float, int]:
    """:func:`blade_rub_force_rotated` with blade 0 at ``first_blade_angle`` and scalar
    parameters: the form the plain-numpy twin shares (called from Python)."""
    par = rub_parameters(n_blades, gap, stiffness, friction, restitution, tip_radius, grazing_velocity,
                         (0.0, 0.0))
    return blade_rub_force_rotated((dx, dy, vx, vy), math.cos(first_blade_angle), math.sin(first_blade_angle),
                                   omega, par, onset_velocity, in_contact)
