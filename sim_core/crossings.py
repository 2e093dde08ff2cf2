"""Looseness dead-zone crossings inside a step (docs/model.md section 13).

A loose pedestal's damping force jumps where its deformation crosses an edge of the dead zone
``[0, delta_1]`` (eqs. 21-22).  The integrator redoes a step that crosses one in parts that
meet at the crossing: here the crossing is located, as the root of the cubic Hermite
interpolant of the deformation from the step's end states, and the branch a pedestal is held
in on either side of it is released once the deformation alone gives that branch.
"""

from __future__ import annotations

from .forces import LOOSE_DELTA_1, looseness_branch
from .jit import inner_kernel

#: shortest first part of a split step, as a share of the step
MIN_SPLIT_SHARE = 1e-9


@inner_kernel
def hermite_root(g0, g1, m0, m1):
    """Root in [0, 1] of the cubic Hermite interpolant with values g0, g1 (opposite signs or
    zero) and end slopes m0, m1 (per unit of the interval), by bisection to ~1e-9."""
    if g0 == 0.0:
        return 0.0
    lo, hi = 0.0, 1.0
    for _ in range(30):
        x = 0.5 * (lo + hi)
        x2 = x * x
        x3 = x2 * x
        g = (2 * x3 - 3 * x2 + 1) * g0 + (x3 - 2 * x2 + x) * m0 + (-2 * x3 + 3 * x2) * g1 + (x3 - x2) * m1
        if (g > 0.0) == (g0 > 0.0):
            lo = x
        else:
            hi = x
    return 0.5 * (lo + hi)


@inner_kernel
def first_crossing(S0, S1, h, el, contacts):
    """The first crossing of a dead-zone edge by a loose pedestal of any member inside the
    step S0 -> S1: (share of the step in (0, 1], member, pedestal, branch before, branch
    after); share 1.0 if none."""
    n = S0.shape[1] // 2
    first = (1.0, 0, 0, 0, 0)
    for m in range(S0.shape[0]):
        for k in range(el.loose_dof.shape[0]):
            i, j = el.loose_dof[k, 0], el.loose_dof[k, 1]
            delta_1 = el.loose_par[k, LOOSE_DELTA_1]
            d0 = S0[m, i] - S0[m, j]
            d1 = S1[m, i] - S1[m, j]
            held = contacts.loose_branch[m, k]
            b0 = held if held >= 0 else looseness_branch(d0, delta_1)
            b1 = looseness_branch(d1, delta_1)
            if b0 == b1:
                continue
            upward = b1 > b0
            edge = 0.0 if (b0 == 0 or (b0 == 1 and not upward)) else delta_1
            share = hermite_root(d0 - edge, d1 - edge, h * (S0[m, n + i] - S0[m, n + j]),
                                  h * (S1[m, n + i] - S1[m, n + j]))
            if share < first[0]:
                after = b0 + 1 if upward else b0 - 1
                if after == 1 and delta_1 <= 0.0:                # no dead zone to stop in
                    after = b1
                first = (max(share, MIN_SPLIT_SHARE), m, k, b0, after)
    return first


@inner_kernel
def release_branches(S, el, contacts):
    """Stop holding a loose pedestal in a branch once its deformation is inside that branch."""
    for m in range(S.shape[0]):
        for k in range(el.loose_dof.shape[0]):
            held = contacts.loose_branch[m, k]
            if held >= 0:
                d = S[m, el.loose_dof[k, 0]] - S[m, el.loose_dof[k, 1]]
                if looseness_branch(d, el.loose_par[k, LOOSE_DELTA_1]) == held:
                    contacts.loose_branch[m, k] = -1
