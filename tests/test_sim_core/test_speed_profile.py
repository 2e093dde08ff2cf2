"""Speed profiles (operating.profile): the scenario rules, the closed-form angles and keyphasor
events, the kernel's angle rotation, the imbalance force with its acceleration term, the
gyroscopic split, and the speed and keyphasor channels of a result (docs/model.md section 17).

Tolerances are stated with their reason."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from sim_core.angles import (KIN_ACCEL, KIN_COS, KIN_SIN, KIN_SPEED, REACH, angle_phases, angle_rows, angle_table,
                            half_step_rotations, kinematics_rows, rotate, steady_segment)
from sim_core.integrator import ForceElements, Schedule, advance, contact_state, nonlinear_forces, output_probes
from sim_core.linear_part import accumulate_columns, linear_part
from sim_core.presets import build_scenario
from sim_core.reference import numpy_pass_product
from sim_core.scenario import MAX_ANGULAR_ACCELERATION, ScenarioError
from sim_core.signatures.order_tracking import keyphasor_from_speed, result_keyphasor, steady_keyphasor
from sim_core.simulate import prepare, simulate
from sim_core.speed_profile import RotorProfile, keyphasor_pulses
from sim_core.stations import PROFILE_CHANNELS

DATA = pathlib.Path(__file__).parent / "data"
#: a run-up + dwell + coast-down table [s], [rad/s]
TABLE_T = [0.0, 0.3, 0.5, 0.9, 1.2]
TABLE_W = [150.0, 420.0, 420.0, 200.0, 90.0]
RAMP = {"operating.omega_L": 150.0, "operating.omega_H": 180.0, "operating.profile.kind": "ramp",
        "operating.profile.omega_L_end": 350.0, "operating.profile.omega_H_end": 420.0}


def errors_of(overrides: dict) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as info:
        build_scenario("paper", overrides=overrides)
    return info.value.errors


# ----------------------------------------------------------------------------- scenario rules
def test_default_profile_is_constant_and_dotted_overrides_set_a_ramp_and_a_table():
    assert build_scenario("paper").operating.profile.kind == "constant"
    ramp = build_scenario("paper", overrides={**RAMP, "simulation.duration": 10.0}).operating
    assert ramp.profile_speeds(10.0) == ([0.0, 10.0], [150.0, 350.0], [180.0, 420.0])
    table = build_scenario("paper", overrides={
        "operating.omega_L": 150.0, "operating.omega_H": 150.0, "operating.profile.kind": "table",
        "operating.profile.t": TABLE_T, "operating.profile.omega_L": TABLE_W, "operating.profile.omega_H": TABLE_W,
        "simulation.duration": TABLE_T[-1]})
    assert table.operating.profile_speeds(TABLE_T[-1])[1] == TABLE_W


@pytest.mark.parametrize(("overrides", "path", "fragment"), [
    ({"operating.profile.kind": "ramp"}, "operating.profile.omega_L_end", "required for profile kind 'ramp'"),
    ({"operating.profile.omega_L_end": 300.0}, "operating.profile.omega_L_end", "belongs to profile kind 'ramp'"),
    ({**RAMP, "operating.profile.omega_L_end": -50.0}, "operating.profile.omega_L_end", "sense of rotation"),
    ({**RAMP, "operating.profile.omega_H_end": 6000.0}, "operating.profile.omega_H_end", "less than or equal to 5000"),
    # 150 -> 4000 rad/s in 0.3 s: 1.28e4 rad/s^2
    ({**RAMP, "operating.profile.omega_L_end": 4000.0, "simulation.duration": 0.3, "simulation.discard": 0.1},
     "operating.profile.omega_L_end", f"within +-{MAX_ANGULAR_ACCELERATION:g} rad/s^2"),
    ({**RAMP, "operating.eta": 1.2}, "operating.eta", "only with profile kind 'constant'"),
    ({"operating.profile.kind": "table", "operating.profile.t": [0.0, 0.5], "operating.profile.omega_L": [200.0, 300.0],
      "operating.profile.omega_H": [240.0, 240.0]}, "operating.profile.t.1", "must be >= simulation.duration"),
    ({"operating.profile.kind": "table", "operating.profile.t": [0.0, 2.0, 1.5], "operating.profile.omega_L": [200.0] * 3,
      "operating.profile.omega_H": [240.0] * 3}, "operating.profile.t.2", "strictly increasing"),
    ({"operating.profile.kind": "table", "operating.profile.t": [0.1, 2.0], "operating.profile.omega_L": [200.0] * 2,
      "operating.profile.omega_H": [240.0] * 2}, "operating.profile.t.0", "must be 0"),
    ({"operating.profile.kind": "table", "operating.profile.t": [0.0, 2.0], "operating.profile.omega_L": [200.0] * 3,
      "operating.profile.omega_H": [240.0] * 2}, "operating.profile.omega_L", "has 3 values; t has 2"),
    ({"operating.profile.kind": "table", "operating.profile.t": [0.0, 2.0], "operating.profile.omega_L": [210.0, 200.0],
      "operating.profile.omega_H": [240.0] * 2}, "operating.profile.omega_L.0", "must equal operating.omega_L = 200.0"),
    ({"operating.profile.kind": "table", "operating.profile.t": [0.0] + [1.0 + i for i in range(1000)],
      "operating.profile.omega_L": [200.0] * 1001, "operating.profile.omega_H": [240.0] * 1001},
     "operating.profile.t", "at most 1000"),
    # 2X of 2000 rad/s needs 2.5 x 637 Hz = 1592 Hz; 1000 Hz is enough at the 200/240 start
    ({**RAMP, "operating.profile.omega_L_end": 2000.0, "simulation.sample_rate": 1000.0}, "simulation.sample_rate",
     "minimum"),
])
def test_profile_errors_name_the_field_path(overrides, path, fragment):
    errors = errors_of(overrides)
    assert path in [p for p, _ in errors], errors
    assert fragment in dict(errors)[path]


# ----------------------------------------------------------------------------- closed-form angles
def test_angle_and_keyphasor_events_exact_against_quadrature_over_a_table():
    """The piecewise-quadratic angle against adaptive quadrature of the piecewise-linear speed,
    and each event against a bracketing root of that quadrature: both to 1e-9 (quadrature and
    root tolerances; the closed form itself is exact to rounding)."""
    prof = RotorProfile(TABLE_T, TABLE_W)

    def speed(t):
        return float(np.interp(t, TABLE_T, TABLE_W))

    def angle(t):
        return sum(quad(speed, a, min(b, t), epsabs=1e-13, epsrel=1e-13)[0]
                   for a, b in zip(TABLE_T[:-1], TABLE_T[1:]) if a < t)

    for t in (0.1, 0.3, 0.41, 0.77, 1.2, 1.5):
        assert prof.angle(t) == pytest.approx(angle(t) + (t - 1.2) * 90.0 * (t > 1.2), abs=1e-9)
    events = prof.events(1.2)
    assert events[0] == 0.0 and np.all(np.diff(events) > 0)
    assert events.size == math.floor(angle(1.2) / (2 * math.pi)) + 1
    for k in (1, 7, 20, events.size - 1):
        root = brentq(lambda t: angle(t) - 2 * math.pi * k, events[k] - 0.01, events[k] + 0.01, xtol=1e-13)
        assert events[k] == pytest.approx(root, abs=1e-9)


def test_counter_rotation_and_a_stop_count_turns_in_the_rotor_sense():
    prof = RotorProfile([0.0, 1.0], [-300.0, 0.0])          # coast-down of a counter-rotating rotor to rest
    events = prof.events(2.0)
    assert events.size == math.floor(150.0 / (2 * math.pi)) + 1   # |theta| = 150 rad at rest
    np.testing.assert_allclose(prof.angle(events), -2 * math.pi * np.arange(events.size), atol=1e-9)
    assert RotorProfile([0.0], [0.0]).events(1.0).size == 0


def test_keyphasor_pulse_on_the_first_sample_at_or_after_each_event():
    t = np.arange(1, 11) * 0.1
    pulse = keyphasor_pulses(t, np.array([0.0, 0.05, 0.1, 0.35, 0.99]), 10.0)
    np.testing.assert_array_equal(pulse, [1, 0, 0, 1, 0, 0, 0, 0, 0, 1])   # 0.05 and 0.1 share t = 0.1


# ----------------------------------------------------------------------------- the kernel's angles
def _table_angles(knot_t, rotor_speeds, phases):
    """An AngleTable of one rotating angle at ``rotor_speeds`` plus the LP and HP rotor rows."""
    w = np.asarray(rotor_speeds, float)
    return angle_table(np.asarray(knot_t, float), np.column_stack([w, w, 0.5 * w]), np.array([phases, 0.0, 0.0]))


def _imbalance_elements(angles, me):
    def e(width, dtype):
        return np.zeros((0, width), dtype)
    return ForceElements(e(4, np.int64), e(4, np.int64), e(5, float), e(2, np.int64), e(2, np.int64), e(5, float),
                         e(4, np.int64), e(4, np.int64), e(11, float), np.array([[0, 1]], np.int64),
                         np.array([[me]]), angles)


def test_angle_rotation_over_a_sample_matches_the_exact_angle():
    """30 steps of rotation (the inner loop's recurrence) on a 1e4 rad/s^2 segment against
    the exact evaluation: round-off of 60 complex products, < 1e-12."""
    el = _imbalance_elements(_table_angles([0.0, 0.5], [100.0, 5100.0], 0.4), 1e-4)
    h, t = 3e-5, 0.123
    ph, exact = np.zeros((2, kinematics_rows(el.angles), 4)), np.zeros((kinematics_rows(el.angles), 4))
    rot = np.zeros((kinematics_rows(el.angles), 4))
    angle_phases(el.angles, t, ph[0])
    half_step_rotations(ph[0], h, rot)
    for k in range(60):
        rotate(ph[k % 2], rot, 0.5 * h, ph[(k + 1) % 2])
    angle_phases(el.angles, t + 30 * h, exact)
    np.testing.assert_allclose(ph[0], exact, rtol=1e-12, atol=1e-12)
    assert exact[0, KIN_ACCEL] == 1e4 and exact[0, KIN_SPEED] == pytest.approx(100.0 + 1e4 * (t + 30 * h))


def test_half_step_rotations_of_a_steady_segment_are_the_same_at_every_instant():
    """The step loop computes the half-step rotations once per segment where no angle
    accelerates (``steady_segment``): there they are the same, bit for bit, at any instant and
    after any number of rotations; a segment that accelerates is not steady.  ``angle_rows``
    of some rows is ``angle_phases`` on them."""
    angles = _table_angles([0.0, 0.2, 0.5, 0.7], [100.0, 100.0, 400.0, 400.0], 0.3)
    assert steady_segment(angles, 0.1) and not steady_segment(angles, 0.3) and steady_segment(angles, 0.6)
    assert steady_segment(angles, 0.9)                            # constant after the last knot
    h = 3e-5
    rows = kinematics_rows(angles)
    first, later, ph = np.zeros((rows, 4)), np.zeros((rows, 4)), np.zeros((2, rows, 4))
    for t0, t1 in ((0.01, 0.17), (0.55, 0.69)):
        angle_phases(angles, t0, ph[0])
        half_step_rotations(ph[0], h, first)
        for k in range(41):                                       # rotations leave them as they are
            rotate(ph[k % 2], first, 0.5 * h, ph[(k + 1) % 2])
        angle_phases(angles, t1, ph[0])
        half_step_rotations(ph[0], h, later)
        assert np.array_equal(first, later)
    angle_phases(angles, 0.3, ph[0])
    half_step_rotations(ph[0], h, first)
    angle_phases(angles, 0.4, ph[1])
    half_step_rotations(ph[1], h, later)
    assert not np.array_equal(first[:, :2], later[:, :2])
    some = np.full((rows, 4), np.nan)
    angle_rows(angles, 0.4, some, 1, 2)
    assert np.array_equal(some[1], ph[1, 1]) and np.isnan(some[[0, 2]]).all()


def test_imbalance_force_with_acceleration_against_the_mass_acceleration():
    """m e (w^2 cos + a sin, w^2 sin - a cos) = -(m e) d2/dt2 (cos, sin)(theta): the kernel's force
    against a central difference of the eccentric mass's position (step 2e-6 s: truncation
    (w dt)^2 / 12 < 1e-6 relative); the acceleration term is 0.4 % of the force here, so the
    1e-5 tolerance sees it."""
    me, phase = 2e-4, 0.7
    knots, speeds = [0.0, 0.2, 0.6], [300.0, 1500.0, 700.0]
    el = _imbalance_elements(_table_angles(knots, speeds, phase), me)
    prof = RotorProfile(knots, speeds)
    for t in (0.05, 0.33):
        ph = np.zeros((kinematics_rows(el.angles), 4))
        angle_phases(el.angles, t, ph)
        f, rub_out = np.zeros(2), np.zeros((1, 2))
        nonlinear_forces(np.zeros(4), 2, el, ph, contact_state(1, el)._replace(
            onset=np.zeros((1, 1)), touching=np.zeros((1, 1), np.bool_), loose_branch=np.full(1, -1),
            accel=np.zeros(0)), f, rub_out)
        dt = 2e-6
        pos = [np.array([math.cos(a), math.sin(a)]) for a in prof.angle(np.array([t - dt, t, t + dt])) + phase]
        expected = -me * (pos[0] - 2 * pos[1] + pos[2]) / dt**2
        tolerance = 1e-5 * np.abs(expected).max()
        np.testing.assert_allclose(f, expected, rtol=0, atol=tolerance)
        w, alpha, angle = prof.speed(t), prof.alpha[prof.segment(t)], prof.angle(t) + phase
        without_acceleration = me * w * w * np.array([math.cos(angle), math.sin(angle)])
        assert np.abs(without_acceleration - expected).max() > 10 * tolerance
        np.testing.assert_allclose(f, me * np.array([w * w * math.cos(angle) + alpha * math.sin(angle),
                                                     w * w * math.sin(angle) - alpha * math.cos(angle)]), rtol=1e-12)


class GyroOscillator:
    """x, y of a mass on isotropic springs with a gyroscopic coupling g omega(t) (skew) and an
    imbalance on a ramp-then-dwell speed: a plain-numpy RK4 twin of the kernel's varying-speed path."""

    m, k, c, g, me, phase = 2.0, 2.0e5, 40.0, 0.01, 1e-4, 0.3
    knots, speeds = [0.0, 0.05, 0.2], [100.0, 400.0, 250.0]

    def __init__(self, knots=None):
        if knots is not None:
            self.knots = knots
        m = self.m
        self.lin = linear_part(np.array([[self.k / m, 0, self.c / m, 0], [0, self.k / m, 0, self.c / m]]),
                               np.eye(2) / m, np.zeros(2),
                               gyro=[np.array([[0.0, self.g], [-self.g, 0.0]]) / m, np.zeros((2, 2))])
        self.el = _imbalance_elements(_table_angles(self.knots, self.speeds, self.phase), self.me)
        self.prof = RotorProfile(self.knots, self.speeds)

    def derivative(self, t, s, segment_time=None):
        """The state derivative at t, with the acceleration of the segment holding
        ``segment_time`` (default t): a step's end takes the segment its reach holds."""
        segment = self.prof.segment(t if segment_time is None else segment_time)
        w, alpha = float(self.prof.speed(t)), float(self.prof.alpha[segment])
        a = float(self.prof.angle(t)) + self.phase
        force = self.me * np.array([w * w * math.cos(a) + alpha * math.sin(a), w * w * math.sin(a) - alpha * math.cos(a)])
        x, v = s[:2], s[2:]
        gyro = w * self.g * np.array([v[1], -v[0]])
        return np.concatenate([v, (force - self.k * x - self.c * v - gyro) / self.m])

    def numpy_rk4(self, h, steps):
        s, out, t = np.zeros(4), [], 0.0
        for i in range(steps):
            k1 = self.derivative(t, s)
            k2 = self.derivative(t + h / 2, s + h / 2 * k1)
            k3 = self.derivative(t + h / 2, s + h / 2 * k2)
            k4 = self.derivative(t + h, s + h * k3, t + h * REACH)
            s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t = (i + 1) * h
            out.append(s[:2].copy())
        return np.array(out)

    def kernel(self, h, n_samples, steps_per_sample):
        S = np.zeros((1, 4))
        buf = np.zeros((1, n_samples, 2))
        status = advance(S, Schedule(0.0, h, n_samples * steps_per_sample, 1.0 / (h * steps_per_sample), 0, 0), self.lin,
                         self.el, contact_state(1, self.el),
                         output_probes(np.eye(2), 1.0, np.arange(2)), buf)
        assert status[0] == 0
        return buf[0]


