"""Time simulation: scenario -> model -> (reduced) linear part + force elements -> RK4 -> result.

The run starts from the static equilibrium plus the linear steady-state imbalance response
(bearings linearised), scaled down where that orbit would pass through a rub gap
(``gap_limited``, the default: the unlimited linear orbit put the HP turbine disc ~5x beyond
its gap at t = 0, and those first impacts selected the attractor), so the discarded
transient only has to absorb the nonlinear mismatch; the slowest linear decay time is
reported with the result.  The time step is a
share (``simulation.step_safety``) of the RK4 stability limit ``2 sqrt(2) / |lambda|_max``
of the linearised reduced system, whatever the sample rate: the output samples between step
ends are interpolated (:func:`sim_core.integrator._write_sample`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import scipy.linalg as sla

from .blas import single_threaded
from .forces import bearing_parameters, rub_parameters
from .angles import angle_table
from .integrator import (ALPHA_STABILITY, METHOD_ALPHA, METHOD_RK4, RHO_B, STATUS_NONFINITE, STATUS_OK, ForceElements,
                         Schedule, advance, contact_state, output_probes)
from .linear_part import LinearPart, linear_part
from .linear import boundary_dofs, nonlinear_linearization, state_matrix, static_equilibrium
from .model import ROTORS, RotorModel, build_model
from .reduction import Reduction, craig_bampton, identity_reduction
from .result import SimulationResult
from .scenario import Scenario
from .speed_profile import RotorProfile, profile_channels, rotor_profiles
from .signatures.validity import validity_warnings
from .stations import OUTPUT_STATIONS

#: a coordinate beyond this displacement [m] ends the run as diverged (250x the default gaps)
DIVERGENCE_BOUND = 5e-3
#: RK4's stability limit on the imaginary axis, |h lambda| <= 2 sqrt(2)
RK4_STABILITY = 2.0 * math.sqrt(2.0)
#: each method's kernel code and stability limit |h omega| (``simulation.method``)
METHODS = {"rk4": (METHOD_RK4, RK4_STABILITY), "generalized_alpha": (METHOD_ALPHA, ALPHA_STABILITY)}
RUB_CHANNELS = ("rub_L", "rub_H")
#: the gap-limited start scales the linear steady orbit so that no disc comes nearer its casing
#: than this share of the gap: it starts inside the clearance it rubs against, with no impact
#: energy the running machine would not have
GAP_LIMITED_SHARE = 0.9
#: progress is reported (and the caller may stop the run) after chunks of at most this many
#: steps: ~0.1 s of wall time, whatever the step, so heartbeats and time limits keep working [-]
CHUNK_STEPS = 2048
#: an automatic step that diverges is tried again at this share of itself, at most STEP_RETRIES
#: times (``loose_rub`` at 275/275 rad/s from the linear steady orbit: a dry whirl driving the
#: LP disc 1.2 mm through its 20 um gap diverges at 0.75 and 0.8 of the limit, not at 0.7, 0.6)
STEP_RETRY_SHARE = 0.75
STEP_RETRIES = 2

METHOD_NAMES = {"rk4": "classical RK4",
                "generalized_alpha": f"explicit generalized-alpha (rho_b = {RHO_B}, one force evaluation per step)"}
METHOD = ("{}, fixed step from the highest linearised eigenfrequency; steps split at "
          "looseness dead-zone crossings (cubic Hermite location); blade contact onsets located "
          "inside the step by linear interpolation; output samples from the cubic Hermite interpolant of each "
          "step's end states")


class SimulationDiverged(RuntimeError):
    def __init__(self, time_s: float, channel: str, reason: str):
        self.time_s, self.channel, self.reason = time_s, channel, reason
        super().__init__(f"simulation diverged at t = {time_s:.6f} s: {reason} in {channel}")


@dataclass
class PreparedRun:
    """Everything the kernel needs, plus facts for the result."""

    scenario: Scenario
    model: RotorModel
    reduction: Reduction
    lin: LinearPart
    el: ForceElements
    R: np.ndarray                 # output rows: station channels = R @ p
    channel_names: list[str]
    coordinate_names: list[str]   # name of each checked boundary coordinate
    bound_idx: np.ndarray
    s0: np.ndarray                # initial state of member 1
    S0: np.ndarray                # initial states of every ensemble member (members, 2n)
    step: float
    omega_max: float
    slowest_decay_time: float
    info: dict = field(default_factory=dict)

    @property
    def n_coordinates(self) -> int:
        return self.lin.A_T.shape[1]

    @property
    def method(self) -> int:
        """The kernel's code of ``simulation.method``."""
        return METHODS[self.scenario.simulation.method][0]

    def with_step(self, step: float) -> "PreparedRun":
        """The same run at another step [s] (nothing else depends on it)."""
        limit = METHODS[self.scenario.simulation.method][1]
        return replace(self, step=step, info={**self.info, "step": step,
                                              "stability_share": step * self.omega_max / limit})


