"""Force kernels: numba vs plain-numpy twins, analytic sanity of each law, the compiled
right-hand side vs :mod:`sim_core.reference`, and action-reaction of the internal forces.

Angles run from x towards y (docs/model.md section 10); relative displacements are
inner-minus-outer (bearings), pedestal-minus-casing (looseness), disc-minus-casing (rub).
"""

from __future__ import annotations

import math
import zlib

import numpy as np
import pytest

from sim_core import forces, forces_numpy
from sim_core.angles import angle_phases, kinematics_rows
from sim_core.integrator import IMB_ME, ContactState, ForceElements, nonlinear_forces, state_derivative, update_contacts
from sim_core.linear import boundary_dofs
from sim_core.model import build_model
from sim_core.presets import build_scenario
from sim_core.reference import numpy_forces, numpy_state_derivative, numpy_update_contacts
from sim_core.simulate import prepare

# Twins sum the same terms in a different order (and rotate the pitch vs. evaluate each angle),
# so they agree to a few ulps of the largest term; 1e-12 leaves room for 200-blade sums.
TWIN_RTOL = 1e-12

C_B = 13340e6        # Hertz stiffness of Table 1 [N/m^1.5]
R0 = 4e-6            # radial clearance [m]
R_B, r_B = 0.030, 0.020


def _close(a, b, scale):
    np.testing.assert_allclose(np.asarray(a, float), np.asarray(b, float), rtol=0.0,
                               atol=TWIN_RTOL * max(scale, 1e-300))


# ----------------------------------------------------------------------------- ball bearings
def _paper_bearings(omega_L, omega_H):
    model = build_model(build_scenario(preset="paper", overrides={
        "operating.omega_L": omega_L, "operating.omega_H": omega_H}))
    return {b.name: b for b in model.bearings}, model.speeds


# eq. 16 of the paper with speed magnitudes; case 4 is measured in the HP sense, so in the common
# (LP-positive) sense it carries the sign of omega_H
CAGE_CASES = [
    ("case1_LP_support_front", "bearing1", 200.0, 240.0, lambda wL, wH: wL * r_B / (R_B + r_B)),
    ("case1_LP_support_rear", "bearing4", 200.0, 240.0, lambda wL, wH: wL * r_B / (R_B + r_B)),
    ("case2_HP_support", "bearing3", 200.0, 240.0, lambda wL, wH: wH * r_B / (R_B + r_B)),
    ("case3_co_rotation", "bearing2", 200.0, 240.0, lambda wL, wH: (wH * R_B + wL * r_B) / (R_B + r_B)),
    ("case4_counter_rotation", "bearing2", 200.0, -240.0,
     lambda wL, wH: np.sign(wH) * (abs(wH) * R_B - abs(wL) * r_B) / (R_B + r_B)),
    ("case4_counter_rotation_LP_dominant", "bearing2", 350.0, -100.0,
     lambda wL, wH: np.sign(wH) * (abs(wH) * R_B - abs(wL) * r_B) / (R_B + r_B)),
]


@pytest.mark.parametrize("case,bearing,omega_L,omega_H,expected", CAGE_CASES,
                         ids=[c[0] for c in CAGE_CASES])
def test_cage_speed_eq16_and_bearing_twins(case, bearing, omega_L, omega_H, expected):
    bearings, speeds = _paper_bearings(omega_L, omega_H)
    b = bearings[bearing]
    cage = b.cage_speed(speeds)
    # closed form, no rounding beyond a few ulps
    assert cage == pytest.approx(expected(omega_L, omega_H), rel=1e-14)
    rng = np.random.default_rng(zlib.crc32(case.encode()))   # fixed per case (hash() is salted)
    for _ in range(20):
        t = rng.uniform(0.0, 1.0)
        dx, dy = rng.normal(0.0, 6e-6, 2)
        got = forces.ball_bearing_force(dx, dy, cage * t, b.n_balls, b.clearance, b.contact_stiffness)
        ref = forces_numpy.ball_bearing_force(dx, dy, cage * t, b.n_balls, b.clearance, b.contact_stiffness)
        _close(got, ref, b.contact_stiffness * max(math.hypot(dx, dy), 1e-9) ** 1.5 * b.n_balls)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("n_balls", [1, 2, 3, 8, 12, 17])   # even counts: opposite balls in pairs
