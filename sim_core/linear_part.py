"""The linear part of the state derivative in the kernel's layout, and its products.

``p'' = B f - A s + a_const`` (:mod:`sim_core.integrator`): ``A`` and ``B`` are stored
transposed, so that each column is contiguous and the update ``acc -= A[:, j] s_j`` over the
columns vectorises (4.5x faster than row dot products, whose strict summation order does not),
four columns per pass, for every ensemble member in one pass.  The coordinates come ordered
by structural component (:meth:`sim_core.reduction.Reduction.by_component`: the LP rotor's 20,
the HP rotor's 12, the casings' and pedestals' 16), which the linear part does not couple, so
each pass runs over the rows of its columns' component alone, widened to whole blocks of
:data:`ROW_BLOCK` rows (:func:`pass_rows`): 1792 of ``A``'s 4608 entries, and a rotor's
gyroscopic terms of a varying speed on its own rows and over its own columns alone
(:func:`gyroscopic_columns`: 8 passes instead of 24)."""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from .jit import inner_kernel

#: the linear part: ``A_T = A.T`` (2n, n), ``B_T = B.T`` (force columns, n), ``a_const`` (n);
#: ``G_T[r] = (M^-1 G_r).T`` (n, n) per rotor LP, HP of a varying speed (none at constant speed,
#: where ``A`` holds them); the rows ``[first, end)`` of each pass (:func:`pass_rows`, unsigned) of
#: ``A_T``, ``B_T`` and of each ``G_T[r]``'s columns ``G_cols[r] = [first, end)`` (its rotor's,
#: :func:`gyroscopic_columns`; the passes after a rotor's own are ``[0, 0)``)
LinearPart = namedtuple("LinearPart", ["A_T", "B_T", "a_const", "G_T", "A_rows", "B_rows", "G_rows", "G_cols"])
#: a pass's rows are widened to whole blocks of this many rows (from row 0).  Measured
#: (``python bench/kernel_profile.py --row-blocks``: whole steps with the rows of each block
#: size, interleaved in one process), a step with blocks of 8 took 4-8 % less time than with
#: blocks of 16, which add rows of zeros, and than with exact ranges (blocks of 4 or 1), whose
#: lengths end the vector loop in a remainder.  The bounds are unsigned: a loop from a signed
#: start is not vectorised (its index might wrap)
ROW_BLOCK = 8


