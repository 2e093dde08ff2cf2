"""Structural invariants of the assembled model and gyroscopic / whirl sanity.

* paper preset: M, K symmetric, every G skew, M positive definite, K positive
  semi-definite with exactly the rigid-body modes of the two shafts (the shafts touch the
  rings and each other only through the nonlinear ball bearings, so ``structure.K`` leaves
  each shaft free: 2 translations + 2 tilts); the linearised bearings remove them all.
* gyroscopics: forward whirl rises and backward whirl falls with speed (single rotor and
  the paper model's LP-dominated pair); reversing the HP speed reverses the HP pair's
  labels; a pure reflection (omega -> -omega with omega_L = 0) mirrors the spectrum.
* a rotating force (cos, sin)(w t) drives a forward orbit (signed orbit area), sign
  following the speed.
* the Craig-Bampton model used by ``campbell`` (cutoff 20 kHz) reproduces the full model.

Whirl labels are fixed-frame: ``forward`` = the e^{+i w t} part of x + i y (x turns to y).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla

from sim_core.linear import campbell, linearize, modal_analysis
from sim_core.model import ModelBuilder, RotorModel, build_model
from sim_core.presets import build_scenario

# symmetry / skew-symmetry of assembled matrices: assembly adds exact mirror images, so
# only round-off of the summation remains (1e-13 relative to the largest entry)
SYM_RTOL = 1e-13
# zero eigenvalues of K relative to the largest: rigid modes at ~1e-16, softest elastic
# eigenvalue at ~1e-7 (paper model), so 1e-11 separates them by decades on both sides
ZERO_EIG_RTOL = 1e-11
# Craig-Bampton vs full model: the brief's 0.1 % (kept fixed-interface modes reach 19 kHz,
# 60x above the 10th mode; measured error <= 6e-8)
CB_RTOL = 1e-3


@pytest.fixture(scope="module")
def paper():
    return build_model(build_scenario("paper"))


def with_speeds(model: RotorModel, omega_L: float, omega_H: float) -> RotorModel:
    return dataclasses.replace(model, speeds={"LP": omega_L, "HP": omega_H})


# ----------------------------------------------------------------------------- matrices
@pytest.mark.parametrize("name", ["M", "K", "C"])
def test_paper_matrices_symmetric(paper, name):
    A = getattr(paper.structure, name)
    np.testing.assert_allclose(A, A.T, rtol=0, atol=SYM_RTOL * np.abs(A).max())


@pytest.mark.parametrize("rotor", ["LP", "HP"])
def test_paper_gyroscopic_matrices_skew_and_own_rotor_only(paper, rotor):
    s = paper.structure
    G = s.G[rotor]
    assert np.abs(G).max() > 0.0
    np.testing.assert_allclose(G, -G.T, rtol=0, atol=SYM_RTOL * np.abs(G).max())
    rows, cols = np.nonzero(G)
    assert set(s.dof_component[rows]) == {rotor} and set(s.dof_component[cols]) == {rotor}


def test_paper_mass_positive_definite(paper):
    sla.cholesky(paper.structure.M)        # raises LinAlgError unless positive definite


def test_paper_stiffness_semi_definite_with_two_free_shafts(paper):
    s = paper.structure
    eig, vec = np.linalg.eigh(s.K)
    scale = eig.max()
    assert eig.min() > -ZERO_EIG_RTOL * scale
    zero = np.abs(eig) < ZERO_EIG_RTOL * scale
    assert zero.sum() == 8                  # 2 shafts x (2 translations + 2 tilts)
    # the null space lives on the shafts only (rings, pedestals, casings are grounded)
    null = vec[:, zero]
    on_shafts = np.isin(s.dof_component, ("LP", "HP"))
    assert np.abs(null[~on_shafts]).max() < 1e-8


@pytest.mark.parametrize("rotor", ["LP", "HP"])
def test_each_shaft_block_is_free(paper, rotor):
    s = paper.structure
    mine = np.flatnonzero(s.dof_component == rotor)
    others = np.flatnonzero(s.dof_component != rotor)
    assert not np.any(s.K[np.ix_(mine, others)])      # no linear link from this shaft
    eig = np.linalg.eigvalsh(s.K[np.ix_(mine, mine)])
    assert np.sum(np.abs(eig) < ZERO_EIG_RTOL * eig.max()) == 4


def test_linearised_bearings_remove_all_rigid_modes(paper):
    lin = linearize(paper)
    sla.cholesky(lin.K)                               # positive definite


# ----------------------------------------------------------------------------- single rotor
def single_rotor(bearing_damping: float = 0.0) -> tuple[object, object]:
    """Steel shaft 1 m, 10 elements, mid disc, bearings 5e6 N/m at both ends."""
    b = ModelBuilder()
    nodes = b.add_shaft("LP", np.linspace(0.0, 1.0, 11), 0.025, 0.010, 210e9, 7850.0)
    disc = b.add_disc("disc", nodes[5], 0.125, 0.025, 0.04, 7850.0)
    for n in (0, 10):
        b.add_link(nodes[n], None, 5e6, bearing_damping)
    return b.build(), disc


@pytest.fixture(scope="module")
def single_rotor_modes():
    s, _ = single_rotor()
    return {w: modal_analysis(RotorModel(structure=s, speeds={"LP": w}), n_modes=4).modes
            for w in (0.0, 300.0, 600.0, -600.0)}


@pytest.mark.parametrize("pair", [0, 1])
def test_single_rotor_forward_rises_backward_falls(single_rotor_modes, pair):
    f = {w: [m.frequency_hz for m in modes[2 * pair:2 * pair + 2]] for w, modes in single_rotor_modes.items()}
    assert f[0.0][0] == pytest.approx(f[0.0][1], rel=1e-9)          # degenerate at rest
    assert f[600.0][0] < f[300.0][0] < f[0.0][0] < f[300.0][1] < f[600.0][1]
    for w in (300.0, 600.0):
        assert [m.whirl for m in single_rotor_modes[w][2 * pair:2 * pair + 2]] == ["backward", "forward"]
    # negative speed: same spectrum, labels mirrored (fixed-frame convention)
    assert [m.whirl for m in single_rotor_modes[-600.0][2 * pair:2 * pair + 2]] == ["forward", "backward"]
    np.testing.assert_allclose(f[-600.0], f[600.0], rtol=1e-9)


# ----------------------------------------------------------------------------- paper model
def first_pair(modes, component: str, share: float):
    """The lowest two modes whose kinetic energy lies mostly in ``component``."""
    picked = [m for m in modes if m.energy_share[component] > share][:2]
    assert len(picked) == 2
    return picked


@pytest.fixture(scope="module")
def paper_lp_sweep(paper):
    # omega_H = 0 isolates the LP gyroscopic effect
    return {w: modal_analysis(with_speeds(paper, w, 0.0), n_modes=6).modes for w in (0.0, 300.0, 600.0)}


def test_paper_lp_pair_forward_rises_backward_falls(paper_lp_sweep):
    rest = first_pair(paper_lp_sweep[0.0], "LP", 0.7)
    assert rest[0].frequency_hz == pytest.approx(rest[1].frequency_hz, rel=1e-6)
    f_rest = rest[0].frequency_hz
    previous_b, previous_f = f_rest, f_rest
    for w in (300.0, 600.0):
        pair = first_pair(paper_lp_sweep[w], "LP", 0.7)
        assert [m.whirl for m in pair] == ["backward", "forward"]
        assert pair[0].frequency_hz < previous_b and pair[1].frequency_hz > previous_f
        previous_b, previous_f = pair[0].frequency_hz, pair[1].frequency_hz


@pytest.mark.parametrize(("omega_H", "labels"), [(300.0, ["backward", "forward"]),
                                                 (-300.0, ["forward", "backward"])])
def test_paper_hp_pair_split_reverses_with_counter_rotation(paper, omega_H, labels):
    modes = modal_analysis(with_speeds(paper, 300.0, omega_H), n_modes=8).modes
    pair = first_pair(modes, "HP", 0.9)
    assert [m.whirl for m in pair] == labels
    assert pair[1].frequency_hz - pair[0].frequency_hz > 5.0      # a real gyroscopic split [Hz]
    # clean whirl: one direction carries > 99 % of the rotor orbit amplitude
    assert min(abs(m.forward_share - 0.5) for m in pair) > 0.49


def test_paper_reflection_symmetry_of_hp_speed(paper):
    """omega_L = 0: y -> -y maps omega_H to -omega_H, so frequencies are equal and each
    rotor mode's whirl label flips."""
    plus = modal_analysis(with_speeds(paper, 0.0, 600.0), n_modes=10).modes
    minus = modal_analysis(with_speeds(paper, 0.0, -600.0), n_modes=10).modes
    np.testing.assert_allclose([m.frequency_hz for m in minus], [m.frequency_hz for m in plus], rtol=1e-9)
    flip = {"forward": "backward", "backward": "forward"}
    assert [m.whirl for m in minus] == [flip[m.whirl] for m in plus]


