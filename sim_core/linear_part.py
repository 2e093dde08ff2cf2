"""The linear part of the state derivative in the kernel's layout, and its products.

``p'' = B f - A s + a_const`` (:mod:`sim_core.integrator`): ``A`` and ``B`` are stored
transposed, so that each column is contiguous and the update ``acc -= A[:, j] s_j`` over the
columns vectorises (4.5x faster than row dot products, whose strict summation order does not),
four columns per pass, for every ensemble member in one pass.  The gyroscopic terms of a
varying speed touch only their rotor's coordinates and are applied where they are not zero.
``A`` itself is block-sparse (1172 of its 4608 entries are not zero), but products that skip
its zeros were measured three ways and none made the step faster (docs/model.md section 13):
the passes and the rows' loads and stores bound this loop, not the zeros."""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from .jit import inner_kernel

#: the linear part: ``A_T = A.T`` (2n, n), ``B_T = B.T`` (force columns, n), ``a_const`` (n);
#: ``G_T[r] = (M^-1 G_r).T`` (n, n) per rotor LP, HP of a varying speed (none at constant speed,
#: where ``A`` holds them), and where its entries are not zero (:func:`accumulate_support`): per
#: rotor the rows ``G_rows[r, :G_row_count[r]]`` and the first columns of the passes
#: ``G_passes[r, :G_pass_count[r]]``
LinearPart = namedtuple("LinearPart", ["A_T", "B_T", "a_const", "G_T", "G_rows", "G_row_count", "G_passes",
                                       "G_pass_count"])


def linear_part(A: np.ndarray, B: np.ndarray, a_const: np.ndarray, gyro=()) -> LinearPart:
    """The kernel's layout of ``A`` (n, 2n), ``B`` (n, n_forces), ``a_const`` (n) and the
    per-unit-speed gyroscopic accelerations ``gyro`` = (M^-1 G_L, M^-1 G_H) (n, n) of a
    varying speed (empty: folded into A)."""
    n = np.asarray(A).shape[0]
    G_T = np.ascontiguousarray(np.array([np.asarray(G, float).T for G in gyro]).reshape(len(gyro), n, n))
    rows, passes = np.zeros((len(gyro), n), np.int64), np.zeros((len(gyro), n), np.int64)
    row_count, pass_count = np.zeros(len(gyro), np.int64), np.zeros(len(gyro), np.int64)
    full = 4 * (n // 4)
    for r, columns in enumerate(G_T):           # one rotor's gyroscopic terms touch its own coordinates
        nonzero = columns != 0.0
        row_list = np.flatnonzero(nonzero.any(axis=0))
        starts = [j for j in range(0, full, 4) if nonzero[j:j + 4].any()]
        pass_list = starts + [j for j in range(full, n) if nonzero[j].any()]
        rows[r, :len(row_list)], passes[r, :len(pass_list)] = row_list, pass_list
        row_count[r], pass_count[r] = len(row_list), len(pass_list)
    return LinearPart(np.ascontiguousarray(np.asarray(A, float).T), np.ascontiguousarray(np.asarray(B, float).T),
                      np.ascontiguousarray(a_const, float), G_T, rows, row_count, passes, pass_count)


@inner_kernel
def accumulate_columns(columns, values, sign, acc, first):
    """``acc[m, first:] += sign * columns.T @ values[m]`` of every member m, four columns per
    pass over the rows (the loads and stores of ``acc``, not the multiplications, bound this
    loop).  A pass's columns are read once for all members; each member's sums are the same,
    in the same order, as if it were alone (an ensemble's member 1 is the single run).
    Taking the members one by one streamed ``A`` (36 kB, more than the 32 kB first-level
    cache here) once per member; measured side by side in child processes, an 8-member
    ``loose_rub`` run takes 0.81-0.88 of that time with RK4 and 0.87-1.03 with generalized-alpha
    (this machine's noise is 10-30 %), a single run the same."""
    n = columns.shape[1]
    count = columns.shape[0]
    members = values.shape[0]
    j = 0
    while j + 4 <= count:
        c0, c1, c2, c3 = columns[j], columns[j + 1], columns[j + 2], columns[j + 3]
        for m in range(members):
            x = values[m]
            a = acc[m, first:first + n]
            v0, v1, v2, v3 = sign * x[j], sign * x[j + 1], sign * x[j + 2], sign * x[j + 3]
            for i in range(n):
                a[i] += (c0[i] * v0 + c1[i] * v1) + (c2[i] * v2 + c3[i] * v3)
        j += 4
    while j < count:
        c = columns[j]
        for m in range(members):
            v = sign * values[m, j]
            a = acc[m, first:first + n]
            for i in range(n):
                a[i] += c[i] * v
        j += 1


@inner_kernel
def accumulate_support(columns, values, sign, rows, passes, acc, first):
    """:func:`accumulate_columns` where ``columns`` has non-zero entries: only its ``passes``
    (first columns of the passes of four columns, or of single columns after them) that hold a
    non-zero column, on its ``rows`` with a non-zero entry.  The sums left out add exact zeros,
    so ``acc`` gets the same value, bit for bit."""
    full = 4 * (columns.shape[0] // 4)
    for j in passes:
        if j < full:
            c0, c1, c2, c3 = columns[j], columns[j + 1], columns[j + 2], columns[j + 3]
            for m in range(values.shape[0]):
                x = values[m]
                a = acc[m, first:]
                v0, v1, v2, v3 = sign * x[j], sign * x[j + 1], sign * x[j + 2], sign * x[j + 3]
                for i in rows:
                    a[i] += (c0[i] * v0 + c1[i] * v1) + (c2[i] * v2 + c3[i] * v3)
        else:
            c = columns[j]
            for m in range(values.shape[0]):
                v = sign * values[m, j]
                a = acc[m, first:]
                for i in rows:
                    a[i] += c[i] * v
