"""Time simulation: scenario -> model -> (reduced) linear part + force elements -> RK4 -> result.

The run starts from the static equilibrium plus the linear steady-state imbalance response
(bearings linearised), so the discarded transient only has to absorb the nonlinear
mismatch; the slowest linear decay time is reported with the result.  The time step is a
share (``simulation.step_safety``) of the RK4 stability limit ``2 sqrt(2) / |lambda|_max``
of the linearised reduced system, then shortened so that a whole number of steps fits one
output sample.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .blas import single_threaded
from .integrator import STATUS_NONFINITE, STATUS_OK, ForceElements, LinearPart, RUB_N, advance
from .linear import boundary_dofs, nonlinear_linearization, state_matrix, static_equilibrium
from .model import RotorModel, build_model
from .reduction import Reduction, craig_bampton, identity_reduction
from .result import SimulationResult
from .scenario import Scenario
from .signatures.validity import validity_warnings
from .stations import OUTPUT_STATIONS

#: a coordinate beyond this displacement [m] ends the run as diverged (250x the default gaps)
DIVERGENCE_BOUND = 5e-3
#: RK4's stability limit on the imaginary axis, |h lambda| <= 2 sqrt(2)
RK4_STABILITY = 2.0 * math.sqrt(2.0)
RUB_CHANNELS = ("rub_L", "rub_H")
#: progress is reported (and divergence checked) after chunks of this much simulated time [s]
CHUNK_SECONDS = 0.02

METHOD = ("classical RK4, fixed step from the highest linearised eigenfrequency; blade contact "
          "onsets located inside the step by linear interpolation")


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
    s0: np.ndarray
    step: float
    steps_per_sample: int
    omega_max: float
    slowest_decay_time: float
    info: dict = field(default_factory=dict)


def _coordinate_map(red: Reduction, bnd: np.ndarray) -> dict[int, int]:
    """Full DOF -> coordinate index, for the boundary DOFs."""
    if red.n_modes == 0 and red.T.shape[0] == red.T.shape[1] and red.boundary.size == red.T.shape[0]:
        return {int(d): int(d) for d in bnd}
    return {int(d): j for j, d in enumerate(red.boundary)}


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
    red = (craig_bampton(s.M, s.K, bnd, sim.reduction.cutoff_hz) if sim.reduction.enabled
           else identity_reduction(s.n_dof))
    coord = _coordinate_map(red, bnd)
    col = {int(d): j for j, d in enumerate(bnd)}
    T = red.T
    Mr = red.project(s.M)
    D = red.project(s.damping_matrix(model.speeds))
    Kr = red.project(s.K)
    Minv = sla.inv(Mr)
    Minv = 0.5 * (Minv + Minv.T)
    A = Minv @ np.hstack([Kr, D])
    B = np.ascontiguousarray(Minv[:, [coord[int(d)] for d in bnd]])
    f_ext = np.zeros(s.n_dof) if model.gravity_force is None else model.gravity_force
    lin = LinearPart(A=np.ascontiguousarray(A), B=B, a_const=Minv @ (T.T @ f_ext))

    # static state and the linearised system (bearings, loose pedestal) in reduced coordinates
    q_static = static_equilibrium(model)
    K_nl, C_nl = nonlinear_linearization(model, q_static if model.gravity_force is not None else None,
                                         model.linearization_deflection)
    K_lin = Kr + red.project(K_nl)
    D_lin = D + red.project(C_nl)
    p_static = sla.solve(Mr, T.T @ (s.M @ q_static), assume_a="sym")   # M-orthogonal projection

    # stable step from the fastest linearised mode (with rub contacts pressed when rub is on)
    lam = sla.eigvals(state_matrix(Mr, K_lin + red.project(_rub_linear_stiffness(model, s.n_dof)), D_lin))
    omega_max = float(np.abs(lam).max())
    lam_slow = sla.eigvals(state_matrix(Mr, K_lin, D_lin))
    decay_rates = -lam_slow.real[np.abs(lam_slow.imag) > 1e-6]
    slowest_decay = float(math.log(100.0) / decay_rates.min()) if decay_rates.size else 0.0
    dt_sample = 1.0 / sim.sample_rate
    h_target = sim.step if sim.step is not None else sim.step_safety * RK4_STABILITY / omega_max
    steps_per_sample = max(1, math.ceil(dt_sample / h_target - 1e-9))
    step = dt_sample / steps_per_sample

    # force elements
    def dof_pairs(stations):
        return [getattr(st, d) for st in stations for d in ("x", "y")]

    bearing_dof, bearing_col, bearing_par = [], [], []
    for b in model.bearings:
        dofs = dof_pairs((b.inner, b.outer))
        bearing_dof.append([coord[d] for d in dofs])
        bearing_col.append([col[d] for d in dofs])
        bearing_par.append([b.cage_speed(model.speeds), b.n_balls, b.clearance, b.contact_stiffness])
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
        off_x = q_static[rub.disc.x] - q_static[rub.casing.x]
        off_y = q_static[rub.disc.y] - q_static[rub.casing.y]
        rub_par.append([model.speeds[rub.rotor], rub.n_blades, rub.gap, rub.stiffness, rub.friction,
                        rub.restitution, rub.tip_radius, rub.grazing_velocity, off_x, off_y])
    imb_col, imb_par = [], []
    for imb in model.imbalances:
        imb_col.append([col[imb.disc.x], col[imb.disc.y]])
        imb_par.append([model.speeds[imb.rotor], imb.mass_eccentricity, imb.phase])

    def arr(rows, width, dtype):
        return np.ascontiguousarray(np.array(rows, dtype=dtype).reshape(len(rows), width))

    el = ForceElements(
        arr(bearing_dof, 4, np.int64), arr(bearing_col, 4, np.int64), arr(bearing_par, 4, float),
        arr(loose_dof, 2, np.int64), arr(loose_col, 2, np.int64), arr(loose_par, 5, float),
        arr(rub_dof, 4, np.int64), arr(rub_col, 4, np.int64), arr(rub_par, 10, float),
        arr(imb_col, 2, np.int64), arr(imb_par, 3, float))

    # initial state: static + linear steady-state imbalance response
    n = Mr.shape[0]
    p0 = p_static.copy()
    v0 = np.zeros(n)
    if sim.initial_state == "linear_steady":
        for imb in model.imbalances:
            w = model.speeds[imb.rotor]
            if w == 0.0 or imb.mass_eccentricity == 0.0:
                continue
            F = np.zeros(n, complex)
            amp = imb.mass_eccentricity * w * w * np.exp(1j * imb.phase)
            F[coord[imb.disc.x]] += amp           # Re(F e^{iwt}) = me w^2 (cos, sin)(wt + phase)
            F[coord[imb.disc.y]] += -1j * amp
            P = sla.solve(K_lin - w * w * Mr + 1j * w * D_lin, F)
            p0 += P.real
            v0 += (1j * w * P).real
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
    inv_coord = {c: d for d, c in coord.items()}
    return PreparedRun(
        scenario=scenario, model=model, reduction=red, lin=lin, el=el,
        R=np.ascontiguousarray(np.array(rows)), channel_names=names,
        coordinate_names=[full_names.get(inv_coord.get(i, -1), f"coordinate {i}") for i in range(n)],
        bound_idx=bound_idx, s0=np.concatenate([p0, v0]), step=step, steps_per_sample=steps_per_sample,
        omega_max=omega_max, slowest_decay_time=slowest_decay,
        info={
            "method": METHOD,
            "step": step,
            "steps_per_sample": steps_per_sample,
            "highest_linearized_frequency_hz": omega_max / (2 * math.pi),
            "stability_share": step * omega_max / RK4_STABILITY,
            "coordinates": n,
            "full_dofs": s.n_dof,
            "reduction": {
                "enabled": sim.reduction.enabled, "cutoff_hz": red.cutoff_hz, "modes": red.n_modes,
                "boundary_dofs": int(bnd.size),
                "highest_kept_mode_hz": red.highest_kept_hz, "lowest_dropped_mode_hz": red.lowest_dropped_hz,
            },
            "initial_state": sim.initial_state,
            "transient": {"discarded_s": sim.discard, "slowest_linear_decay_to_1pct_s": slowest_decay},
            "divergence_bound_m": DIVERGENCE_BOUND,
            "bearing_frequencies": {
                b.name: {"cage": b.cage_speed(model.speeds),
                         "varying_compliance": b.n_balls * abs(b.cage_speed(model.speeds))}
                for b in model.bearings},
        })


ProgressCallback = Callable[[float], None]


def run(prep: PreparedRun, progress: ProgressCallback | None = None) -> SimulationResult:
    """Integrate a prepared run; ``progress(share of simulated time done)`` between chunks."""
    sim = prep.scenario.simulation
    fs = sim.sample_rate
    n_total = int(round(sim.duration * fs))
    n_discard = int(round(sim.discard * fs))
    chunk = max(1, int(round(CHUNK_SECONDS * fs)))
    n_out = prep.R.shape[0]
    n_rub = prep.el.rub_dof.shape[0]
    s = prep.s0.copy()
    max_blades = max([int(p[RUB_N]) for p in prep.el.rub_par] + [1])
    rub_onset = np.zeros((max(n_rub, 1), max_blades))
    rub_contact = np.zeros((max(n_rub, 1), max_blades), dtype=np.bool_)
    stored = np.zeros((n_total - n_discard, n_out + 2 * n_rub))
    scratch = np.zeros((chunk, n_out + 2 * n_rub))
    wall0 = time.perf_counter()
    done = 0
    while done < n_total:
        # chunks end at the discard instant, so each one is either all discarded or all kept
        end = n_discard if done < n_discard else n_total
        count = min(chunk, end - done)
        buf = scratch[:count] if done < n_discard else stored[done - n_discard:done - n_discard + count]
        status, k, idx = advance(s, done / fs, prep.step, count, prep.steps_per_sample, prep.lin, prep.el,
                                 rub_onset, rub_contact, prep.R, DIVERGENCE_BOUND, prep.bound_idx, buf)
        if status != STATUS_OK:
            reason = ("non-finite state" if status == STATUS_NONFINITE
                      else f"displacement beyond {DIVERGENCE_BOUND} m")
            raise SimulationDiverged((done + k + 1) / fs, prep.coordinate_names[idx % prep.lin.A.shape[0]],
                                     reason)
        done += count
        if progress is not None:
            progress(done / n_total)
    wall = time.perf_counter() - wall0
    t = (np.arange(n_discard, n_total) + 1) / fs
    channels = {name: np.ascontiguousarray(stored[:, j]) for j, name in enumerate(prep.channel_names)}
    rotor_of = {rub.name: j for j, rub in enumerate(prep.model.rubs)}
    for name in RUB_CHANNELS:
        j = rotor_of.get(name)
        for k, suffix in enumerate(("force", "contacts")):
            channels[f"{name}.{suffix}"] = (np.ascontiguousarray(stored[:, n_out + 2 * j + k]) if j is not None
                                            else np.zeros(t.size))
    info = dict(prep.info, steps=n_total * prep.steps_per_sample, wall_time_s=wall,
                wall_per_simulated_s=wall / sim.duration)
    result = SimulationResult(t=t, channels=channels, scenario=prep.scenario.model_dump(mode="json"), info=info)
    result.warnings.extend(validity_warnings(result))
    return result


def simulate(scenario: Scenario, progress: ProgressCallback | None = None) -> SimulationResult:
    return run(prepare(scenario), progress)


def warm_up() -> float:
    """Compile (or load from the cache) every kernel a run uses, with a very short run of
    the preset that switches every force element on; returns the seconds it took."""
    from .presets import build_scenario

    t0 = time.perf_counter()
    simulate(build_scenario(preset="loose_rub", overrides={"simulation.duration": 0.002,
                                                           "simulation.discard": 0.0}))
    return time.perf_counter() - t0
