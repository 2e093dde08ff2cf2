"""Fixed-step time integration compiled with numba, for one run or an ensemble of runs
integrated together: classical RK4 (as the paper, Section 3.2) or the explicit
generalized-alpha method (``simulation.method``; docs/model.md section 13).

The state of member ``m`` is ``S[m] = [p, p']`` of a linear system with nonlinear forces on
a few coordinates::

    p'' = B f(s, t) - A s + a_const,    A = M^-1 [K | D],  B = M^-1 (force columns)

``f`` gathers the ball bearings, loose pedestals, blade rub and imbalance forces on the
boundary coordinates (physical DOFs; see :mod:`sim_core.reduction`).

Cost per step (the integrator is what every sweep point pays for):

- the linear part is applied over the contiguous columns of ``A``, four columns per pass, each
  over the rows of its structural component (:mod:`sim_core.linear_part`);
- every rotating angle is carried as ``(cos, sin)`` and advanced by rotation
  (:mod:`sim_core.angles`); it is evaluated exactly after every step that holds an output
  sample and for every step that reaches a knot of the speed profile, so force evaluations
  call no trigonometric function; the half-step rotations are evaluated with it, their growth
  once per segment of the profile, and on a segment where no angle accelerates not again at
  all (they are the same there); a sample evaluates the rubs' blade angles and forces alone
  (its rub channels);
- the gyroscopic terms of a varying speed are ``omega_L(t) M^-1 G_L + omega_H(t) M^-1 G_H``
  applied to their rotor's velocities on its rows (``LinearPart.G_T``, projected once); a
  constant profile folds them into ``A`` and carries none;
- every kernel that allocates nothing runs without numba's reference counting
  (:data:`sim_core.jit.inner_kernel`); :func:`advance` allocates the scratch; the state
  derivative and its force loops are inlined into each caller (:data:`sim_core.jit.inlined_kernel`);
- balls and blades are only visited when the relative displacement exceeds the clearance
  or gap (no ball or blade can touch otherwise).

Non-smooth events:

- a loose pedestal's damping force jumps where its deformation crosses an edge of the dead
  zone ``[0, delta_1]`` (eqs. 21-22); stepping across the jump loses the method's order (the
  default step moved the loose pedestal's 1X line by 17 % under halving).  A member's step
  whose end lies in another branch than its start is redone, for that member alone, in two
  parts that meet at the crossing, located by the root of the cubic Hermite interpolant of
  the deformation (:func:`sim_core.crossings.first_crossing`);
- blade contacts keep history: at the end of each step a blade that started to penetrate
  has its onset instant located inside the step by linear interpolation of its
  penetration, and the approach velocity at that instant is recorded for eqs. 27-28.

Output: the step follows the stability limit alone, not the sample rate.  A sample instant
inside a step gets the cubic Hermite interpolant of the positions and velocities at the step's
two ends (error O(h^4); :func:`_write_sample`), so no step is shortened to divide the sample
interval.  Inputs are named records (namedtuples of arrays, columns named in
:mod:`sim_core.forces`); the driver in :mod:`sim_core.simulate` calls :func:`advance` in
chunks so progress can be reported between chunks at no cost inside the loop.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from .forces import (LOOSE_DELTA_1, RUB_COS_PITCH, RUB_GAP, RUB_N, RUB_OFFX, RUB_OFFY, RUB_SIN_PITCH,
                     RUB_VGRAZE, ball_bearing_force_rotated, blade_penetration, blade_rub_force_rotated,
                     looseness_branch, looseness_force_in_branch)
from .angles import (KIN_ACCEL, KIN_SPEED, REACH, angle_phases, angle_rows, exact_stage_phases,
                     half_step_rotations, increment_rotations, kinematics_rows, next_knot, rotate, steady_segment)
from .crossings import first_crossing, release_branches
from .linear_part import accumulate_columns
from .jit import inlined_kernel, inner_kernel, kernel

ForceElements = namedtuple("ForceElements", [
    "bearing_dof", "bearing_col", "bearing_par",   # (nb,4) in_x in_y out_x out_y; par: BEARING_*
    "loose_dof", "loose_col", "loose_par",         # (nl,2) ped_x cas_x; par: LOOSE_*
    "rub_dof", "rub_col", "rub_par",               # (nr,4) disc_x disc_y cas_x cas_y; par: RUB_*
    "imb_col", "imb_par",                          # (ni,2) x y; par: IMB_*
    "angles",                                      # AngleTable: cages, blade 0, imbalances, rotors
])
#: what each member carries from step to step besides its state: blade onset velocity [m/s] and
#: flag (members, rubs, blades); the branch each loose pedestal is held in next to a located
#: crossing, -1 = from its deformation (members, loose pedestals); the generalized-alpha method's
#: acceleration [m/s^2] (members, n; NaN until evaluated; no columns for RK4)
ContactState = namedtuple("ContactState", ["onset", "touching", "loose_branch", "accel"])
#: ``n_steps`` steps of ``step`` [s] from ``t0`` [s] by ``method`` (METHOD_RK4, METHOD_ALPHA);
#: output sample j is the instant (j + 1) / ``sample_rate`` [s], ``next_sample`` the first after
#: t0, written to row j - ``first_row`` of the output (none before ``first_row``: the discarded start)
METHOD_RK4, METHOD_ALPHA = 0, 1
Schedule = namedtuple("Schedule", ["t0", "step", "n_steps", "sample_rate", "next_sample", "first_row", "method"],
                      defaults=(METHOD_RK4,))
#: explicit generalized-alpha (Hulbert & Chung 1996): spectral radius RHO_B where its
#: eigenvalues bifurcate (1 would keep every unresolved mode undamped, as leapfrog does; 0.3 damps
#: the 8.2 kHz contact mode the step cannot resolve, as RK4 does: docs/model.md section 13), its
#: parameters, and its stability limit |h omega| on an undamped mode
RHO_B = 0.3
ALPHA_M = (2.0 * RHO_B - 1.0) / (1.0 + RHO_B)
BETA = (5.0 - 3.0 * RHO_B) / ((1.0 + RHO_B) ** 2 * (2.0 - RHO_B))
GAMMA = 1.5 - ALPHA_M
ALPHA_STABILITY = math.sqrt(12.0 * (1.0 + RHO_B) ** 3 * (2.0 - RHO_B)
                            / (10.0 + 15.0 * RHO_B - RHO_B ** 2 + RHO_B ** 3 - RHO_B ** 4))
#: the output rows R (n_out, n), station channels = ``R @ p``, by their non-zero entries
#: (:func:`output_probes`): coordinate i's are ``R_weight[q]`` into channel ``R_channel[q]`` for
#: ``R_start[i] <= q < R_start[i + 1]``; divergence check: ``|S[m, i]| <= limit[i]``, ``limit`` the bound [m]
#: on the bounded coordinates and the largest float elsewhere (an infinite or NaN value fails it everywhere)
Probes = namedtuple("Probes", ["R_start", "R_channel", "R_weight", "n_out", "limit"])
#: the kernel's scratch: force columns, rub outputs and stage derivatives per member; the trial
#: and sampled steps' start states; angle phases of a step's stages, of a sample, of a split
#: step's stages, and the half-step rotations (:mod:`sim_core.angles`)
_Work = namedtuple("_Work", ["f", "rub_out", "k1", "k2", "k3", "k4", "tmp", "trial", "start", "phases",
                             "sample_phases", "split_phases", "rotations"])

# columns of imb_par and of the angle kinematics rows ``ph[a]`` the force loops read
IMB_ME = 0
#: angle rows after the force elements' ones: the LP and HP rotors (gyroscopic speeds)
ROTOR_ROWS = 2

STATUS_OK, STATUS_NONFINITE, STATUS_BOUND = 0, 1, 2
#: a member's step is split at most this often at dead-zone crossings (two pedestals or two edges)
MAX_SPLITS = 6


def output_probes(R, bound: float, bound_idx) -> Probes:
    """The :data:`Probes` of output rows R (n_out, n) and of the divergence check of the
    ``bound_idx`` coordinates against ``bound`` [m] (a state of 2n values).  A station channel
    reads a few coordinates (``loose_rub``: 72 of R's 1152 entries), so a sample adds the
    non-zero entries alone, each channel's in the order of its coordinates: the sums of the dense
    product, its zeros left out."""
    R_T = np.asarray(R, float).T
    coordinate, channel = np.nonzero(R_T)                   # by coordinate, then channel
    start = np.searchsorted(coordinate, np.arange(R_T.shape[0] + 1)).astype(np.int64)
    limit = np.full(2 * R_T.shape[0], np.finfo(float).max)
    limit[np.asarray(bound_idx, np.int64)] = bound
    return Probes(start, channel.astype(np.int64), np.ascontiguousarray(R_T[coordinate, channel]), R_T.shape[1],
                  limit)


def contact_state(members: int, el: ForceElements, coordinates: int = 0) -> ContactState:
    """No blade in contact, no loose pedestal held, no acceleration evaluated: the state at the
    start of a run (``coordinates``: n, for the generalized-alpha method)."""
    n_rub = el.rub_dof.shape[0]
    width = max([int(p[RUB_N]) for p in el.rub_par] + [1])
    return ContactState(np.zeros((members, max(n_rub, 1), width)),
                        np.zeros((members, max(n_rub, 1), width), dtype=np.bool_),
                        np.full((members, max(el.loose_dof.shape[0], 1)), -1, dtype=np.int64),
                        np.full((members, coordinates), np.nan))


@inner_kernel
def _member(contacts, m):
    return ContactState(contacts.onset[m], contacts.touching[m], contacts.loose_branch[m], contacts.accel[m])


@inner_kernel
def _rub_relative(s, n, dof, par):
    dx = s[dof[0]] - s[dof[2]] - par[RUB_OFFX]
    dy = s[dof[1]] - s[dof[3]] - par[RUB_OFFY]
    vx = s[n + dof[0]] - s[n + dof[2]]
    vy = s[n + dof[1]] - s[n + dof[3]]
    return dx, dy, vx, vy


@inner_kernel
def _rub_force(s, n, el, ph, contacts, r, rub_out):
    """Rub r's force (Fx, Fy) on its disc at state s, angle phases ``ph`` (the tip speed at
    that instant); ``rub_out[r] = (|N|, contacts)``."""
    par = el.rub_par[r]
    a = el.bearing_dof.shape[0] + r
    fx, fy, nx, ny, count = blade_rub_force_rotated(
        _rub_relative(s, n, el.rub_dof[r], par), ph[a, 0], ph[a, 1], ph[a, KIN_SPEED], par,
        contacts.onset[r], contacts.touching[r])
    rub_out[r, 0] = math.sqrt(nx * nx + ny * ny)
    rub_out[r, 1] = count
    return fx, fy


@inlined_kernel
def nonlinear_forces(s, n, el, ph, contacts, f, rub_out):
    """Fill ``f`` (force columns) of one member at state s and angle phases ``ph``;
    ``rub_out[r] = (|N|, contacts)``; ``contacts``: that member's :data:`ContactState` rows."""
    f[:] = 0.0
    nb = el.bearing_dof.shape[0]
    nr = el.rub_dof.shape[0]
    for b in range(nb):
        dof = el.bearing_dof[b]
        col = el.bearing_col[b]
        fx, fy = ball_bearing_force_rotated(s[dof[0]] - s[dof[2]], s[dof[1]] - s[dof[3]], ph[b, 0], ph[b, 1],
                                            el.bearing_par[b])
        f[col[0]] -= fx
        f[col[1]] -= fy
        f[col[2]] += fx
        f[col[3]] += fy
    for k in range(el.loose_dof.shape[0]):
        dof = el.loose_dof[k]
        col = el.loose_col[k]
        par = el.loose_par[k]
        d = s[dof[0]] - s[dof[1]]
        branch = contacts.loose_branch[k]
        F = looseness_force_in_branch(d, s[n + dof[0]] - s[n + dof[1]], par,
                                      branch if branch >= 0 else looseness_branch(d, par[LOOSE_DELTA_1]))
        f[col[0]] -= F
        f[col[1]] += F
    for r in range(nr):
        col = el.rub_col[r]
        fx, fy = _rub_force(s, n, el, ph, contacts, r, rub_out)
        f[col[0]] += fx
        f[col[1]] += fy
        f[col[2]] -= fx
        f[col[3]] -= fy
    for k in range(el.imb_col.shape[0]):
        col = el.imb_col[k]
        a = nb + nr + k
        w = ph[a, KIN_SPEED]
        me = el.imb_par[k, IMB_ME]
        amp = me * w * w
        tangential = me * ph[a, KIN_ACCEL]
        # docs/model.md section 17: m e (w^2 cos + alpha sin, w^2 sin - alpha cos)
        f[col[0]] += amp * ph[a, 0] + tangential * ph[a, 1]
        f[col[1]] += amp * ph[a, 1] - tangential * ph[a, 0]


