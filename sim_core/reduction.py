"""Craig-Bampton reduction of the linear structure.

Kept physical ("boundary") DOFs: every DOF where a nonlinear force or a load acts (shaft
translations at bearings and turbine discs, rings, pedestals, casings).  The remaining
shaft DOFs are represented by static constraint modes plus the fixed-interface modes
below a cutoff frequency.  Boundary coordinates stay physical, so force kernels see the
same displacements as in the full model; the stable explicit step is no longer set by the
highest finite-element mode (docs/model.md sections 11 and 16.6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla


@dataclass(frozen=True)
class Reduction:
    """``q = T p`` with ``p = [q_boundary, modal coordinates]``."""

    T: np.ndarray                 # (n_full, n_reduced)
    boundary: np.ndarray          # full-DOF index of each boundary coordinate
    n_modes: int
    cutoff_hz: float
    highest_kept_hz: float        # highest fixed-interface mode kept
    lowest_dropped_hz: float      # lowest fixed-interface mode dropped (inf if none)

    @property
    def n_reduced(self) -> int:
        return self.T.shape[1]

    def project(self, A: np.ndarray) -> np.ndarray:
        return self.T.T @ A @ self.T


def identity_reduction(n_dof: int) -> Reduction:
    """No reduction: every DOF is a coordinate."""
    return Reduction(np.eye(n_dof), np.arange(n_dof), 0, np.inf, np.inf, np.inf)


def craig_bampton(M: np.ndarray, K: np.ndarray, boundary: np.ndarray, cutoff_hz: float) -> Reduction:
    n = M.shape[0]
    boundary = np.asarray(boundary, dtype=int)
    interior = np.setdiff1d(np.arange(n), boundary)
    Kii = K[np.ix_(interior, interior)]
    Kib = K[np.ix_(interior, boundary)]
    Mii = M[np.ix_(interior, interior)]
    constraint = -sla.solve(Kii, Kib, assume_a="sym")            # static constraint modes
    eigval, eigvec = sla.eigh(Kii, Mii)                           # fixed-interface modes
    freq_hz = np.sqrt(np.clip(eigval, 0.0, None)) / (2.0 * np.pi)
    keep = freq_hz <= cutoff_hz
    modes = eigvec[:, keep]
    nb, nm = boundary.size, int(keep.sum())
    T = np.zeros((n, nb + nm))
    T[boundary, np.arange(nb)] = 1.0
    T[np.ix_(interior, np.arange(nb))] = constraint
    T[np.ix_(interior, nb + np.arange(nm))] = modes
    return Reduction(
        T=T, boundary=boundary, n_modes=nm, cutoff_hz=float(cutoff_hz),
        highest_kept_hz=float(freq_hz[keep].max()) if nm else 0.0,
        lowest_dropped_hz=float(freq_hz[~keep].min()) if (~keep).any() else float("inf"))