def test_varying_speed_kernel_matches_a_numpy_rk4_twin():
    """Same RK4 at the same step (1e-4 s, 5 per sample) through two knots: the kernel's rotated
    angles, split gyroscopic term and acceleration term agree with the exact-trig numpy twin to
    round-off (1e-9 of the peak over 2000 steps)."""
    osc = GyroOscillator()
    h, spp, n = 1e-4, 5, 400
    got = osc.kernel(h, n, spp)
    ref = osc.numpy_rk4(h, n * spp)[spp - 1::spp]
    assert np.abs(ref).max() > 1e-7
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    # the gyroscopic coupling matters at this size: without it the answer moves by > 1e-4
    osc.g = 0.0
    assert np.abs(osc.numpy_rk4(h, n * spp)[spp - 1::spp] - ref).max() > 1e-4 * np.abs(ref).max()


@pytest.mark.parametrize("last_knot", [0.1255, 0.1254])
def test_a_dwell_after_a_knot_a_step_misses_by_round_off_keeps_its_speed(last_knot):
    """The last knot, then 0.0346 s of dwell at constant speed.  At 0.1254 s the step that ends
    there has t + h = 1253 * 1e-4 + 1e-4 one round-off short of the knot: its end was once
    evaluated in the ramp's segment, and the dwell, whose rotations are kept, went on turning
    the angles with the ramp's acceleration (6.7 % of the peak off the twin over the dwell).
    Both knots now agree with the exact-trig twin to round-off."""
    osc = GyroOscillator([0.0, 0.05, last_knot])
    h, spp, n = 1e-4, 5, 320
    last_step = round(last_knot / h) - 1                   # the step that ends at the knot
    assert (last_step * h + h < last_knot) == (last_knot == 0.1254)
    got = osc.kernel(h, n, spp)
    ref = osc.numpy_rk4(h, n * spp)[spp - 1::spp]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())