@inlined_kernel
def _derivative(S, lin, el, ph, contacts, f, rub_out, dS):
    """``dS[m] = [p', B f - A s + a_const]`` of every member at angle phases ``ph``: each
    member's sums are the single run's, in its order (an ensemble's member 1 is the single
    run); the linear part's columns are read once for all members (:mod:`sim_core.linear_part`)."""
    n = lin.A_T.shape[1]
    rotors = ph.shape[0] - lin.G_T.shape[0]
    for m in range(S.shape[0]):
        s, d = S[m], dS[m]
        nonlinear_forces(s, n, el, ph, _member(contacts, m), f[m], rub_out[m])
        for i in range(n):
            d[i] = s[n + i]
            d[n + i] = lin.a_const[i]
    accumulate_columns(lin.A_T, S, -1.0, dS, n, lin.A_rows)
    accumulate_columns(lin.B_T, f, 1.0, dS, n, lin.B_rows)
    for r in range(lin.G_T.shape[0]):          # varying speeds only: the rotor's velocities' columns
        first, end = lin.G_cols[r, 0], lin.G_cols[r, 1]
        accumulate_columns(lin.G_T[r, first:end], S[:, n + first:n + end], -ph[rotors + r, KIN_SPEED], dS, n,
                           lin.G_rows[r])


