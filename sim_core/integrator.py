"""Fixed-step classical RK4 (as the paper, Section 3.2) compiled with numba.

The state is ``s = [p, p']`` of a linear system with nonlinear forces on a few coordinates::

    p'' = B f(s, t) - A s + a_const,    A = M^-1 [K | D],  B = M^-1 (force columns)

``f`` gathers the ball bearings, loose pedestals, blade rub and imbalance forces on the
boundary coordinates (physical DOFs; see :mod:`sim_core.reduction`).  Blade contacts keep
history: at the end of each step a blade that started to penetrate has its onset instant
located inside the step by linear interpolation of its penetration, and the approach
velocity at that instant is recorded for eqs. 27-28.

Everything in the loop is typed arrays packed in two named tuples (``LinearPart`` and
``ForceElements``); the driver in :mod:`sim_core.simulate` calls :func:`advance` in
chunks so progress can be reported between chunks at no cost inside the loop.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from .forces import ball_bearing_force, blade_penetration, blade_rub_force, looseness_force
from .jit import kernel

LinearPart = namedtuple("LinearPart", ["A", "B", "a_const"])
ForceElements = namedtuple("ForceElements", [
    "bearing_dof", "bearing_col", "bearing_par",   # (nb,4) in_x in_y out_x out_y; par: cage, N, r0, Cb
    "loose_dof", "loose_col", "loose_par",         # (nl,2) ped_x cas_x; par: k_p1 c_p1 k_p2 c_p2 delta_1
    "rub_dof", "rub_col", "rub_par",               # (nr,4) disc_x disc_y cas_x cas_y; par: see RUB_*
    "imb_col", "imb_par",                          # (ni,2) x y; par: omega, m e, phase
])

# columns of rub_par
RUB_OMEGA, RUB_N, RUB_GAP, RUB_K, RUB_MU, RUB_E, RUB_TIP, RUB_VGRAZE, RUB_OFFX, RUB_OFFY = range(10)

STATUS_OK, STATUS_NONFINITE, STATUS_BOUND = 0, 1, 2


@kernel
def _rub_relative(s, n, el, r):
    dof = el.rub_dof[r]
    par = el.rub_par[r]
    dx = s[dof[0]] - s[dof[2]] - par[RUB_OFFX]
    dy = s[dof[1]] - s[dof[3]] - par[RUB_OFFY]
    vx = s[n + dof[0]] - s[n + dof[2]]
    vy = s[n + dof[1]] - s[n + dof[3]]
    return dx, dy, vx, vy


@kernel
def nonlinear_forces(t, s, n, el, rub_onset, rub_contact, f, rub_out):
    """Fill ``f`` (force columns) at time t and state s; ``rub_out[r] = (|N|, contacts)``."""
    f[:] = 0.0
    for b in range(el.bearing_dof.shape[0]):
        dof = el.bearing_dof[b]
        col = el.bearing_col[b]
        par = el.bearing_par[b]
        fx, fy = ball_bearing_force(s[dof[0]] - s[dof[2]], s[dof[1]] - s[dof[3]], par[0] * t,
                                    int(par[1]), par[2], par[3])
        f[col[0]] -= fx
        f[col[1]] -= fy
        f[col[2]] += fx
        f[col[3]] += fy
    for k in range(el.loose_dof.shape[0]):
        dof = el.loose_dof[k]
        col = el.loose_col[k]
        par = el.loose_par[k]
        F = looseness_force(s[dof[0]] - s[dof[1]], s[n + dof[0]] - s[n + dof[1]],
                            par[0], par[1], par[2], par[3], par[4])
        f[col[0]] -= F
        f[col[1]] += F
    for r in range(el.rub_dof.shape[0]):
        col = el.rub_col[r]
        par = el.rub_par[r]
        dx, dy, vx, vy = _rub_relative(s, n, el, r)
        fx, fy, nx, ny, count = blade_rub_force(
            dx, dy, vx, vy, par[RUB_OMEGA] * t, par[RUB_OMEGA], int(par[RUB_N]), par[RUB_GAP],
            par[RUB_K], par[RUB_MU], par[RUB_E], par[RUB_TIP], par[RUB_VGRAZE],
            rub_onset[r], rub_contact[r])
        f[col[0]] += fx
        f[col[1]] += fy
        f[col[2]] -= fx
        f[col[3]] -= fy
        rub_out[r, 0] = math.sqrt(nx * nx + ny * ny)
        rub_out[r, 1] = count
    for k in range(el.imb_col.shape[0]):
        col = el.imb_col[k]
        w, me, phase = el.imb_par[k, 0], el.imb_par[k, 1], el.imb_par[k, 2]
        amp = me * w * w
        f[col[0]] += amp * math.cos(w * t + phase)
        f[col[1]] += amp * math.sin(w * t + phase)


@kernel
def state_derivative(t, s, lin, el, rub_onset, rub_contact, f, rub_out, ds):
    """ds = [p', B f - A s + a_const]."""
    n = lin.A.shape[0]
    nonlinear_forces(t, s, n, el, rub_onset, rub_contact, f, rub_out)
    A = lin.A
    B = lin.B
    for i in range(n):
        acc = lin.a_const[i]
        for j in range(2 * n):
            acc -= A[i, j] * s[j]
        for j in range(f.shape[0]):
            acc += B[i, j] * f[j]
        ds[i] = s[n + i]
        ds[n + i] = acc


@kernel
def _update_contacts(t0, h, s0, s1, n, el, rub_onset, rub_contact):
    """Blade contact bookkeeping after a step from (t0, s0) to (t0 + h, s1)."""
    for r in range(el.rub_dof.shape[0]):
        par = el.rub_par[r]
        n_blades = int(par[RUB_N])
        pitch = 2.0 * math.pi / n_blades
        dx0, dy0, vx0, vy0 = _rub_relative(s0, n, el, r)
        dx1, dy1, vx1, vy1 = _rub_relative(s1, n, el, r)
        for i in range(n_blades):
            d1, rate1 = blade_penetration(dx1, dy1, vx1, vy1, par[RUB_OMEGA] * (t0 + h) + i * pitch,
                                          par[RUB_GAP])
            if d1 <= 0.0:
                rub_contact[r, i] = False
            elif not rub_contact[r, i]:
                d0, rate0 = blade_penetration(dx0, dy0, vx0, vy0, par[RUB_OMEGA] * t0 + i * pitch,
                                              par[RUB_GAP])
                share = d0 / (d0 - d1) if d0 < 0.0 else 0.0      # onset inside the step
                rub_onset[r, i] = max(rate0 + share * (rate1 - rate0), par[RUB_VGRAZE])
                rub_contact[r, i] = True


@kernel
def advance(s, t0, h, n_samples, steps_per_sample, lin, el, rub_onset, rub_contact, R,
            bound, bound_idx, out):
    """Integrate ``n_samples * steps_per_sample`` RK4 steps from (t0, s) in place.

    After every ``steps_per_sample`` steps row k of ``out`` gets ``R @ p`` followed by
    (|N|, contacts) of each rub.  Returns (status, sample index, coordinate index); the
    status flags a non-finite state or a displacement of a ``bound_idx`` coordinate beyond
    ``bound``.
    """
    n = lin.A.shape[0]
    m = 2 * n
    nf = lin.B.shape[1]
    nr = el.rub_dof.shape[0]
    f = np.zeros(nf)
    rub_out = np.zeros((max(nr, 1), 2))
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    tmp = np.empty(m)
    s_old = np.empty(m)
    t = t0
    n_out = R.shape[0]
    for k in range(n_samples):
        for _ in range(steps_per_sample):
            s_old[:] = s
            state_derivative(t, s, lin, el, rub_onset, rub_contact, f, rub_out, k1)
            for i in range(m):
                tmp[i] = s[i] + 0.5 * h * k1[i]
            state_derivative(t + 0.5 * h, tmp, lin, el, rub_onset, rub_contact, f, rub_out, k2)
            for i in range(m):
                tmp[i] = s[i] + 0.5 * h * k2[i]
            state_derivative(t + 0.5 * h, tmp, lin, el, rub_onset, rub_contact, f, rub_out, k3)
            for i in range(m):
                tmp[i] = s[i] + h * k3[i]
            state_derivative(t + h, tmp, lin, el, rub_onset, rub_contact, f, rub_out, k4)
            for i in range(m):
                s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if nr > 0:
                _update_contacts(t, h, s_old, s, n, el, rub_onset, rub_contact)
            t += h
        for i in range(m):
            if not math.isfinite(s[i]):
                return STATUS_NONFINITE, k, i
        for i in bound_idx:
            if abs(s[i]) > bound:
                return STATUS_BOUND, k, i
        for j in range(n_out):
            acc = 0.0
            for i in range(n):
                acc += R[j, i] * s[i]
            out[k, j] = acc
        if nr > 0:
            nonlinear_forces(t, s, n, el, rub_onset, rub_contact, f, rub_out)
            for r in range(nr):
                out[k, n_out + 2 * r] = rub_out[r, 0]
                out[k, n_out + 2 * r + 1] = rub_out[r, 1]
    return STATUS_OK, n_samples, -1
