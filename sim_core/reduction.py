"""Craig-Bampton reduction of the linear structure.

Kept physical ("boundary") DOFs: every DOF where a nonlinear force or a load acts (shaft
translations at bearings and turbine discs, rings, pedestals, casings).  The remaining
shaft DOFs are represented by static constraint modes plus the fixed-interface modes
below a cutoff frequency.  Boundary coordinates stay physical, so force kernels see the
same displacements as in the full model; the stable explicit step is no longer set by the
highest finite-element mode (docs/model.md sections 11 and 16.6).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse
import scipy.sparse.csgraph


@dataclass(frozen=True)
class Reduction:
    """``q = T p``: ``p`` holds the boundary DOFs ``boundary`` (full-DOF indices) as the
    coordinates ``boundary_coordinate`` and the modal coordinates (``[q_boundary, modes]`` as
    reduced; :meth:`by_component` reorders them)."""

    T: np.ndarray                 # (n_full, n_reduced)
    boundary: np.ndarray          # full-DOF index of each boundary coordinate
    n_modes: int
    cutoff_hz: float
    highest_kept_hz: float        # highest fixed-interface mode kept
    lowest_dropped_hz: float      # lowest fixed-interface mode dropped (inf if none)
    boundary_coordinate: np.ndarray | None = None   # coordinate of each boundary DOF (None: 0, 1, ...)

    @property
    def n_reduced(self) -> int:
        return self.T.shape[1]

    @property
    def boundary_coordinates(self) -> np.ndarray:
        """The coordinate of each boundary DOF (0, 1, ... as reduced)."""
        return np.arange(self.boundary.size) if self.boundary_coordinate is None else self.boundary_coordinate

    def coordinate_of(self) -> dict[int, int]:
        """Full DOF -> coordinate index, for the boundary DOFs."""
        return {int(d): int(j) for d, j in zip(self.boundary, self.boundary_coordinates)}

    def project(self, A: np.ndarray) -> np.ndarray:
        return self.T.T @ A @ self.T

    def by_component(self, matrices: list[np.ndarray]) -> "Reduction":
        """The same reduction with its coordinates ordered by the components that the linear
        ``matrices`` (full size) couple, each component's coordinates contiguous and in their
        order, the components by their first coordinate: the LP rotor's, the HP rotor's, then
        the casings' and pedestals'.  The rotors meet the casings only through the nonlinear
        forces, so the linear part's columns of one component touch only its own range of rows
        (:mod:`sim_core.linear_part`)."""
        coupled = sum(np.abs(self.project(A)) for A in matrices) != 0.0
        _, label = scipy.sparse.csgraph.connected_components(scipy.sparse.csr_matrix(coupled), directed=False)
        first: dict[int, int] = {}
        for j, c in enumerate(label):
            first.setdefault(int(c), j)
        order = np.array(sorted(range(label.size), key=lambda j: (first[int(label[j])], j)), dtype=np.int64)
        position = np.empty(order.size, np.int64)
        position[order] = np.arange(order.size)
        return replace(self, T=np.ascontiguousarray(self.T[:, order]),
                       boundary_coordinate=position[self.boundary_coordinates])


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