def _rub_linear_stiffness(model: RotorModel, n: int) -> np.ndarray:
    """Contact stiffness of blades pressed by the linearisation deflection (step estimate)."""
    K = np.zeros((n, n))
    for rub in model.rubs:
        k = 1.5 * rub.stiffness * math.sqrt(model.linearization_deflection) * rub.n_blades / 2.0
        for d in ("x", "y"):
            i, j = getattr(rub.disc, d), getattr(rub.casing, d)
            K[i, i] += k
            K[j, j] += k
            K[i, j] -= k
            K[j, i] -= k
    return K


def demanding_speeds(profile: dict[str, RotorProfile], duration: float) -> list[dict[str, float]]:
    """The speeds [rad/s] at which the step is checked: the start, the end of the run and the
    knots inside it where either rotor is fastest (the speeds are piecewise linear, so their
    magnitudes peak at those instants)."""
    L, H = profile["L"], profile["H"]
    instants = [0.0, duration]
    for rotor in (L, H):
        inside = rotor.t[rotor.t <= duration]
        instants.append(float(inside[np.argmax(np.abs(rotor.speed(inside)))]))
    out = []
    for t in instants:
        speeds = {"LP": float(L.speed(t)), "HP": float(H.speed(t))}
        if speeds not in out:
            out.append(speeds)
    return out


def prepare(scenario: Scenario) -> PreparedRun:
    """Model, reduction, linear part, step, force elements and initial state of a run.

    The dense algebra runs with BLAS/LAPACK on one thread (:mod:`sim_core.blas`): the
    matrices are small, and the default thread pools cost more than they give.
    """
    with single_threaded():
        prep = _prepare(scenario)
    prep.info["blas_threads"] = 1
    return prep