# ----------------------------------------------------------------------------- whole runs
SHORT = {"simulation.duration": 0.02, "simulation.discard": 0.0}


def test_constant_profile_equals_the_previous_kernel():
    """loose_rub over 0.02 s against the channels the kernel before speed profiles wrote (same
    arithmetic: the constant profile folds the gyroscopic terms into A and rotates by the
    same increments), up to 1e-9 of each channel's peak.  At that kernel's step,
    three per 10 kHz sample: every sample is then a step's end, where the output interpolant
    is the end state itself.  The stored file was written on another CPU: the model's linear
    algebra (OpenBLAS and LAPACK choose their kernels by CPU) rounds the reduced matrices
    differently there, and the contacts amplify that.  Measured: 1.9e-14 of the peak on the
    machine that wrote it; on an AMD EPYC, with both this kernel and its predecessor (1d62022),
    8.5e-12 (displacements) and 6.7e-11 (rub_H.force); a change of the force laws or the step
    moves the channels by far more (1e-6 and up)."""
    result = simulate(build_scenario("loose_rub", overrides={**SHORT, "simulation.step": 1e-4 / 3}))
    with np.load(DATA / "previous_kernel_loose_rub.npz") as previous:
        for name in previous.files:
            np.testing.assert_allclose(result.channels[name], previous[name], rtol=0,
                                       atol=1e-9 * max(np.abs(previous[name]).max(), 1e-30), err_msg=name)