@kernel
def state_derivative(t, S, lin, el, contacts, f, rub_out, dS):
    """``dS[m] = [p', B f - A s + a_const]`` of every member at time t; ``f[m]`` gets the
    force columns and ``rub_out[m, r] = (|N|, contacts)``."""
    ph = np.empty((kinematics_rows(el.angles), 4))
    angle_phases(el.angles, t, ph)
    _derivative_call(S, lin, el, ph, contacts, f, rub_out, dS)


@inner_kernel
def _derivative_call(S, lin, el, ph, contacts, f, rub_out, dS):
    """:func:`_derivative` called, not inlined, from a kernel with reference counting: inlined
    there, the views it takes of its records (:func:`_member`) would be counted down once too
    often (the process aborts)."""
    _derivative(S, lin, el, ph, contacts, f, rub_out, dS)


@inner_kernel
def _copy(source, target):
    """``target[:] = source`` of 2-D arrays that do not overlap (numba's slice assignment
    allocates for the overlapping case, which an inner kernel cannot)."""
    for m in range(source.shape[0]):
        for i in range(source.shape[1]):
            target[m, i] = source[m, i]


@inner_kernel
def _stage_state(S, factor, K, out):
    """``out = S + factor K`` row by row (1-D views vectorise)."""
    for m in range(S.shape[0]):
        s, k, o = S[m], K[m], out[m]
        for i in range(s.shape[0]):
            o[i] = s[i] + factor * k[i]