def _prepare(scenario: Scenario) -> PreparedRun:
    model = build_model(scenario)
    s = model.structure
    sim = scenario.simulation
    bnd = boundary_dofs(model)
    # coordinates by structural component: the linear part's passes stay in their own rows
    red = (craig_bampton(s.M, s.K, bnd, sim.reduction.cutoff_hz) if sim.reduction.enabled
           else identity_reduction(s.n_dof)).by_component([s.M, s.K, s.C, *s.G.values()])
    coord = red.coordinate_of()
    col = {int(d): j for j, d in enumerate(bnd)}
    T = red.T
    Mr = red.project(s.M)
    D = red.project(s.damping_matrix(model.speeds))     # at the start speeds
    Kr = red.project(s.K)
    Minv = sla.inv(Mr)
    Minv = 0.5 * (Minv + Minv.T)
    B = np.ascontiguousarray(Minv[:, [coord[int(d)] for d in bnd]])
    f_ext = np.zeros(s.n_dof) if model.gravity_force is None else model.gravity_force
    profile = rotor_profiles(scenario.operating, sim.duration)
    if scenario.operating.profile.kind == "constant":
        lin = linear_part(Minv @ np.hstack([Kr, D]), B, Minv @ (T.T @ f_ext))
    else:
        # docs/model.md section 17: the speed-independent damping in A, the gyroscopic
        # accelerations per unit speed of each rotor projected once, scaled in the kernel
        gyro = [Minv @ red.project(s.G[rotor]) for rotor in ROTORS]
        lin = linear_part(Minv @ np.hstack([Kr, red.project(s.C)]), B, Minv @ (T.T @ f_ext), gyro)

    # static state and the linearised system (bearings, loose pedestal) in reduced coordinates
    q_static = static_equilibrium(model)
    K_nl, C_nl = nonlinear_linearization(model, q_static if model.gravity_force is not None else None,
                                         model.linearization_deflection)
    K_lin = Kr + red.project(K_nl)
    D_lin = D + red.project(C_nl)
    p_static = sla.solve(Mr, T.T @ (s.M @ q_static), assume_a="sym")   # M-orthogonal projection

    # stable step from the fastest linearised mode (with rub contacts pressed when rub is on), at
    # the profile's most demanding speeds (gyroscopic stiffening raises the forward modes with |omega|)
    K_step = K_lin + red.project(_rub_linear_stiffness(model, s.n_dof))
    omega_max = 0.0
    for speeds in demanding_speeds(profile, sim.duration):
        D_at = D_lin if speeds == model.speeds else red.project(s.damping_matrix(speeds) + C_nl)
        omega_max = max(omega_max, float(np.abs(sla.eigvals(state_matrix(Mr, K_step, D_at))).max()))
    lam_slow = sla.eigvals(state_matrix(Mr, K_lin, D_lin))
    decay_rates = -lam_slow.real[np.abs(lam_slow.imag) > 1e-6]
    slowest_decay = float(math.log(100.0) / decay_rates.min()) if decay_rates.size else 0.0
    stability = METHODS[sim.method][1]
    step = sim.step if sim.step is not None else sim.step_safety * stability / omega_max

    # force elements
    def dof_pairs(stations):
        return [getattr(st, d) for st in stations for d in ("x", "y")]

    bearing_dof, bearing_col, bearing_par = [], [], []
    for b in model.bearings:
        dofs = dof_pairs((b.inner, b.outer))
        bearing_dof.append([coord[d] for d in dofs])
        bearing_col.append([col[d] for d in dofs])
        bearing_par.append(bearing_parameters(b.n_balls, b.clearance, b.contact_stiffness))
    loose_dof, loose_col, loose_par = [], [], []
    for lp in model.looseness:
        dofs = [lp.pedestal.x, lp.casing.x]
        loose_dof.append([coord[d] for d in dofs])
        loose_col.append([col[d] for d in dofs])
        loose_par.append([lp.k_p1, lp.c_p1, lp.k_p2, lp.c_p2, lp.delta_1])
    rub_dof, rub_col, rub_par = [], [], []
    for rub in model.rubs:
        dofs = dof_pairs((rub.disc, rub.casing))
        rub_dof.append([coord[d] for d in dofs])
        rub_col.append([col[d] for d in dofs])
        # gaps are measured from the static position of the disc relative to its casing
        offset = (q_static[rub.disc.x] - q_static[rub.casing.x], q_static[rub.disc.y] - q_static[rub.casing.y])
        rub_par.append(rub_parameters(rub.n_blades, rub.gap, rub.stiffness, rub.friction, rub.restitution,
                                      rub.tip_radius, rub.grazing_velocity, offset))
    imb_col, imb_par = [], []
    for imb in model.imbalances:
        imb_col.append([col[imb.disc.x], col[imb.disc.y]])
        imb_par.append([imb.mass_eccentricity])

    def arr(rows, width, dtype):
        return np.ascontiguousarray(np.array(rows, dtype=dtype).reshape(len(rows), width))

    # every rotating angle at every knot of the profile: cages, first blades, imbalances, rotors
    knot_speeds = []
    for w_L, w_H in zip(profile["L"].w, profile["H"].w):
        at = {"LP": float(w_L), "HP": float(w_H)}
        knot_speeds.append([b.cage_speed(at) for b in model.bearings] + [at[rub.rotor] for rub in model.rubs]
                           + [at[imb.rotor] for imb in model.imbalances] + [at[rotor] for rotor in ROTORS])
    angles = angle_table(profile["L"].t, np.array(knot_speeds), np.array(
        [0.0] * (len(model.bearings) + len(model.rubs)) + [imb.phase for imb in model.imbalances] + [0.0, 0.0]))
    el = ForceElements(
        arr(bearing_dof, 4, np.int64), arr(bearing_col, 4, np.int64), arr(bearing_par, 5, float),
        arr(loose_dof, 2, np.int64), arr(loose_col, 2, np.int64), arr(loose_par, 5, float),
        arr(rub_dof, 4, np.int64), arr(rub_col, 4, np.int64), arr(rub_par, 11, float),
        arr(imb_col, 2, np.int64), arr(imb_par, 1, float), angles)

    # initial state: static + (gap-limited) linear steady-state imbalance response
    n = Mr.shape[0]
    p0 = p_static.copy()
    v0 = np.zeros(n)
    initial_scale = 0.0
    if sim.initial_state in ("linear_steady", "gap_limited"):
        orbit_p, orbit_v = np.zeros(n), np.zeros(n)
        reach = np.zeros(len(model.rubs))     # bound on each disc's orbit radius relative to its casing
        for imb in model.imbalances:
            w = model.speeds[imb.rotor]
            if w == 0.0 or imb.mass_eccentricity == 0.0:
                continue
            F = np.zeros(n, complex)
            amp = imb.mass_eccentricity * w * w * np.exp(1j * imb.phase)
            F[coord[imb.disc.x]] += amp           # Re(F e^{iwt}) = me w^2 (cos, sin)(wt + phase)
            F[coord[imb.disc.y]] += -1j * amp
            P = sla.solve(K_lin - w * w * Mr + 1j * w * D_lin, F)
            orbit_p += P.real
            orbit_v += (1j * w * P).real
            for r, rub in enumerate(model.rubs):
                reach[r] += math.hypot(abs(P[coord[rub.disc.x]] - P[coord[rub.casing.x]]),
                                       abs(P[coord[rub.disc.y]] - P[coord[rub.casing.y]]))
        initial_scale = 1.0
        if sim.initial_state == "gap_limited":
            for rub, r in zip(model.rubs, reach):
                if r > 0.0:
                    initial_scale = min(initial_scale, GAP_LIMITED_SHARE * rub.gap / r)
        p0 += initial_scale * orbit_p
        v0 += initial_scale * orbit_v
    lp_disc = s.stations["LP_turbine_disc"]
    p0[coord[lp_disc.x]] += sim.initial_offset

    names, rows = [], []
    for st_name in OUTPUT_STATIONS:
        st = s.stations[st_name]
        for d in ("x", "y"):
            names.append(f"{st_name}.{d}")
            rows.append(T[getattr(st, d)])
    full_names = {getattr(st, d): f"{st.name}.{d}" for st in s.stations.values() for d in ("x", "y")}
    bound_idx = np.array(sorted(coord.values()), dtype=np.int64)
    s0 = np.concatenate([p0, v0])
    S0 = np.repeat(s0[None, :], sim.ensemble.size, axis=0)
    perturbed = [coord[int(d)] for d in red.boundary]     # each DOF its draw, whatever its coordinate
    for k in range(1, sim.ensemble.size):        # member 1 unperturbed; fixed seeds: reproducible
        S0[k, perturbed] += sim.ensemble.spread * np.random.default_rng(k).standard_normal(len(perturbed))
    inv_coord = {c: d for d, c in coord.items()}
    return PreparedRun(
        scenario=scenario, model=model, reduction=red, lin=lin, el=el,
        R=np.ascontiguousarray(np.array(rows)), channel_names=names,
        coordinate_names=[full_names.get(inv_coord.get(i, -1), f"coordinate {i}") for i in range(n)],
        bound_idx=bound_idx, s0=s0, S0=S0, step=step,
        omega_max=omega_max, slowest_decay_time=slowest_decay,
        info={
            "method": METHOD.format(METHOD_NAMES[sim.method]),
            "step": step,
            "highest_linearized_frequency_hz": omega_max / (2 * math.pi),
            "stability_share": step * omega_max / stability,
            "coordinates": n,
            "full_dofs": s.n_dof,
            "reduction": {
                "enabled": sim.reduction.enabled, "cutoff_hz": red.cutoff_hz, "modes": red.n_modes,
                "boundary_dofs": int(bnd.size),
                "highest_kept_mode_hz": red.highest_kept_hz, "lowest_dropped_mode_hz": red.lowest_dropped_hz,
            },
            "initial_state": sim.initial_state,
            "initial_orbit_scale": initial_scale,
            "ensemble": {"size": sim.ensemble.size, "spread_m": sim.ensemble.spread},
            "transient": {"discarded_s": sim.discard, "slowest_linear_decay_to_1pct_s": slowest_decay},
            "divergence_bound_m": DIVERGENCE_BOUND,
            "bearing_frequencies": {
                b.name: {"cage": b.cage_speed(model.speeds),
                         "varying_compliance": b.n_balls * abs(b.cage_speed(model.speeds))}
                for b in model.bearings},
        })


