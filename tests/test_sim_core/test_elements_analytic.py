"""Rayleigh beam element (sim_core.elements, eqs. 5-10) against closed-form beam theory.

A uniform hollow steel shaft (the paper's LP section, 0.706 m) is assembled with
:class:`sim_core.model.ModelBuilder` and solved at rest (``K v = w^2 M v``, gyroscopics
play no part at zero speed):

* pinned-pinned: the x and y DOFs of both end nodes are deleted (slopes stay free);
* free-free: nothing is constrained, so each bending plane has a translation and a
  rotation rigid-body mode -> 4 zero eigenvalues of K for the two-plane shaft.

References
* Euler-Bernoulli (EB): pinned ``w_n = (n pi/L)^2 sqrt(EI/rho A)``; free-free
  ``w_n = (beta_n L / L)^2 sqrt(EI/rho A)`` with ``beta_n L = 4.7300, 7.8532, 10.9956``.
* Rayleigh beam (EB + rotary inertia, the element's theory): pinned closed form
  ``w^2 = (EI k^4/rho A) / (1 + (I/A) k^2)``, ``k = n pi/L``; free-free from the exact
  characteristic determinant of ``EI w'''' + rho I w^2 w'' - rho A w^2 w = 0`` with the
  free-end conditions ``EI w'' = 0`` and ``EI w''' + rho I w^2 w' = 0`` (moment and
  shear force including the rotary-inertia term, from Hamilton's principle), solved by
  bracketing + Brent.  The same solver with rotary inertia switched off must reproduce
  the EB roots, which checks it independently.

The FE model contains rotary inertia, so it converges to the Rayleigh value; it lies
below EB by the rotary-inertia correction, which for the third free-free mode is ~1 %.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from sim_core.elements import hollow_section
from sim_core.model import ModelBuilder

R, r, L = 0.0125, 0.0075, 0.706      # outer / inner radius, length [m] (paper LP shaft)
E, RHO = 210e9, 7850.0
AREA, SECOND_MOMENT = hollow_section(R, r)
GYRATION2 = SECOND_MOMENT / AREA     # I/A = (R^2 + r^2)/4 [m^2]
EB_SPEED = np.sqrt(E * SECOND_MOMENT / (RHO * AREA))   # sqrt(EI/rho A) [m^2/s]
FREE_FREE_BETA_L = (4.7300407449, 7.8532046241, 10.9956078380)   # roots of cos(x) cosh(x) = 1
MODES = (1, 2, 3)

# FE vs the Rayleigh-beam reference at 20 elements: the cubic Hermite element converges
# as h^4 (measured error 4e-7 / 7e-6 / 3.4e-5 for modes 1-3), so 1e-4 leaves 3x margin
# while being 50x stricter than the 0.5 % the brief asks for.
RAYLEIGH_RTOL = 1e-4
# FE vs Euler-Bernoulli: the brief's 0.5 % discretisation budget plus the exact
# rotary-inertia correction (EB omits rotary inertia, which only lowers frequencies).
EB_RTOL = 5e-3
# Zero eigenvalues of K, relative to the largest: rigid modes sit at 1e-16 (round-off),
# the softest elastic eigenvalue at 6e-7, so 1e-10 separates them by 3 decades each side.
ZERO_EIG_RTOL = 1e-10


def shaft_matrices(n_elements: int) -> tuple[np.ndarray, np.ndarray, list]:
    b = ModelBuilder()
    nodes = b.add_shaft("LP", np.linspace(0.0, L, n_elements + 1), R, r, E, RHO)
    s = b.build()
    return s.M, s.K, nodes


def fe_frequencies(n_elements: int, support: str) -> np.ndarray:
    """Distinct elastic natural frequencies [rad/s] (each is a degenerate x/y pair)."""
    M, K, nodes = shaft_matrices(n_elements)
    keep = np.arange(M.shape[0])
    n_rigid = 4
    if support == "pinned":
        keep = np.setdiff1d(keep, [nodes[0].x, nodes[0].y, nodes[-1].x, nodes[-1].y])
        n_rigid = 0
    lam = sla.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    elastic = lam[n_rigid:]
    # isotropic shaft: the two bending planes give identical pairs
    np.testing.assert_allclose(elastic[0::2][:5], elastic[1::2][:5], rtol=1e-9)
    return np.sqrt(elastic[0::2])


# ----------------------------------------------------------------------------- references
def euler_bernoulli(n: int, support: str) -> float:
    beta = n * np.pi / L if support == "pinned" else FREE_FREE_BETA_L[n - 1] / L
    return beta**2 * EB_SPEED


def rayleigh_pinned(n: int) -> float:
    k = n * np.pi / L
    return float(np.sqrt(E * SECOND_MOMENT * k**4 / (RHO * AREA) / (1.0 + GYRATION2 * k**2)))


def free_free_determinant(w: float, rotary: bool = True) -> float:
    """Characteristic determinant of the free-free Rayleigh beam (columns normalised)."""
    rho_i = RHO * SECOND_MOMENT if rotary else 0.0
    a = rho_i * w**2
    root = np.sqrt(a**2 + 4.0 * E * SECOND_MOMENT * RHO * AREA * w**2)
    al = np.sqrt((root - a) / (2.0 * E * SECOND_MOMENT))    # s^2 = +al^2 (hyperbolic part)
    be = np.sqrt((root + a) / (2.0 * E * SECOND_MOMENT))    # s^2 = -be^2 (circular part)

    def end_rows(z: float) -> list[np.ndarray]:
        # w = C1 cosh(al z) + C2 sinh(al z) + C3 cos(be z) + C4 sin(be z)
        ch, sh, c, s = np.cosh(al * z), np.sinh(al * z), np.cos(be * z), np.sin(be * z)
        d1 = np.array([al * sh, al * ch, -be * s, be * c])
        d2 = np.array([al**2 * ch, al**2 * sh, -be**2 * c, -be**2 * s])
        d3 = np.array([al**3 * sh, al**3 * ch, be**3 * s, -be**3 * c])
        return [d2, E * SECOND_MOMENT * d3 + rho_i * w**2 * d1]   # moment, shear force

    D = np.array(end_rows(0.0) + end_rows(L))
    return float(np.linalg.det(D / np.abs(D).max(axis=0)))


def free_free_root(n: int, rotary: bool) -> float:
    """The single root in [0.95, 1.001] x the EB frequency (rotary inertia lowers w by < 5 %)."""
    eb = euler_bernoulli(n, "free")
    grid = np.linspace(0.95 * eb, 1.001 * eb, 400)
    vals = np.array([free_free_determinant(w, rotary) for w in grid])
    flips = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    assert flips.size == 1, f"expected one root near mode {n}, found {flips.size}"
    i = flips[0]
    return brentq(free_free_determinant, grid[i], grid[i + 1], args=(rotary,), xtol=1e-10, rtol=1e-14)


def rayleigh_reference(n: int, support: str) -> float:
    return rayleigh_pinned(n) if support == "pinned" else free_free_root(n, rotary=True)


# ----------------------------------------------------------------------------- tests
@pytest.mark.parametrize("n", MODES)
def test_free_free_solver_reproduces_euler_bernoulli_without_rotary_inertia(n):
    # both sides are exact: only brentq's tolerance and the tabulated 11 digits remain
    assert free_free_root(n, rotary=False) == pytest.approx(euler_bernoulli(n, "free"), rel=1e-9)


@pytest.mark.parametrize("support", ["pinned", "free"])
@pytest.mark.parametrize("n", MODES)
def test_fe_matches_rayleigh_beam(n, support):
    w_fe = fe_frequencies(20, support)[n - 1]
    assert w_fe == pytest.approx(rayleigh_reference(n, support), rel=RAYLEIGH_RTOL)


@pytest.mark.parametrize("support", ["pinned", "free"])
@pytest.mark.parametrize("n", MODES)
def test_fe_matches_euler_bernoulli_up_to_rotary_inertia(n, support):
    w_fe = fe_frequencies(20, support)[n - 1]
    w_eb = euler_bernoulli(n, support)
    correction = 1.0 - rayleigh_reference(n, support) / w_eb   # > 0: rotary inertia softens
    assert 0.0 < correction < 0.011
    assert w_fe < w_eb                                         # the FE model carries rotary inertia
    assert abs(w_fe / w_eb - 1.0) <= EB_RTOL + correction


@pytest.mark.parametrize(("support", "n"), [("pinned", 1), ("pinned", 2), ("pinned", 3), ("free", 1)])
def test_within_half_percent_of_euler_bernoulli(support, n):
    """The brief's plain 0.5 % vs EB, for the modes whose rotary-inertia correction is below
    0.5 % (pinned 1-3: 0.05 / 0.21 / 0.47 %, free-free 1: 0.26 %); free-free 2 and 3 carry
    0.58 % and 0.98 % and are covered by the test above with that correction added."""
    w_fe = fe_frequencies(20, support)[n - 1]
    assert w_fe == pytest.approx(euler_bernoulli(n, support), rel=5e-3)   # brief's tolerance


@pytest.mark.parametrize("support", ["pinned", "free"])
@pytest.mark.parametrize("n", MODES)
def test_mesh_convergence(n, support):
    ref = rayleigh_reference(n, support)
    errors = [abs(fe_frequencies(ne, support)[n - 1] / ref - 1.0) for ne in (5, 10, 20, 40)]
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    # consistent-mass Hermite cubic: O(h^4), i.e. ~16x per halving; demand at least 8x
    # (the smallest ratio, mode 1 at 40 elements, is where round-off starts to show)
    assert all(a / b > 8.0 for a, b in zip(errors, errors[1:])), errors
    # consistent mass is an upper bound (Rayleigh-Ritz): FE frequencies approach from above
    assert fe_frequencies(10, support)[n - 1] > ref


def test_free_free_shaft_has_four_rigid_body_modes():
    M, K, _ = shaft_matrices(20)
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())   # round-off only
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * np.abs(M).max())
    k_eig = np.linalg.eigvalsh(K)
    scale = k_eig.max()
    assert k_eig.min() > -ZERO_EIG_RTOL * scale                 # positive semi-definite
    assert np.sum(np.abs(k_eig) < ZERO_EIG_RTOL * scale) == 4   # x, y translations + phi, psi rotations
    assert np.linalg.eigvalsh(M).min() > 0.0                    # M positive definite


@pytest.mark.parametrize(("plane", "slope"), [("x", "phi"), ("y", "psi")])
@pytest.mark.parametrize("motion", ["translation", "rotation"])
def test_rigid_motions_are_in_the_null_space_of_K(plane, slope, motion):
    M, K, nodes = shaft_matrices(20)
    v = np.zeros(K.shape[0])
    for nd in nodes:
        v[getattr(nd, plane)] = 1.0 if motion == "translation" else nd.z
        if motion == "rotation":
            v[getattr(nd, slope)] = 1.0     # phi = dx/dz, psi = dy/dz of the rigid line
    # |K v| against the size K would give an elastic mode of the same norm: round-off only
    assert np.linalg.norm(K @ v) < ZERO_EIG_RTOL * np.abs(K).max() * np.linalg.norm(v)
    assert v @ M @ v > 0.0