@inner_kernel
def _rk4(S, h, lin, el, ph3, contacts, work, out):
    """One classical RK4 step of every member; ``ph3`` = angle phases at t, t + h/2, t + h."""
    _derivative(S, lin, el, ph3[0], contacts, work.f, work.rub_out, work.k1)
    _stage_state(S, 0.5 * h, work.k1, work.tmp)
    _derivative(work.tmp, lin, el, ph3[1], contacts, work.f, work.rub_out, work.k2)
    _stage_state(S, 0.5 * h, work.k2, work.tmp)
    _derivative(work.tmp, lin, el, ph3[1], contacts, work.f, work.rub_out, work.k3)
    _stage_state(S, h, work.k3, work.tmp)
    _derivative(work.tmp, lin, el, ph3[2], contacts, work.f, work.rub_out, work.k4)
    w = h / 6.0
    for m in range(S.shape[0]):
        s, o = S[m], out[m]
        k1, k2, k3, k4 = work.k1[m], work.k2[m], work.k3[m], work.k4[m]
        for i in range(s.shape[0]):
            o[i] = s[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@inner_kernel
def _explicit_alpha(S, h, lin, el, ph3, contacts, work, out):
    """One explicit generalized-alpha step of every member (Hulbert & Chung 1996; docs/model.md
    section 13): the acceleration ``f`` at the step's start state, then with the carried
    acceleration ``a0`` (``contacts.accel``)::

        a1 = (f - ALPHA_M a0) / (1 - ALPHA_M)
        p1 = p + h v + h^2 ((1/2 - BETA) a0 + BETA a1),   v1 = v + h ((1 - GAMMA) a0 + GAMMA a1)

    One force evaluation per step, at the start's own velocity.  ``work.k1[m, n:]`` gets ``a1``,
    carried once the step is taken."""
    n = S.shape[1] // 2
    _derivative(S, lin, el, ph3[0], contacts, work.f, work.rub_out, work.k1)
    for m in range(S.shape[0]):
        s, o, a_carried, k = S[m], out[m], contacts.accel[m], work.k1[m]
        for i in range(n):
            a0 = a_carried[i]
            a1 = (k[n + i] - ALPHA_M * a0) / (1.0 - ALPHA_M)
            o[i] = s[i] + h * s[n + i] + h * h * ((0.5 - BETA) * a0 + BETA * a1)
            o[n + i] = s[n + i] + h * ((1.0 - GAMMA) * a0 + GAMMA * a1)
            k[n + i] = a1


@inner_kernel
def _step(S, h, lin, el, ph3, contacts, work, method, out):
    """One step of every member by ``method``; ``ph3`` = angle phases at t, t + h/2, t + h."""
    if method == METHOD_ALPHA:
        _explicit_alpha(S, h, lin, el, ph3, contacts, work, out)
    else:
        _rk4(S, h, lin, el, ph3, contacts, work, out)


@inner_kernel
def _carry_acceleration(contacts, work, method):
    """Generalized-alpha: the acceleration of the step just taken is carried to the next."""
    if method != METHOD_RK4:
        n = contacts.accel.shape[1]
        for m in range(contacts.accel.shape[0]):
            for i in range(n):
                contacts.accel[m, i] = work.k1[m, n + i]


@inner_kernel
def _start_acceleration(S, lin, el, ph, contacts, work):
    """Generalized-alpha: start from the physical acceleration at S (angle phases ``ph``), as at
    a run's start and after a dead-zone crossing, where the damping force jumps."""
    _derivative(S, lin, el, ph, contacts, work.f, work.rub_out, work.k1)
    _carry_acceleration(contacts, work, METHOD_ALPHA)


@inner_kernel
def update_contacts(S0, S1, el, ph0, ph1, contacts):
    """Blade contact bookkeeping of every member after a step from S0 (angle phases ``ph0``)
    to S1 (``ph1``)."""
    n = S0.shape[1] // 2
    nb = el.bearing_dof.shape[0]
    for m in range(S0.shape[0]):
        for r in range(el.rub_dof.shape[0]):
            par = el.rub_par[r]
            dof = el.rub_dof[r]
            touching = contacts.touching[m, r]
            onset = contacts.onset[m, r]
            gap = par[RUB_GAP]
            dx1, dy1, vx1, vy1 = _rub_relative(S1[m], n, dof, par)
            n_blades = int(par[RUB_N])
            if dx1 * dx1 + dy1 * dy1 <= gap * gap:           # no blade penetrates
                touching[:n_blades] = False
                continue
            dx0, dy0, vx0, vy0 = _rub_relative(S0[m], n, dof, par)
            a = nb + r
            c0, s0 = ph0[a, 0], ph0[a, 1]
            c1, s1 = ph1[a, 0], ph1[a, 1]
            cp, sp = par[RUB_COS_PITCH], par[RUB_SIN_PITCH]
            for i in range(n_blades):
                d1, rate1 = blade_penetration(dx1, dy1, vx1, vy1, c1, s1, gap)
                if d1 <= 0.0:
                    touching[i] = False
                elif not touching[i]:
                    d0, rate0 = blade_penetration(dx0, dy0, vx0, vy0, c0, s0, gap)
                    share = d0 / (d0 - d1) if d0 < 0.0 else 0.0      # onset inside the step
                    onset[i] = max(rate0 + share * (rate1 - rate0), par[RUB_VGRAZE])
                    touching[i] = True
                c0, s0 = c0 * cp - s0 * sp, s0 * cp + c0 * sp
                c1, s1 = c1 * cp - s1 * sp, s1 * cp + c1 * sp


@inner_kernel
def _split_step(S, span, crossing, lin, el, contacts, work, method, trial):
    """Redo the step ``span = (t, h)`` of S in parts that end at each dead-zone crossing, the
    first given by ``crossing`` (:func:`sim_core.crossings.first_crossing`); S gets the state
    at t + h.

    On each side of a crossing the pedestal is held in that side's branch: the part's end
    point lies on the edge, where the deformation alone would pick either branch.  The
    generalized-alpha method starts again at the crossing, from the acceleration there in the
    new branch (the damping force jumps), as it starts a run.
    """
    t, h = span
    ph3 = work.split_phases
    t_end = t + h
    for _ in range(MAX_SPLITS):
        share, m, k, before, after = crossing
        part = share * (t_end - t)
        contacts.loose_branch[m, k] = before
        exact_stage_phases(el.angles, t, part, ph3)
        _step(S, part, lin, el, ph3, contacts, work, method, trial)
        update_contacts(S, trial, el, ph3[0], ph3[2], contacts)
        _copy(trial, S)
        contacts.loose_branch[m, k] = after
        if method != METHOD_RK4:
            _start_acceleration(S, lin, el, ph3[2], contacts, work)
        t += part
        exact_stage_phases(el.angles, t, t_end - t, ph3)
        _step(S, t_end - t, lin, el, ph3, contacts, work, method, trial)
        crossing = first_crossing(S, trial, t_end - t, el, contacts)
        if crossing[0] >= 1.0:
            break
    update_contacts(S, trial, el, ph3[0], ph3[2], contacts)
    _carry_acceleration(contacts, work, method)
    _copy(trial, S)
    release_branches(S, el, contacts)


@inner_kernel
def _accept(S, trial, el, ph3, contacts, work, method):
    """Take the step S -> trial of every member: blade bookkeeping, the carried acceleration,
    then release held branches."""
    if el.rub_dof.shape[0] > 0:
        update_contacts(S, trial, el, ph3[0], ph3[2], contacts)
    _carry_acceleration(contacts, work, method)
    _copy(trial, S)
    if el.loose_dof.shape[0] > 0:
        release_branches(S, el, contacts)


@inner_kernel
def _member_rows(contacts, work, m):
    """Member m's rows of the contact state and the work arrays, as one-member records."""
    rows = ContactState(contacts.onset[m:m + 1], contacts.touching[m:m + 1], contacts.loose_branch[m:m + 1],
                        contacts.accel[m:m + 1])
    return rows, _Work(work.f[m:m + 1], work.rub_out[m:m + 1], work.k1[m:m + 1], work.k2[m:m + 1],
                       work.k3[m:m + 1], work.k4[m:m + 1], work.tmp[m:m + 1], work.trial[m:m + 1],
                       work.start[m:m + 1], work.phases, work.sample_phases, work.split_phases, work.rotations)


@inner_kernel
def _split_members(S, span, crossing, lin, el, ph3, contacts, work, method, trial):
    """Finish the step ``span = (t, h)`` (``crossing``: the first of any member) member by member:
    one whose pedestal crosses a dead-zone edge is redone alone (:func:`_split_step`), as on its
    own; the others take their trial step.  A single run is split at once (its one-member
    records would cost it 10 %)."""
    if S.shape[0] == 1:
        _split_step(S, span, crossing, lin, el, contacts, work, method, trial)
        return
    for m in range(S.shape[0]):
        rows, member_work = _member_rows(contacts, work, m)
        S_m, trial_m = S[m:m + 1], trial[m:m + 1]
        crossing = first_crossing(S_m, trial_m, span[1], el, rows)
        if crossing[0] < 1.0:
            _split_step(S_m, span, crossing, lin, el, rows, member_work, method, trial_m)
        else:
            _accept(S_m, trial_m, el, ph3, rows, member_work, method)


@inner_kernel
def _diverged(S, probes):
    """(status, member, coordinate index) of the first member with a non-finite state or a
    bounded coordinate beyond its bound (``Probes.limit``); STATUS_OK if none."""
    limit = probes.limit
    for m in range(S.shape[0]):
        x = S[m]
        # one pass of a flag or-ed without an early exit vectorises, a branch per value does not;
        # NaN fails the comparison, as an infinite value does against the largest float
        failed = False
        for i in range(x.shape[0]):
            failed |= not abs(x[i]) <= limit[i]
        if failed:                          # rare: which value, and why
            for i in range(x.shape[0]):
                if not math.isfinite(x[i]):
                    return STATUS_NONFINITE, m, i
            for i in range(x.shape[0]):
                if abs(x[i]) > limit[i]:
                    return STATUS_BOUND, m, i
    return STATUS_OK, 0, -1


@inner_kernel
def _write_sample(S0, S1, h, tau, theta, el, contacts, probes, ph, work, out, row):
    """Row ``row`` of ``out[m]``: member m's station channels, then (|N|, contacts) of each rub,
    at the instant tau [s], the share ``theta`` of the step S0 -> S1 of h [s].  The state there
    is the cubic Hermite interpolant of the ends' positions and velocities (the velocities
    its derivative): at theta = 1 exactly S1."""
    n = S0.shape[1] // 2
    t2, t3 = theta * theta, theta * theta * theta
    p0w, v0w, p1w, v1w = 2 * t3 - 3 * t2 + 1.0, (t3 - 2 * t2 + theta) * h, 3 * t2 - 2 * t3, (t3 - t2) * h
    dpw, dv0w, dv1w = 6 * (t2 - theta) / h, 3 * t2 - 4 * theta + 1.0, 3 * t2 - 2 * theta
    s = work.tmp
    for m in range(S0.shape[0]):
        for i in range(n):
            p0, p1, v0, v1 = S0[m, i], S1[m, i], S0[m, n + i], S1[m, n + i]
            s[m, i] = p0w * p0 + v0w * v0 + p1w * p1 + v1w * v1
            s[m, n + i] = dpw * (p0 - p1) + dv0w * v0 + dv1w * v1
    n_out = probes.n_out
    for m in range(S0.shape[0]):
        channels = out[m, row]
        channels[:n_out] = 0.0
        for i in range(n):
            pi = s[m, i]
            for q in range(probes.R_start[i], probes.R_start[i + 1]):
                channels[probes.R_channel[q]] += probes.R_weight[q] * pi
    nr = el.rub_dof.shape[0]
    if nr > 0:
        nb = el.bearing_dof.shape[0]
        angle_rows(el.angles, tau, ph, nb, nb + nr)         # the rubs' blade angles alone
        for m in range(S0.shape[0]):
            for r in range(nr):
                _rub_force(s[m], n, el, ph, _member(contacts, m), r, work.rub_out[m])
                out[m, row, n_out + 2 * r] = work.rub_out[m, r, 0]
                out[m, row, n_out + 2 * r + 1] = work.rub_out[m, r, 1]


@kernel
def scratch(S, lin, el):
    """The kernel's scratch (:data:`_Work`) for the members of S."""
    members, m2 = S.shape
    na = kinematics_rows(el.angles)
    return _Work(np.zeros((members, lin.B_T.shape[0])), np.zeros((members, max(el.rub_dof.shape[0], 1), 2)),
                 np.empty((members, m2)), np.empty((members, m2)), np.empty((members, m2)), np.empty((members, m2)),
                 np.empty((members, m2)), np.empty((members, m2)), np.empty((members, m2)),
                 np.empty((3, na, 4)), np.empty((na, 4)), np.empty((3, na, 4)), np.empty((na, 4)))


@kernel
def advance(S, schedule, lin, el, contacts, probes, out):
    """Integrate ``n_steps`` steps of every member from (t0, S) in place and write the
    output samples inside them (:data:`Schedule`, :func:`_write_sample`) until ``out`` is full.

    Returns (status, next sample, steps taken, member, coordinate index); the status flags a
    non-finite state or a displacement of a bounded coordinate beyond its bound, looked
    for after every step that holds a sample and after the last.  This call allocates the
    scratch; the steps run in :func:`_integrate`, an inner kernel.
    """
    m2 = S.shape[1]
    work = scratch(S, lin, el)
    method = schedule.method
    if method != METHOD_RK4 and contacts.accel.shape[1] != m2 // 2:
        raise ValueError("the generalized-alpha method needs contact_state(members, el, coordinates)")
    if method != METHOD_RK4 and np.isnan(contacts.accel[:, 0]).any():      # the run's first call
        angle_phases(el.angles, schedule.t0, work.sample_phases)
        _start_acceleration(S, lin, el, work.sample_phases, contacts, work)
    return _integrate(S, schedule, lin, el, contacts, probes, work, out)


@inner_kernel
def _integrate(S, schedule, lin, el, contacts, probes, work, out):
    """The steps of :func:`advance`, with its scratch ``work``."""
    t0, h, n_steps, fs, j, first_row, method = schedule
    nl = el.loose_dof.shape[0]
    trial, start, ph3, ph, rot = work.trial, work.start, work.phases, work.sample_phases, work.rotations
    end = first_row + out.shape[1]
    tau = (j + 1) / fs
    exact = True
    knot = next_knot(el.angles, t0)
    # rotations_kept: the rotations hold this segment's growth (columns 2-3), and on a steady
    # segment its increments too
    steady, rotations_kept = steady_segment(el.angles, t0), False
    for i in range(n_steps):
        t = t0 + i * h
        reach = t + h * REACH
        if exact:
            angle_phases(el.angles, t, ph3[0])
            if not rotations_kept:
                half_step_rotations(ph3[0], h, rot)
                rotations_kept = True
            elif not steady:
                increment_rotations(ph3[0], h, rot)
            exact = False
        sampled = j < end and tau <= reach
        if sampled:
            _copy(S, start)
        if knot <= reach:
            # the step reaches a knot, where the acceleration changes: exact stage angles,
            # then the rotations of the next segment
            exact_stage_phases(el.angles, t, h, ph3)
            half_step_rotations(ph3[2], h, rot)
            _step(S, h, lin, el, ph3, contacts, work, method, trial)
            knot = next_knot(el.angles, reach)
            steady = steady_segment(el.angles, reach)
        else:
            rotate(ph3[0], rot, 0.5 * h, ph3[1])
            rotate(ph3[1], rot, 0.5 * h, ph3[2])
            _step(S, h, lin, el, ph3, contacts, work, method, trial)
        crossing = first_crossing(S, trial, h, el, contacts) if nl > 0 else (1.0, 0, 0, 0, 0)
        if crossing[0] < 1.0:
            _split_members(S, (t, h), crossing, lin, el, ph3, contacts, work, method, trial)
        else:
            _accept(S, trial, el, ph3, contacts, work, method)
        _copy(ph3[2], ph3[0])
        if sampled or i == n_steps - 1:
            status, member, idx = _diverged(S, probes)
            if status != STATUS_OK:
                return status, j, i + 1, member, idx
        if sampled:
            while j < end and tau <= reach:
                if j >= first_row:
                    _write_sample(start, S, h, tau, (tau - t) / h, el, contacts, probes, ph, work, out, j - first_row)
                j += 1
                tau = (j + 1) / fs
            exact = True
    return STATUS_OK, j, n_steps, 0, -1