def test_a_constant_table_takes_the_varying_path_and_agrees_with_the_constant_profile():
    """The split gyroscopic terms (A without them, omega(t) M^-1 G per rotor) at a speed that
    does not change equal the folded ones to round-off (1e-9 of the peak on the healthy paper
    preset over 0.02 s; the only difference is the order of the additions)."""
    constant = simulate(build_scenario("paper", overrides=SHORT))
    table = build_scenario("paper", overrides={**SHORT, "operating.profile.kind": "table", "operating.profile.t": [0.0, 1.0],
                                               "operating.profile.omega_L": [200.0, 200.0],
                                               "operating.profile.omega_H": [240.0, 240.0]})
    assert prepare(table).lin.G_T.shape[0] == 2 and prepare(build_scenario("paper", overrides=SHORT)).lin.G_T.shape[0] == 0
    varying = simulate(table)
    for name in ("LP_turbine_disc.x", "HP_turbine_disc.y", "bearing3_pedestal.x"):
        peak = np.abs(constant.channels[name]).max()
        np.testing.assert_allclose(varying.channels[name], constant.channels[name], rtol=0, atol=1e-9 * peak)


@pytest.fixture(scope="module")
def ramp_result():
    return simulate(build_scenario("paper", overrides={**RAMP, "simulation.duration": 0.3, "simulation.discard": 0.1}))