ProgressCallback = Callable[[float], None]


def planned_steps(duration: float, sample_rate: float, step: float) -> int:
    """Integration steps of a run: up to its last output sample, the instant round(duration x
    sample_rate) / sample_rate [s] (a step reaching it to within 1e-9 of a step holds it)."""
    return max(1, math.ceil(round(duration * sample_rate) / sample_rate / step - 1e-9))


def run(prep: PreparedRun, progress: ProgressCallback | None = None) -> SimulationResult:
    """Integrate a prepared run (every ensemble member in one kernel call per chunk);
    ``progress(share of simulated time done)`` between chunks of at most :data:`CHUNK_STEPS`
    steps (an exception it raises stops the run there)."""
    sim = prep.scenario.simulation
    fs = sim.sample_rate
    n_total = int(round(sim.duration * fs))
    n_discard = int(round(sim.discard * fs))
    n_steps = planned_steps(sim.duration, fs, prep.step)
    n_out = prep.R.shape[0]
    n_rub = prep.el.rub_dof.shape[0]
    S = prep.S0.copy()
    members = S.shape[0]
    contacts = contact_state(members, prep.el, prep.n_coordinates)
    probes = output_probes(prep.R, DIVERGENCE_BOUND, prep.bound_idx)
    # the kernel writes the kept samples straight into this (one compiled signature for any size)
    stored = np.zeros((members, n_total - n_discard, n_out + 2 * n_rub))
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    done, next_sample = 0, 0
    while done < n_steps:
        count = min(CHUNK_STEPS, n_steps - done)
        status, next_sample, taken, member, idx = advance(
            S, Schedule(done * prep.step, prep.step, count, fs, next_sample, n_discard, prep.method), prep.lin, prep.el,
            contacts, probes, stored)
        if status != STATUS_OK:
            reason = ("non-finite state" if status == STATUS_NONFINITE
                      else f"displacement beyond {DIVERGENCE_BOUND} m")
            if members > 1:
                reason += f" (ensemble member {member + 1})"
            raise SimulationDiverged((done + taken) * prep.step, prep.coordinate_names[idx % prep.n_coordinates],
                                     reason)
        done += count
        if progress is not None:
            progress(done / n_steps)
    if next_sample != n_total:
        raise RuntimeError(f"the kernel wrote {next_sample} of {n_total} samples")
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0              # what the run cost when the cores are shared
    t = (np.arange(n_discard, n_total) + 1) / fs
    rotor_of = {rub.name: j for j, rub in enumerate(prep.model.rubs)}
    scenario_json = prep.scenario.model_dump(mode="json")
    speed_channels = profile_channels(scenario_json, t)     # the prescribed speeds: every member's

    def member_channels(m):
        channels = {name: np.ascontiguousarray(stored[m, :, j]) for j, name in enumerate(prep.channel_names)}
        for name in RUB_CHANNELS:
            j = rotor_of.get(name)
            for k, suffix in enumerate(("force", "contacts")):
                channels[f"{name}.{suffix}"] = (np.ascontiguousarray(stored[m, :, n_out + 2 * j + k])
                                                if j is not None else np.zeros(t.size))
        channels.update(speed_channels)
        return channels

    info = dict(prep.info, steps=n_steps, wall_time_s=wall,
                wall_per_simulated_s=wall / sim.duration, cpu_time_s=cpu, cpu_per_simulated_s=cpu / sim.duration)
    result = SimulationResult(t=t, channels=member_channels(0), scenario=scenario_json,
                            info=info, members=[member_channels(m) for m in range(1, members)])
    result.warnings.extend(validity_warnings(result))
    return result


