"""Plain-numpy right-hand side of the time-integration model: the readable twin of
:func:`sim_core.integrator.state_derivative`.

Same equations, same data (a :class:`~sim_core.simulate.PreparedRun`, full mesh or
reduced), written with :mod:`sim_core.forces_numpy` and numpy matrix products instead of
numba loops::

    s = [p, p'],   p'' = B f(t, s) - A s + a_const

Used by the tests as the reference of the compiled kernel and by the ``solve_ivp``
benchmark.  Blade contact history (``rub_onset``, ``rub_contact``) is an input here, as in
the kernel; :func:`numpy_update_contacts` is the twin of the kernel's bookkeeping after
an accepted step; :func:`numpy_pass_product` is the twin, bit for bit, of the linear part's
products (:func:`sim_core.linear_part.accumulate_columns`).
"""

from __future__ import annotations

import numpy as np

from . import forces_numpy
from .forces import (BEARING_CLEARANCE, BEARING_N, BEARING_STIFFNESS, RUB_E, RUB_GAP, RUB_K, RUB_MU, RUB_N,
                     RUB_OFFX, RUB_OFFY, RUB_TIP, RUB_VGRAZE)
from .integrator import IMB_ME


def _rub_relative(s, n, dof, par):
    """Disc-minus-casing displacement (less the static offset) and velocity of one rub."""
    d = s[dof[:2]] - s[dof[2:]] - par[[RUB_OFFX, RUB_OFFY]]
    v = s[n + dof[:2]] - s[n + dof[2:]]
    return d[0], d[1], v[0], v[1]


def _kinematics(el, t):
    """Angle [rad], speed [rad/s] and acceleration [rad/s^2] of every rotating angle at time t
    (bearing cages, first blades, imbalances, then the LP and HP rotors): the quadratic of
    its profile segment (docs/model.md section 17)."""
    table = el.angles
    k = min(max(int(np.searchsorted(table.knot_t, t, side="right")) - 1, 0), table.knot_t.size - 1)
    tau = t - table.knot_t[k]
    alpha = table.accel[k]
    return table.angle[k] + table.speed[k] * tau + 0.5 * alpha * tau * tau, table.speed[k] + alpha * tau, alpha


def _angles(el, t):
    return _kinematics(el, t)[0]


def numpy_forces(t, s, prep, rub_onset, rub_contact):
    """Force-column vector ``f`` (one entry per boundary DOF) at (t, s)."""
    el = prep.el
    n = prep.n_coordinates
    nb, nr = el.bearing_dof.shape[0], el.rub_dof.shape[0]
    angles, speeds, accels = _kinematics(el, t)
    f = np.zeros(prep.lin.B_T.shape[0])
    for b, (dof, col, par) in enumerate(zip(el.bearing_dof, el.bearing_col, el.bearing_par)):
        F = forces_numpy.ball_bearing_force(s[dof[0]] - s[dof[2]], s[dof[1]] - s[dof[3]], angles[b],
                                            int(par[BEARING_N]), par[BEARING_CLEARANCE], par[BEARING_STIFFNESS])
        f[col[:2]] -= F                       # inner member
        f[col[2:]] += F                       # outer member
    for dof, col, par in zip(el.loose_dof, el.loose_col, el.loose_par):
        F = forces_numpy.looseness_force(s[dof[0]] - s[dof[1]], s[n + dof[0]] - s[n + dof[1]], *par)
        f[col[0]] -= F                        # pedestal
        f[col[1]] += F                        # casing
    for r, (dof, col, par) in enumerate(zip(el.rub_dof, el.rub_col, el.rub_par)):
        dx, dy, vx, vy = _rub_relative(s, n, dof, par)
        fx, fy, *_ = forces_numpy.blade_rub_force(
            dx, dy, vx, vy, angles[nb + r], speeds[nb + r], int(par[RUB_N]), par[RUB_GAP],
            par[RUB_K], par[RUB_MU], par[RUB_E], par[RUB_TIP], par[RUB_VGRAZE], rub_onset[r], rub_contact[r])
        f[col[:2]] += (fx, fy)                # disc
        f[col[2:]] -= (fx, fy)                # casing
    for k, (col, par) in enumerate(zip(el.imb_col, el.imb_par)):
        a = nb + nr + k
        w, alpha = speeds[a], accels[a]
        c, s_ = np.cos(angles[a]), np.sin(angles[a])
        f[col] += par[IMB_ME] * np.array([w * w * c + alpha * s_, w * w * s_ - alpha * c])
    return f