def test_speed_channels_equal_the_profile_and_keyphasor_events_are_exact(ramp_result):
    r = ramp_result
    assert set(PROFILE_CHANNELS) <= set(r.channels)
    for rotor, start, end in (("L", 150.0, 350.0), ("H", 180.0, 420.0)):
        np.testing.assert_allclose(r.channels[f"speed_{rotor}"], start + (end - start) * r.t / 0.3, rtol=1e-13)
        events = result_keyphasor(r, rotor)
        # the speed is linear between samples: trapezoidal integration of the channel is exact too
        from_channel = keyphasor_from_speed(r.t, r.channels[f"speed_{rotor}"],
                                            angle0=RotorProfile([0.0, 0.3], [start, end]).angle(r.t[0]))
        np.testing.assert_allclose(events[events >= r.t[0]][:from_channel.size], from_channel, atol=1e-9)
        pulse = r.channels[f"keyphasor_{rotor}"]
        assert set(np.unique(pulse)) == {0.0, 1.0}
        np.testing.assert_array_equal(np.flatnonzero(pulse), np.searchsorted(r.t, events[events <= r.t[-1]]))
    with pytest.raises(ValueError, match="not constant"):
        steady_keyphasor(r, "L")


def test_a_run_up_is_flagged_speed_varies_and_a_constant_run_is_not(ramp_result):
    flagged = [w for w in ramp_result.warnings if w["code"] == "speed_varies"]
    assert [w["channel"] for w in flagged] == ["speed_L", "speed_H"]
    constant = simulate(build_scenario("paper", overrides={"simulation.duration": 0.1, "simulation.discard": 0.0}))
    assert not [w for w in constant.warnings if w["code"] == "speed_varies"]
    np.testing.assert_array_equal(constant.channels["speed_L"], 200.0)
    np.testing.assert_allclose(result_keyphasor(constant, "H"), steady_keyphasor(constant, "H"), atol=1e-12)