def _run_at_a_stable_step(prep: PreparedRun, progress: ProgressCallback | None) -> tuple[SimulationResult, PreparedRun]:
    """``run(prep)``, and the run it was; an automatic step that diverges is tried again at
    :data:`STEP_RETRY_SHARE` of itself (at most :data:`STEP_RETRIES` times; progress starts
    again), the result then warns ``step_reduced``.  The automatic step holds every linearised
    mode with the blades pressed to the contact law's limit (docs/model.md section 13); a disc
    driven far past it (``contact_law_exceeded``) stiffens its contact beyond what that saw."""
    failures: list[tuple[float, SimulationDiverged]] = []
    while True:
        try:
            result = run(prep, progress)
            break
        except SimulationDiverged as exc:
            if prep.scenario.simulation.step is not None or len(failures) == STEP_RETRIES:
                raise
            failures.append((prep.step, exc))
            prep = prep.with_step(prep.step * STEP_RETRY_SHARE)
    if failures:
        first = failures[0][1]
        result.add_warning("step_reduced", (
            "the automatic step diverged: " + "; ".join(f"{step:.3g} s at t = {exc.time_s:.4f} s ({exc.reason} in "
                                                        f"{exc.channel})" for step, exc in failures)
            + f"; the run is at {prep.step:.3g} s ({prep.info['stability_share']:.2f} of the linearised stability "
            "limit).  A contact pressed far beyond the contact law's limit is stiffer than the step was chosen for; "
            "see contact_law_exceeded"), first.time_s, first.channel)
    return result, prep