# ----------------------------------------------------------------------------- imbalance
def signed_orbit_area(X: complex, Y: complex, w: float) -> tuple[float, float]:
    """Shoelace area of the orbit x = Re(X e^{iwt}), y = Re(Y e^{iwt}) over one period
    (> 0: counter-clockwise in the x-y plane, x turning towards y), and the ellipse's
    minor/major axis ratio."""
    t = np.linspace(0.0, 2 * np.pi / abs(w), 721)
    x = np.real(X * np.exp(1j * w * t))
    y = np.real(Y * np.exp(1j * w * t))
    area = 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1])
    radius = np.hypot(x, y)
    return float(area), float(radius.min() / radius.max())


@pytest.mark.parametrize("w", [150.0, 500.0, 1500.0, -500.0])   # below / between / above criticals
def test_single_rotor_imbalance_orbit_is_forward(w):
    s, disc = single_rotor(bearing_damping=500.0)
    F = np.zeros(s.n_dof, complex)
    F[disc.x], F[disc.y] = 1.0, -1.0j          # Re(F e^{iwt}) = (cos wt, sin wt): turns with the rotor
    D = s.damping_matrix({"LP": w})
    q = sla.solve(s.K - w**2 * s.M + 1j * w * D, F)
    area, roundness = signed_orbit_area(q[disc.x], q[disc.y], w)
    assert np.sign(area) == np.sign(w)         # whirls with the spin
    assert roundness > 1 - 1e-6                # isotropic rotor: circular orbit