def numpy_pass_product(columns, values, sign, acc, first):
    """``acc[:, first:] += sign * values @ columns`` (columns (count, rows), values (members,
    count)) as the kernel sums it, over every row: four columns per pass,
    ``(c0 v0 + c1 v1) + (c2 v2 + c3 v3)``, then single columns, each pass added in turn
    (numpy's elementwise arithmetic rounds as the kernel's does)."""
    count, rows = columns.shape
    out = acc[:, first:first + rows]
    v = sign * np.asarray(values, float)
    full = 4 * (count // 4)
    for j in range(0, full, 4):
        c0, c1, c2, c3 = columns[j:j + 4]
        out += (c0 * v[:, j, None] + c1 * v[:, j + 1, None]) + (c2 * v[:, j + 2, None] + c3 * v[:, j + 3, None])
    for j in range(full, count):
        out += columns[j] * v[:, j, None]


def numpy_state_derivative(t, s, prep, rub_onset, rub_contact):
    """``ds = [p', B f - A s + a_const]`` for the prepared run."""
    lin = prep.lin
    n = prep.n_coordinates
    acc = lin.B_T.T @ numpy_forces(t, s, prep, rub_onset, rub_contact) - lin.A_T.T @ s + lin.a_const
    rotor_speeds = _kinematics(prep.el, t)[1][-2:]
    for G_T, w in zip(lin.G_T, rotor_speeds):        # gyroscopic terms of a varying speed
        acc -= w * (G_T.T @ s[n:])
    return np.concatenate([s[n:], acc])


def numpy_update_contacts(t0, h, s0, s1, prep, rub_onset, rub_contact):
    """Blade contact bookkeeping after an accepted step (t0, s0) -> (t0 + h, s1), in place.

    A blade that stops penetrating loses its record; one that starts gets the approach
    velocity at the onset instant, located by linear interpolation of its penetration
    inside the step (floored at the grazing velocity).
    """
    n = prep.n_coordinates
    nb = prep.el.bearing_dof.shape[0]
    first0, first1 = _angles(prep.el, t0)[nb:], _angles(prep.el, t0 + h)[nb:]
    for r, (dof, par) in enumerate(zip(prep.el.rub_dof, prep.el.rub_par)):
        n_blades = int(par[RUB_N])
        angles0 = first0[r] + 2.0 * np.pi * np.arange(n_blades) / n_blades
        angles1 = first1[r] + 2.0 * np.pi * np.arange(n_blades) / n_blades
        dx0, dy0, vx0, vy0 = _rub_relative(s0, n, dof, par)
        dx1, dy1, vx1, vy1 = _rub_relative(s1, n, dof, par)
        d0 = dx0 * np.cos(angles0) + dy0 * np.sin(angles0) - par[RUB_GAP]
        rate0 = vx0 * np.cos(angles0) + vy0 * np.sin(angles0)
        d1 = dx1 * np.cos(angles1) + dy1 * np.sin(angles1) - par[RUB_GAP]
        rate1 = vx1 * np.cos(angles1) + vy1 * np.sin(angles1)
        share = np.where(d0 < 0.0, d0 / np.where(d0 < 0.0, d0 - d1, 1.0), 0.0)
        onset = np.maximum(rate0 + share * (rate1 - rate0), par[RUB_VGRAZE])
        starts = (d1 > 0.0) & ~rub_contact[r, :n_blades]
        rub_onset[r, :n_blades] = np.where(starts, onset, rub_onset[r, :n_blades])
        rub_contact[r, :n_blades] = d1 > 0.0