def test_ball_bearing_twins_random(seed, n_balls):
    rng = np.random.default_rng(seed)
    for _ in range(25):
        dx, dy = rng.normal(0.0, 1e-5, 2)
        cage = rng.uniform(-20.0, 20.0)
        clearance = rng.choice([0.0, R0, 2e-5])
        got = forces.ball_bearing_force(dx, dy, cage, n_balls, clearance, C_B)
        ref = forces_numpy.ball_bearing_force(dx, dy, cage, n_balls, clearance, C_B)
        _close(got, ref, C_B * math.hypot(dx, dy) ** 1.5 * n_balls)


@pytest.mark.parametrize("n_balls", [1, 8, 17])
def test_the_bearing_twin_over_many_cage_angles_is_the_twin_at_each(n_balls):
    """The statics average the twin over cage angles in one call (sim_core.linear): the same
    numbers, bit for bit, as one call per angle."""
    rng = np.random.default_rng(n_balls)
    for _ in range(25):
        dx, dy = rng.normal(0.0, 1e-5, 2)
        cages = rng.uniform(-20.0, 20.0, 16)
        fx, fy = forces_numpy.ball_bearing_force(dx, dy, cages, n_balls, R0, C_B)
        one_by_one = np.array([forces_numpy.ball_bearing_force(dx, dy, c, n_balls, R0, C_B) for c in cages])
        assert fx.shape == fy.shape == (16,)
        assert np.array_equal(np.column_stack([fx, fy]), one_by_one)