def pass_rows(columns: np.ndarray, block: int = ROW_BLOCK) -> np.ndarray:
    """``[first, end)`` of the rows each pass of ``columns`` (count, rows) runs over, for the
    passes of four columns, then the single columns after them: the rows where the pass has a
    non-zero entry, widened to whole blocks of ``block`` rows; ``[0, 0)`` for a pass of zeros."""
    count, n = columns.shape
    full = 4 * (count // 4)
    spans = [(j, j + 4) for j in range(0, full, 4)] + [(j, j + 1) for j in range(full, count)]
    out = np.zeros((len(spans), 2), np.uint64)
    for p, (start, stop) in enumerate(spans):
        rows = np.flatnonzero((np.asarray(columns)[start:stop] != 0.0).any(axis=0))
        if rows.size:
            out[p] = block * (rows[0] // block), min(n, block * (rows[-1] // block + 1))
    return out


def gyroscopic_columns(G_T: np.ndarray) -> tuple[int, int]:
    """``[first, end)`` of the columns (rows of ``G_T``) holding a rotor's gyroscopic terms: its
    own velocities, ``first`` rounded down to a multiple of four, so that the passes group the
    columns as the passes over all of them would (the same sums, where the rotor's columns end
    at a multiple of four or at the last, as the model's do); ``(0, 0)`` for none."""
    nonzero = np.flatnonzero((np.asarray(G_T) != 0.0).any(axis=1))
    return (4 * (int(nonzero[0]) // 4), int(nonzero[-1]) + 1) if nonzero.size else (0, 0)


def linear_part(A: np.ndarray, B: np.ndarray, a_const: np.ndarray, gyro=(), row_block: int = ROW_BLOCK) -> LinearPart:
    """The kernel's layout of ``A`` (n, 2n), ``B`` (n, n_forces), ``a_const`` (n) and the
    per-unit-speed gyroscopic accelerations ``gyro`` = (M^-1 G_L, M^-1 G_H) (n, n) of a
    varying speed (empty: folded into A), its passes over blocks of ``row_block`` rows."""
    n = np.asarray(A).shape[0]
    A_T, B_T = np.ascontiguousarray(np.asarray(A, float).T), np.ascontiguousarray(np.asarray(B, float).T)
    G_T = np.ascontiguousarray(np.array([np.asarray(G, float).T for G in gyro]).reshape(len(gyro), n, n))
    G_cols = np.array([gyroscopic_columns(columns) for columns in G_T], np.int64).reshape(len(gyro), 2)
    own = [pass_rows(columns[first:end], row_block) for columns, (first, end) in zip(G_T, G_cols)]
    G_rows = np.zeros((len(gyro), max([rows.shape[0] for rows in own], default=0), 2), np.uint64)
    for r, rows in enumerate(own):             # the rotors' passes differ in number: padded with [0, 0)
        G_rows[r, :rows.shape[0]] = rows
    return LinearPart(A_T, B_T, np.ascontiguousarray(a_const, float), G_T, pass_rows(A_T, row_block),
                      pass_rows(B_T, row_block), G_rows, G_cols)


@inner_kernel
def accumulate_columns(columns, values, sign, acc, first, rows):
    """``acc[m, first:] += sign * columns.T @ values[m]`` of every member m, four columns per
    pass, each pass over its ``rows`` (:func:`pass_rows`, unsigned: the loops vectorise; the
    loads and stores of ``acc``, not the multiplications, bound them).  Each member's sums are
    the same, in the same order, as if it were alone (an ensemble's member 1 is the single run),
    and the rows a pass leaves out would add exact zeros.

    The two loop orders are the same sums: an ensemble takes each pass for all its members (the
    columns read once), a single run its state's views once for all the passes.  Measured, each
    order the other's way costs 11 % (a single RK4 run) and 21 % (4 members) more instructions,
    and one loop body shared by both through an inlined kernel 22 % for the ensemble."""
    count, n = columns.shape
    if values.shape[0] == 1:
        x, a = values[0], acc[0, first:first + n]
        j = p = 0
        while j + 4 <= count:
            c0, c1, c2, c3 = columns[j], columns[j + 1], columns[j + 2], columns[j + 3]
            v0, v1, v2, v3 = sign * x[j], sign * x[j + 1], sign * x[j + 2], sign * x[j + 3]
            for i in range(rows[p, 0], rows[p, 1]):
                a[i] += (c0[i] * v0 + c1[i] * v1) + (c2[i] * v2 + c3[i] * v3)
            j, p = j + 4, p + 1
        while j < count:
            c, v = columns[j], sign * x[j]
            for i in range(rows[p, 0], rows[p, 1]):
                a[i] += c[i] * v
            j, p = j + 1, p + 1
        return
    j = p = 0
    while j + 4 <= count:
        lo, hi = rows[p, 0], rows[p, 1]
        c0, c1, c2, c3 = columns[j], columns[j + 1], columns[j + 2], columns[j + 3]
        for m in range(values.shape[0]):
            x = values[m]
            a = acc[m, first:first + n]
            v0, v1, v2, v3 = sign * x[j], sign * x[j + 1], sign * x[j + 2], sign * x[j + 3]
            for i in range(lo, hi):
                a[i] += (c0[i] * v0 + c1[i] * v1) + (c2[i] * v2 + c3[i] * v3)
        j, p = j + 4, p + 1
    while j < count:
        lo, hi = rows[p, 0], rows[p, 1]
        c = columns[j]
        for m in range(values.shape[0]):
            v = sign * values[m, j]
            a = acc[m, first:first + n]
            for i in range(lo, hi):
                a[i] += c[i] * v
        j, p = j + 1, p + 1