def simulate(scenario: Scenario, progress: ProgressCallback | None = None,
             prepared: PreparedRun | None = None) -> SimulationResult:
    """Run a scenario (``prepared``: its :func:`prepare` already made, e.g. to check the work
    bound on its step first); with ``simulation.check_step`` also its twin at half the step (progress
    then counts both), the differences of the fingerprint values going into the result.  An
    ensemble's result carries ``info["ensemble_fingerprint"]`` (mean, std, min and max of every
    fingerprint value over the members), ``info["member_fingerprints"]`` (each member's, member 1
    first: what a diagnosis ranks) and the ``multistable`` warning where it applies."""
    return _simulate(scenario, progress, prepared, False)[0]


def simulate_and_fingerprint(scenario: Scenario, progress: ProgressCallback | None = None,
                             prepared: PreparedRun | None = None) -> tuple[SimulationResult, dict[str, Any]]:
    """:func:`simulate` and the result's fingerprint (:func:`sim_core.signatures.fingerprint`,
    member 1's), as a job stores them: an ensemble or a step check has computed it already,
    among the members' (bit for bit the same)."""
    result, fingerprints = _simulate(scenario, progress, prepared, True)
    return result, fingerprints[0]


def _simulate(scenario: Scenario, progress: ProgressCallback | None, prepared: PreparedRun | None,
              with_fingerprint: bool) -> tuple[SimulationResult, list[dict[str, Any]]]:
    """:func:`simulate`, and the members' fingerprints where it computed them or
    ``with_fingerprint`` asks for them (else none)."""
    # imported here: the fingerprint pulls in scipy.signal, which prepare/run (the kernel's
    # start-up path) do not need
    from .ensemble import check_step, ensemble_fingerprint, flag_multistable, member_fingerprints

    sim = scenario.simulation
    prep = prepared if prepared is not None else prepare(scenario)
    result, prep = _run_at_a_stable_step(prep, progress if progress is None or not sim.check_step
                                         else (lambda share: progress(share / 3.0)))
    # the members' fingerprints, once, for the step check, the ensemble's statistics and the caller
    fingerprints = (member_fingerprints(result) if with_fingerprint or sim.check_step or sim.ensemble.size > 1
                    else [])
    if sim.check_step:
        half = scenario.model_copy(update={"simulation": sim.model_copy(
            update={"step": prep.step / 2.0, "check_step": False})})
        twin = run(prepare(half), None if progress is None else (lambda share: progress((1.0 + 2.0 * share) / 3.0)))
        check_step(result, twin.info["step"], fingerprints, member_fingerprints(twin))
    if sim.ensemble.size > 1:
        result.info["ensemble_fingerprint"] = ensemble_fingerprint(fingerprints)
        result.info["member_fingerprints"] = fingerprints
        flag_multistable(result, fingerprints)
    return result, fingerprints


def warm_up() -> float:
    """Compile (or load from the cache) every kernel a run uses, with a very short run of
    the preset that switches every force element on; returns the seconds it took."""
    from .presets import build_scenario

    t0 = time.perf_counter()
    simulate(build_scenario(preset="loose_rub", overrides={"simulation.duration": 0.002,
                                                           "simulation.discard": 0.0}))
    return time.perf_counter() - t0