def test_step_comes_from_the_fastest_speeds_of_the_profile():
    """Gyroscopic stiffening raises the highest forward mode with |omega|: a ramp to 2000 rad/s
    has a shorter or equal step than its constant start."""
    start = prepare(build_scenario("paper", overrides={"operating.omega_L": 150.0, "operating.omega_H": 180.0}))
    ramp = prepare(build_scenario("paper", overrides={**RAMP, "operating.profile.omega_L_end": 2000.0,
                                                      "operating.profile.omega_H_end": 2400.0}))
    assert ramp.omega_max > start.omega_max


def test_a_rotor_with_more_passes_than_all_columns_has_fits():
    """A rotor's columns 0-46 of 48 make 11 passes of four and 3 single columns, more passes
    than the 12 over all 48: the pass rows are sized by the rotors' own (this once raised), and
    the product over them equals the dense one to round-off (the single columns group apart)."""
    n, rng = 48, np.random.default_rng(3)
    gyro = np.zeros((n, n))
    gyro[:47, :47] = rng.normal(size=(47, 47))
    part = linear_part(np.zeros((n, 2 * n)), np.zeros((n, 1)), np.zeros(n), [gyro, np.zeros((n, n))])
    assert [tuple(c) for c in part.G_cols] == [(0, 47), (0, 0)] and part.G_rows.shape == (2, 14, 2)
    values, start = rng.normal(size=(2, n)), rng.normal(size=(2, n + 2))
    dense, over_rows = start.copy(), start.copy()
    numpy_pass_product(part.G_T[0], values, -1.5, dense, 2)
    accumulate_columns(part.G_T[0, :47], values[:, :47], -1.5, over_rows, 2, part.G_rows[0])
    np.testing.assert_allclose(over_rows, dense, rtol=0, atol=1e-12 * np.abs(dense).max())