@pytest.mark.parametrize("seed", range(3))
def test_no_bearing_force_inside_clearance(seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        r = rng.uniform(0.0, 1.0) * R0            # up to and including the clearance circle
        a = rng.uniform(0.0, 2 * np.pi)
        for kernel in (forces.ball_bearing_force, forces_numpy.ball_bearing_force):
            assert kernel(r * math.cos(a), r * math.sin(a), rng.uniform(0, 7), 8, R0, C_B) == (0.0, 0.0)


@pytest.mark.parametrize("cage_angle", [0.0, 0.3, 2.0, -1.1])
@pytest.mark.parametrize("n_balls,w", [(1, 3e-6), (8, 1e-6)])   # 8 balls: w < r0 (sqrt 2 - 1), one ball only
def test_single_aligned_ball_gives_hertz_law(cage_angle, n_balls, w):
    r = R0 + w
    dx, dy = r * math.cos(cage_angle), r * math.sin(cage_angle)
    expected = C_B * w**1.5 * np.array([math.cos(cage_angle), math.sin(cage_angle)])
    for kernel in (forces.ball_bearing_force, forces_numpy.ball_bearing_force):
        # the displacement is rebuilt from cos/sin, so w carries ~1e-16 m of rounding: rel 1e-9
        np.testing.assert_allclose(kernel(dx, dy, cage_angle, n_balls, R0, C_B), expected, rtol=1e-9,
                                   atol=1e-9 * np.abs(expected).max())


# ----------------------------------------------------------------------------- looseness
K_P1, C_P1, K_P2, C_P2, DELTA_1 = 3e7, 150.0, 250e6, 2100.0, 5e-5


def _tri_linear(d, rate):
    if d < 0.0:
        return K_P2 * d + C_P2 * rate
    if d <= DELTA_1:
        return K_P1 * d + C_P1 * rate
    return K_P1 * DELTA_1 + K_P2 * (d - DELTA_1) + C_P2 * rate


@pytest.mark.parametrize("branch,lo,hi", [("below", -1e-4, 0.0), ("inside", 0.0, DELTA_1),
                                          ("above", DELTA_1, 2e-4)])
@pytest.mark.parametrize("seed", range(3))
def test_looseness_twins_each_branch(branch, lo, hi, seed):
    rng = np.random.default_rng(seed)
    for _ in range(30):
        d = rng.uniform(lo, hi)
        rate = rng.normal(0.0, 0.05)
        expected = _tri_linear(d, rate)
        scale = K_P2 * abs(d) + K_P1 * DELTA_1 + C_P2 * abs(rate)
        _close(forces.looseness_force(d, rate, K_P1, C_P1, K_P2, C_P2, DELTA_1), expected, scale)
        _close(forces_numpy.looseness_force(d, rate, K_P1, C_P1, K_P2, C_P2, DELTA_1), expected, scale)


@pytest.mark.parametrize("k_p1", [0.0, K_P1])
@pytest.mark.parametrize("corner", [0.0, DELTA_1])
def test_looseness_restoring_force_is_continuous(k_p1, corner):
    eps = 1e-13
    for kernel in (forces.looseness_force, forces_numpy.looseness_force):
        below = kernel(corner - eps, 0.0, k_p1, C_P1, K_P2, C_P2, DELTA_1)
        above = kernel(corner + eps, 0.0, k_p1, C_P1, K_P2, C_P2, DELTA_1)
        # a jump would be k_p1 delta_1 ~ 1e3 N (eq. 21 as printed); continuity leaves k eps ~ 3e-5 N
        assert abs(above - below) <= 2.0 * K_P2 * eps


# ----------------------------------------------------------------------------- blade rub
RUB = dict(gap=2e-5, stiffness=50000e6, friction=0.1, restitution=0.9, tip_radius=0.155,
           grazing_velocity=1e-4)
HYST = 0.75 * (1.0 - RUB["restitution"] ** 2)


def _rub(kernel, dx, dy, vx, vy, angle, omega, n, onset, contact, **over):
    p = dict(RUB, **over)
    return kernel(dx, dy, vx, vy, angle, omega, n, p["gap"], p["stiffness"], p["friction"],
                  p["restitution"], p["tip_radius"], p["grazing_velocity"],
                  np.ascontiguousarray(onset, float), np.ascontiguousarray(contact, np.bool_))


def _rub_case(rng, case, n):
    """(dx, dy, vx, vy, first angle, omega, onset, in_contact) for a named regime."""
    a = rng.uniform(0, 2 * np.pi)
    omega = rng.choice([-240.0, 200.0, 490.0])
    onset = rng.uniform(1e-4, 5e-2, n)
    contact = np.zeros(n, bool)
    direction = np.array([math.cos(a), math.sin(a)])      # blade 0 points along the offset
    r = RUB["gap"] + rng.uniform(1e-7, 1.5e-5)
    v = rng.normal(0.0, 2e-2, 2)
    if case == "apart":
        r = rng.uniform(0.0, 1.0) * RUB["gap"]
    elif case == "new_fast_approach":
        v = direction * rng.uniform(1e-3, 5e-2)
    elif case == "new_grazing":                            # approach below the floor: v0 = floor
        v = direction * rng.uniform(0.0, 0.5 * RUB["grazing_velocity"])
    elif case == "recorded_onset":
        contact[:] = rng.random(n) < 0.7
    elif case == "separating_clipped":                     # 1 + hyst rate / v0 < 0: no force
        v = -direction * rng.uniform(1e-2, 1e-1)
        onset[:] = 1e-4
        contact[:] = True
    elif case == "random":
        r = rng.uniform(0.0, 2.0 * RUB["gap"])
        contact[:] = rng.random(n) < 0.5
        direction = rng.normal(size=2)
        direction /= np.linalg.norm(direction)
    d = r * direction
    return d[0], d[1], v[0], v[1], a, omega, onset, contact


RUB_CASES = ["apart", "new_fast_approach", "new_grazing", "recorded_onset", "separating_clipped", "random"]


@pytest.mark.parametrize("case", RUB_CASES)
@pytest.mark.parametrize("n_blades", [1, 8, 13])
@pytest.mark.parametrize("seed", range(3))
def test_blade_rub_twins(case, n_blades, seed):
    rng = np.random.default_rng([seed, n_blades, RUB_CASES.index(case)])
    for _ in range(10):
        dx, dy, vx, vy, a, omega, onset, contact = _rub_case(rng, case, n_blades)
        got = _rub(forces.blade_rub_force, dx, dy, vx, vy, a, omega, n_blades, onset, contact)
        ref = _rub(forces_numpy.blade_rub_force, dx, dy, vx, vy, a, omega, n_blades, onset, contact)
        scale = RUB["stiffness"] * 1.6e-5**1.5 * 20 * n_blades
        _close(got[:4], ref[:4], scale)
        assert got[4] == ref[4]
        if case == "apart":
            assert got == (0.0, 0.0, 0.0, 0.0, 0)
        if case in ("new_fast_approach", "new_grazing"):
            assert got[4] >= 1                     # blade 0 penetrates and approaches
        if case == "separating_clipped":
            assert got[:4] == (0.0, 0.0, 0.0, 0.0)  # hysteresis term below -1: clipped, eqs. 27-28


@pytest.mark.parametrize("case,in_contact,onset,rate,v0", [
    ("new_contact_uses_present_rate", False, 0.0, 3e-3, 3e-3),
    ("grazing_uses_floor", False, 0.0, 2e-5, 1e-4),
    ("grazing_negative_rate_uses_floor", False, 0.0, -5e-6, 1e-4),
    ("recorded_onset_is_kept", True, 7e-3, 1e-3, 7e-3),
])
def test_blade_normal_force_lankarani_nikravesh(case, in_contact, onset, rate, v0):
    """eqs. 27-28 for one blade: F = k delta^1.5 (1 + 3 (1 - c_e^2) rate / (4 v0))."""
    a, delta = 0.7, 4e-6
    r = RUB["gap"] + delta
    c, s = math.cos(a), math.sin(a)
    expected = RUB["stiffness"] * delta**1.5 * (1.0 + HYST * rate / v0)
    for kernel in (forces.blade_rub_force, forces_numpy.blade_rub_force):
        fx, fy, nx, ny, count = _rub(kernel, r * c, r * s, rate * c, rate * s, a, 200.0, 1, [onset], [in_contact])
        # delta is rebuilt from cos/sin: ~1e-16 m rounding on 4e-6 m -> rel 1e-9
        assert math.hypot(nx, ny) == pytest.approx(expected, rel=1e-9)
        assert count == 1


@pytest.mark.parametrize("seed", range(4))
def test_no_rub_force_for_negative_penetration(seed):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        n = int(rng.integers(1, 20))
        r = rng.uniform(0.0, 0.999) * RUB["gap"]
        a = rng.uniform(0, 2 * np.pi)
        v = rng.normal(0, 1.0, 2)
        for kernel in (forces.blade_rub_force, forces_numpy.blade_rub_force):
            got = _rub(kernel, r * math.cos(a), r * math.sin(a), v[0], v[1], rng.uniform(0, 7), 300.0, n,
                       np.full(n, 1e-3), rng.random(n) < 0.5)
            assert got == (0.0, 0.0, 0.0, 0.0, 0)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("n_blades", [1, 8])
def test_rub_normal_force_on_disc_points_inwards(seed, n_blades):
    rng = np.random.default_rng([seed, n_blades])
    for _ in range(30):
        dx, dy, vx, vy, a, omega, onset, contact = _rub_case(rng, "new_fast_approach", n_blades)
        for kernel in (forces.blade_rub_force, forces_numpy.blade_rub_force):
            fx, fy, nx, ny, count = _rub(kernel, dx, dy, vx, vy, a, omega, n_blades, onset, contact)
            assert count >= 1
            # the normal resultant pushes the disc back towards the casing centre
            assert nx * dx + ny * dy < 0.0
            # friction (mu = 0.1) cannot turn the total force outwards
            assert fx * dx + fy * dy < 0.0


@pytest.mark.parametrize("angle", [0.0, 0.4, 2.5, -2.0])
@pytest.mark.parametrize("omega", [200.0, -240.0])
def test_rub_friction_single_blade(angle, omega):
    delta = 5e-6
    r = RUB["gap"] + delta
    c, s = math.cos(angle), math.sin(angle)
    for kernel in (forces.blade_rub_force, forces_numpy.blade_rub_force):
        args = (r * c, r * s, 0.0, 0.0, angle)            # disc at rest: sliding = omega * tip radius
        fwd = _rub(kernel, *args, omega, 1, [1e-3], [True])
        rev = _rub(kernel, *args, -omega, 1, [1e-3], [True])
        normal = math.hypot(fwd[2], fwd[3])
        # tangential component along the blade's direction of travel (-s, c)
        tang = lambda F: -F[0] * s + F[1] * c
        # friction opposes the blade's sliding: on the disc it acts against sign(omega)
        assert math.copysign(1.0, tang(fwd)) == -math.copysign(1.0, omega)
        assert tang(fwd) == pytest.approx(-tang(rev), rel=1e-12)
        assert (fwd[0] * c + fwd[1] * s) == pytest.approx(rev[0] * c + rev[1] * s, rel=1e-12)
        # one blade: |F| = sqrt(1 + mu^2) |N|
        assert math.hypot(fwd[0], fwd[1]) == pytest.approx(math.sqrt(1 + RUB["friction"] ** 2) * normal, rel=1e-12)
        assert abs(tang(fwd)) == pytest.approx(RUB["friction"] * normal, rel=1e-12)


# ----------------------------------------------------------------------------- model right-hand side
def _coordinate(prep, dof):
    """Coordinate index of a boundary DOF (its row of T is one unit entry)."""
    row = prep.reduction.T[dof]
    j = int(np.argmax(row))
    assert row[j] == 1.0 and np.count_nonzero(row) == 1
    return j


def _random_state(prep, rng, scale=3e-5):
    """A state with every kind of element engaged: bearings past the clearance, both rubs
    penetrating, the loose pedestal in a random branch."""
    n = prep.n_coordinates
    s = np.concatenate([rng.normal(0.0, scale, n), rng.normal(0.0, 3e-2, n)])
    for rub in prep.model.rubs:
        # the blade nearest to the offset (within half a pitch, 22.5 deg) penetrates; the disc
        # approaches the casing, so the hysteresis factor of eqs. 27-28 stays positive
        a = rng.uniform(0, 2 * np.pi)
        r = rub.gap + rng.uniform(8e-6, 1.5e-5)
        v = rng.uniform(1e-3, 3e-2)
        for d, u in (("x", math.cos(a)), ("y", math.sin(a))):
            i, j = _coordinate(prep, getattr(rub.disc, d)), _coordinate(prep, getattr(rub.casing, d))
            s[i] = s[j] + r * u
            s[n + i] = s[n + j] + v * u
    for lp in prep.model.looseness:                # below or above the gap, where k_p2 acts
        s[_coordinate(prep, lp.pedestal.x)] = (s[_coordinate(prep, lp.casing.x)]
                                               + rng.choice([-1e-5, 8e-5]))
    onset = rng.uniform(1e-4, 5e-2, (2, 8))
    contact = rng.random((2, 8)) < 0.5
    return s, onset, contact


@pytest.fixture(scope="module", params=[True, False], ids=["reduced", "full_mesh"])
def loose_rub_prep(request):
    return prepare(build_scenario(preset="loose_rub", overrides={
        "simulation.reduction.enabled": request.param, "simulation.duration": 0.1,
        "simulation.discard": 0.0}))


def _members(s, onset, contact):
    """One member's state and contact history in the kernel's ensemble layout."""
    return s[None, :].copy(), ContactState(onset[None].copy(), contact[None].copy(), np.full((1, 1), -1, np.int64),
                                           np.zeros((1, 0)))


@pytest.mark.parametrize("seed", range(5))
def test_state_derivative_matches_numpy_reference(loose_rub_prep, seed):
    prep = loose_rub_prep
    rng = np.random.default_rng(seed)
    n = prep.n_coordinates
    s, onset, contact = _random_state(prep, rng)
    t = rng.uniform(0.0, 2.0)
    S, contacts = _members(s, onset, contact)
    f = np.zeros((1, prep.lin.B_T.shape[0]))
    rub_out = np.zeros((1, 2, 2))
    dS = np.zeros((1, 2 * n))
    state_derivative(t, S, prep.lin, prep.el, contacts, f, rub_out, dS)
    assert np.all(rub_out[0, :, 1] >= 1)            # both rubs engaged: the rub path is compared
    ref = numpy_state_derivative(t, s, prep, onset, contact)
    f_ref = numpy_forces(t, s, prep, onset, contact)
    np.testing.assert_array_equal(dS[0, :n], ref[:n])  # velocities are copied
    # accelerations are sums of terms of both signs: compare against the size of the terms
    # (~1e-16 per term in either order), 1e-10 as asked
    scale = (np.abs(prep.lin.A_T.T) @ np.abs(s) + np.abs(prep.lin.B_T.T) @ np.abs(f_ref)
             + np.abs(prep.lin.a_const))
    assert np.all(np.abs(dS[0, n:] - ref[n:]) <= 1e-10 * scale)
    assert np.all(np.abs(f[0] - f_ref) <= 1e-10 * np.abs(f_ref).max())


@pytest.mark.parametrize("seed", range(6))
def test_contact_bookkeeping_matches_numpy_twin(loose_rub_prep, seed):
    """The onset records after a step (kernel) vs :func:`numpy_update_contacts` (used by the
    solve_ivp benchmark): blades that start, continue and stop touching."""
    prep = loose_rub_prep
    rng = np.random.default_rng(seed)
    n = prep.n_coordinates
    s0, onset, contact = _random_state(prep, rng)
    s1 = s0 + np.concatenate([rng.normal(0.0, 1e-5, n), rng.normal(0.0, 1e-2, n)])
    t0, h = rng.uniform(0.0, 1.0), 3e-5
    S0, contacts = _members(s0, onset, contact)
    ph0, ph1 = (np.zeros((kinematics_rows(prep.el.angles), 4)) for _ in range(2))
    angle_phases(prep.el.angles, t0, ph0)
    angle_phases(prep.el.angles, t0 + h, ph1)
    update_contacts(S0, s1[None, :].copy(), prep.el, ph0, ph1, contacts)
    numpy_update_contacts(t0, h, s0, s1, prep, onset, contact)
    np.testing.assert_array_equal(contacts.touching[0], contact)
    # the same interpolation in another order: a few ulps of the approach velocity (~1e-2 m/s)
    np.testing.assert_allclose(contacts.onset[0], onset, rtol=1e-12, atol=1e-16)


# ----------------------------------------------------------------------------- action and reaction
@pytest.fixture(scope="module", params=[True, False], ids=["reduced", "full_mesh"])
def balanced_prep(request):
    """loose_rub without imbalance: every remaining force is internal."""
    return prepare(build_scenario(preset="loose_rub", overrides={
        "simulation.reduction.enabled": request.param, "imbalance.e_L": 0.0, "imbalance.e_H": 0.0,
        "simulation.duration": 0.1, "simulation.discard": 0.0}))


def _only(el, kind, prep):
    """ForceElements with only one kind of element left (others emptied)."""
    keep = {"bearing": slice(None), "loose": slice(None), "rub": slice(None), "imb": slice(0, 0)}
    if kind == "bearings":
        keep.update(loose=slice(0, 0), rub=slice(0, 0))
    elif kind == "inter_shaft_bearing":
        i = [b.name for b in prep.model.bearings].index("bearing2")
        keep.update(bearing=slice(i, i + 1), loose=slice(0, 0), rub=slice(0, 0))
    elif kind == "looseness":
        keep.update(bearing=slice(0, 0), rub=slice(0, 0))
    elif kind == "rub":
        keep.update(bearing=slice(0, 0), loose=slice(0, 0))
    fields = {}
    for name in el._fields:
        if name != "angles":
            fields[name] = np.ascontiguousarray(getattr(el, name)[keep[name.split("_")[0]]])
    # angle columns: bearings, rubs, imbalances, rotors, in that order
    nb, nr, ni = el.bearing_dof.shape[0], el.rub_dof.shape[0], el.imb_col.shape[0]
    rows = np.arange(kinematics_rows(el.angles))
    groups = (rows[:nb][keep["bearing"]], rows[nb:nb + nr][keep["rub"]], rows[nb + nr:nb + nr + ni][keep["imb"]],
              rows[nb + nr + ni:])
    columns = np.concatenate(groups)
    fields["angles"] = el.angles._replace(**{k: np.ascontiguousarray(getattr(el.angles, k)[:, columns])
                                             for k in ("angle", "speed", "accel")})
    return ForceElements(**fields)


@pytest.mark.parametrize("kind", ["bearings", "inter_shaft_bearing", "looseness", "rub", "all"])
@pytest.mark.parametrize("seed", range(4))
def test_internal_forces_sum_to_zero(balanced_prep, kind, seed):
    prep = balanced_prep
    assert np.all(prep.el.imb_par[:, IMB_ME] == 0.0)
    el = _only(prep.el, kind, prep)
    rng = np.random.default_rng(seed)
    s, onset, contact = _random_state(prep, rng)
    f = np.zeros(prep.lin.B_T.shape[0])
    rub_out = np.zeros((2, 2))
    ph = np.zeros((kinematics_rows(el.angles), 4))
    angle_phases(el.angles, rng.uniform(0, 2), ph)
    nonlinear_forces(s, prep.n_coordinates, el, ph,
                     ContactState(onset, contact, np.full(1, -1, np.int64), np.zeros(0)), f, rub_out)
    # force column j acts on full DOF bnd[j]: group them by direction
    bnd = boundary_dofs(prep.model)
    direction = {}
    for st in prep.model.structure.stations.values():
        direction[st.x], direction[st.y] = "x", "y"
    for d in ("x",) if kind == "looseness" else ("x", "y"):   # looseness acts in x only
        fd = f[[j for j, dof in enumerate(bnd) if direction[dof] == d]]
        assert np.abs(fd).sum() > 0.0                 # the element kind is engaged
        # each element adds +F and -F to two columns: the sum cancels to rounding
        assert abs(fd.sum()) <= 1e-13 * np.abs(fd).sum()


@pytest.mark.parametrize("members", [2, 3])
def test_ensemble_derivative_is_each_members_derivative(loose_rub_prep, members):
    """Every member's derivative in an ensemble call equals its own single-member evaluation
    (the same sums in the same order)."""
    prep = loose_rub_prep
    rng = np.random.default_rng(members)
    n = prep.n_coordinates
    states = [_random_state(prep, rng) for _ in range(members)]
    S = np.array([s for s, _, _ in states])
    contacts = ContactState(np.array([o for _, o, _ in states]), np.array([c for _, _, c in states]),
                            np.full((members, 1), -1, np.int64), np.zeros((members, 0)))
    f, rub_out, dS = np.zeros((members, prep.lin.B_T.shape[0])), np.zeros((members, 2, 2)), np.zeros((members, 2 * n))
    state_derivative(0.3, S, prep.lin, prep.el, contacts, f, rub_out, dS)
    for m, (s, onset, contact) in enumerate(states):
        S1, c1 = _members(s, onset, contact)
        f1, r1, d1 = np.zeros((1, f.shape[1])), np.zeros((1, 2, 2)), np.zeros((1, 2 * n))
        state_derivative(0.3, S1, prep.lin, prep.el, c1, f1, r1, d1)
        np.testing.assert_array_equal(dS[m], d1[0])
