"""The rotating angles inside the kernel: exact at an instant, advanced by rotation in between.

Every rotating angle (bearing cages, first blades, imbalances, and the two rotors) is
carried as ``(cos, sin)`` with its speed and acceleration (:data:`AngleTable`: a
piecewise-quadratic of the speed profile's knots, docs/model.md section 17,
:func:`sim_core.speed_profile.angle_table`).  On a segment of constant acceleration alpha
the half-step increment ``w h/2 + alpha h^2/8`` itself grows by ``alpha h^2/4`` per half
step, so it is advanced by a fixed rotation too (the identity at constant speed): force
evaluations between the exact evaluations call no trigonometric function.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from . import speed_profile
from .jit import inner_kernel

#: every rotating angle at the speed profile's knots ``knot_t`` (K,): ``angle``, ``speed`` and
#: ``accel`` (K, na + 2) [rad, rad/s, rad/s^2], columns: bearing cages, first blades,
#: imbalances, then the LP and HP rotors; the acceleration holds until the next knot
AngleTable = namedtuple("AngleTable", ["knot_t", "angle", "speed", "accel"])
#: columns of the angle kinematics rows ``ph[a]`` the force loops read
KIN_COS, KIN_SIN, KIN_SPEED, KIN_ACCEL = range(4)
#: a step of h from t reaches the instants up to ``t + h REACH``: a knot or sample instant that
#: t + h misses by round-off is the step's end
REACH = 1.0 + 1e-9


def angle_table(knot_t, speeds, phases) -> AngleTable:
    """The kernel's :data:`AngleTable` from each angle's ``speeds`` (K, na + 2) at the knots
    and its value ``phases`` (na + 2) at t = 0 (:func:`sim_core.speed_profile.angle_table`)."""
    angle, speed, accel = speed_profile.angle_table(knot_t, speeds, phases)
    return AngleTable(np.ascontiguousarray(knot_t, float), np.ascontiguousarray(angle),
                      np.ascontiguousarray(speed), np.ascontiguousarray(accel))


def constant_angles(speeds, phases) -> AngleTable:
    """The :data:`AngleTable` of angles turning at constant ``speeds`` from ``phases``."""
    return angle_table([0.0], np.asarray(speeds, float)[None, :], np.asarray(phases, float))


@inner_kernel
def kinematics_rows(angles):
    """Rows of the angle kinematics ``ph``: the force elements' angles and the two rotors."""
    return angles.angle.shape[1]


@inner_kernel
def _segment(angles, t):
    """Index of the knot starting the profile segment that holds t (the last one after it)."""
    k = np.searchsorted(angles.knot_t, t, side="right") - 1
    return min(max(k, 0), angles.knot_t.shape[0] - 1)


@inner_kernel
def next_knot(angles, t):
    """The first knot after t [s] (infinity after the last)."""
    k = _segment(angles, t) + 1
    return angles.knot_t[k] if k < angles.knot_t.shape[0] else np.inf


@inner_kernel
def steady_segment(angles, t):
    """Whether no angle accelerates on the profile segment that holds t [s] (there the
    half-step rotations of :func:`half_step_rotations` are the same at every instant)."""
    k = _segment(angles, t)
    for a in range(angles.accel.shape[1]):
        if angles.accel[k, a] != 0.0:
            return False
    return True


@inner_kernel
def angle_phases(angles, t, ph):
    """``ph[a] = (cos, sin, speed, acceleration)`` of every rotating angle at time t (exact:
    the quadratic of its profile segment, docs/model.md section 17)."""
    angle_rows(angles, t, ph, 0, ph.shape[0])


@inner_kernel
def angle_rows(angles, t, ph, first, end):
    """:func:`angle_phases` of the angles ``first <= a < end`` alone."""
    segment_rows(angles, _segment(angles, t), t, ph, first, end)


@inner_kernel
def segment_rows(angles, k, t, ph, first, end):
    """:func:`angle_rows` from the quadratic of profile segment k (t may lie a round-off before it)."""
    tau = t - angles.knot_t[k]
    for a in range(first, end):
        w = angles.speed[k, a]
        alpha = angles.accel[k, a]
        angle = angles.angle[k, a] + w * tau + 0.5 * alpha * tau * tau
        ph[a, KIN_COS] = math.cos(angle)
        ph[a, KIN_SIN] = math.sin(angle)
        ph[a, KIN_SPEED] = w + alpha * tau
        ph[a, KIN_ACCEL] = alpha


@inner_kernel
def half_step_rotations(ph, h, rot):
    """``rot[a] = (cos, sin)`` of angle a's increment over the half step from ``ph``'s time
    (``w h/2 + alpha h^2/8``) in columns 0-1 (:func:`increment_rotations`) and of the growth of
    that increment per half step (``alpha h^2/4``, the same all over a profile segment) in
    columns 2-3."""
    increment_rotations(ph, h, rot)
    half = 0.5 * h
    for a in range(ph.shape[0]):
        growth = ph[a, KIN_ACCEL] * half * half
        rot[a, 2] = math.cos(growth)
        rot[a, 3] = math.sin(growth)


@inner_kernel
def increment_rotations(ph, h, rot):
    """Columns 0-1 of :func:`half_step_rotations` alone: the increments from ``ph``'s time."""
    half = 0.5 * h
    for a in range(ph.shape[0]):
        increment = ph[a, KIN_SPEED] * half + 0.5 * ph[a, KIN_ACCEL] * half * half
        rot[a, 0] = math.cos(increment)
        rot[a, 1] = math.sin(increment)


@inner_kernel
def rotate(ph, rot, half, out):
    """``out`` = the kinematics half a step (``half`` [s]) after ``ph``; advances ``rot`` to
    the next half step's increment."""
    for a in range(ph.shape[0]):
        c, s = ph[a, KIN_COS], ph[a, KIN_SIN]
        rc, rs = rot[a, 0], rot[a, 1]
        out[a, KIN_COS] = c * rc - s * rs
        out[a, KIN_SIN] = s * rc + c * rs
        alpha = ph[a, KIN_ACCEL]
        out[a, KIN_SPEED] = ph[a, KIN_SPEED] + alpha * half
        out[a, KIN_ACCEL] = alpha
        gc, gs = rot[a, 2], rot[a, 3]
        rot[a, 0] = rc * gc - rs * gs
        rot[a, 1] = rs * gc + rc * gs


@inner_kernel
def exact_stage_phases(angles, t, h, ph3):
    """The kinematics at an RK4 step's three stage times t, t + h/2, t + h: the end's in the
    segment of the next step, which starts at the knot a step reaches (:data:`REACH`) even where
    t + h rounds to just before it (the end's acceleration is the next segment's)."""
    angle_phases(angles, t, ph3[0])
    angle_phases(angles, t + 0.5 * h, ph3[1])
    segment_rows(angles, _segment(angles, t + h * REACH), t + h, ph3[2], 0, ph3.shape[1])