def test_passes_over_their_components_rows_equal_the_dense_products_bit_for_bit():
    """The coordinates come ordered by structural component (the LP rotor's 20, the HP rotor's
    12, the casings' and pedestals' 16), so each pass of four columns of the linear part runs
    over its component's rows alone, widened to blocks of 8 (``pass_rows``): 1792 of A's 4608
    entries, 448 of B's 1344, a rotor's gyroscopic terms on its own rows and over its own
    velocities' columns (``G_cols``: the LP rotor's 5 passes, the HP rotor's 3), a pass of zeros not
    at all.  Each product equals the dense one (``numpy_pass_product``, every row and every
    column) bit for bit: the run-up's own A, B and G, and a random pattern whose size leaves two
    single columns after the passes of four, for three members together, each equal to itself
    alone."""
    prep = prepare(build_scenario("loose_rub", overrides={**RAMP, "simulation.duration": 0.5, "simulation.discard": 0.1}))
    lin = prep.lin
    assert prep.coordinate_names[:2] == ["LP_node0.x", "LP_node0.y"] and prep.coordinate_names[20] == "HP_node0.x"
    assert [tuple(r) for r in lin.A_rows[:12]] == [(0, 24)] * 5 + [(16, 32)] * 3 + [(32, 40)] + [(32, 48)] * 3
    assert 4 * int(np.diff(lin.A_rows.astype(np.int64)).sum()) == 1792
    assert 4 * int(np.diff(lin.B_rows.astype(np.int64)).sum()) == 448
    assert {tuple(r) for r in lin.G_rows[0] if r[1] > r[0]} == {(0, 24)}
    assert {tuple(r) for r in lin.G_rows[1] if r[1] > r[0]} == {(16, 32)}
    assert [tuple(c) for c in lin.G_cols] == [(0, 20), (20, 32)]
    assert [int((r[:, 1] > r[:, 0]).sum()) for r in lin.G_rows] == [5, 3]
    rng = np.random.default_rng(7)
    n = 50
    pattern = np.zeros((n, n))
    own = np.arange(17, 30)
    pattern[np.ix_(own, own)] = rng.normal(size=(13, 13))
    pattern[n - 1, own] = 0.5                                # a single column after the passes
    odd = linear_part(np.zeros((n, 2 * n)), np.zeros((n, 1)), np.zeros(n), [pattern.T])
    assert tuple(odd.G_cols[0]) == (16, 50)                  # columns 17-29 and 49, from 16
    assert [tuple(r) for r in odd.G_rows[0][[0, 1, 3, 8, 9]]] == [(16, 32), (16, 32), (16, 32), (0, 0), (16, 32)]
    gyroscopic = [(part.G_T[r], part.G_rows[r], part.G_cols[r]) for part in (lin, odd) for r in range(part.G_T.shape[0])]
    cases = [(lin.A_T, lin.A_rows, (0, lin.A_T.shape[0])), (lin.B_T, lin.B_rows, (0, lin.B_T.shape[0]))] + gyroscopic
    for columns, rows, (first, end) in cases:
        count, size = columns.shape
        values = rng.normal(size=(3, count))
        start = rng.normal(size=(3, 2 + size))               # the update goes to columns 2..
        dense, over_rows = start.copy(), start.copy()
        numpy_pass_product(columns, values, -203.7, dense, 2)
        columns, values = columns[first:end], values[:, first:end]     # the columns a pass runs over
        accumulate_columns(columns, values, -203.7, over_rows, 2, rows)
        assert np.array_equal(dense, over_rows) and not np.array_equal(dense, start)
        assert np.array_equal(dense[:, :2], start[:, :2])
        for m in range(3):
            alone = start[m:m + 1].copy()
            accumulate_columns(columns, values[m:m + 1], -203.7, alone, 2, rows)
            assert np.array_equal(alone[0], over_rows[m])