def test_paper_imbalance_response_of_lp_disc_is_forward(paper):
    """Linear steady state of the LP turbine-disc imbalance at the operating point."""
    lin = linearize(paper)
    imb = next(i for i in paper.imbalances if i.rotor == "LP")
    w = paper.speeds["LP"]
    F = np.zeros(paper.structure.n_dof, complex)
    amp = imb.mass_eccentricity * w**2 * np.exp(1j * imb.phase)
    F[imb.disc.x], F[imb.disc.y] = amp, -1j * amp
    q = sla.solve(lin.K - w**2 * lin.M + 1j * w * lin.velocity_matrix(paper.speeds), F)
    area, roundness = signed_orbit_area(q[imb.disc.x], q[imb.disc.y], w)
    assert area > 0.0
    assert roundness > 0.999                   # isotropic linearised bearings


# ----------------------------------------------------------------------------- Craig-Bampton
CB_SPEEDS = (0.0, 300.0, 600.0)    # omega_L; omega_H = 1.2 omega_L


@pytest.fixture(scope="module")
def reduced_campbell(paper):
    result = campbell(paper, eta=1.2, max_speed=CB_SPEEDS[-1], n_speeds=len(CB_SPEEDS), n_modes=10,
                      cutoff_hz=20000.0)
    np.testing.assert_allclose(result.omega_L, CB_SPEEDS)
    return result


@pytest.mark.parametrize("index", range(len(CB_SPEEDS)))
def test_craig_bampton_campbell_matches_full_model(paper, reduced_campbell, index):
    w = CB_SPEEDS[index]
    full = modal_analysis(with_speeds(paper, w, 1.2 * w), n_modes=10).modes
    np.testing.assert_allclose(reduced_campbell.frequencies_hz[index], [m.frequency_hz for m in full],
                               rtol=CB_RTOL)
    if w > 0:   # at rest the pairs are degenerate and their labels arbitrary
        assert reduced_campbell.whirl[index] == [m.whirl for m in full]


@pytest.mark.parametrize("reduced", [True, False])
def test_coordinates_by_component_keep_the_model_and_make_its_matrices_block_diagonal(paper, reduced):
    """``Reduction.by_component`` only reorders the coordinates: the same columns of T, each
    boundary DOF still its own coordinate; and the linear matrices, which couple the rotors and
    the casings only through the nonlinear forces, are block-diagonal over contiguous ranges."""
    from sim_core.reduction import craig_bampton, identity_reduction
    from sim_core.linear import boundary_dofs

    s = paper.structure
    bnd = boundary_dofs(paper)
    red = craig_bampton(s.M, s.K, bnd, 2000.0) if reduced else identity_reduction(s.n_dof)
    ordered = red.by_component([s.M, s.K, s.C, *s.G.values()])
    assert sorted(map(tuple, ordered.T.T.round(12))) == sorted(map(tuple, red.T.T.round(12)))
    for dof, coordinate in ordered.coordinate_of().items():
        assert ordered.T[dof, coordinate] == 1.0 and np.count_nonzero(ordered.T[dof]) == 1
    coupled = sum(np.abs(ordered.project(A)) for A in (s.M, s.K, s.C, *s.G.values())) != 0.0
    n = coupled.shape[0]
    ends = [j + 1 for j in range(n) if not coupled[:j + 1, j + 1:].any()]        # where a block closes
    assert len(ends) >= 3 and ends[-1] == n                    # the LP rotor, the HP rotor, the casings' ...
    for start, end in zip([0] + ends, ends):
        assert not coupled[start:end, end:].any() and not coupled[end:, start:end].any()
