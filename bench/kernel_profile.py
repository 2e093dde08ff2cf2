#!/usr/bin/env python
"""Where one step of the integrator goes: each part of the state derivative timed alone,
repeated inside a compiled loop at a state from the middle of a run.

``python bench/kernel_profile.py [--members N] [--method rk4|generalized_alpha] [preset ...]`` prints,
per preset, the CPU time (of this thread, best of ``REPEATS``) per member of: the nonlinear
forces (:func:`sim_core.integrator.nonlinear_forces`), the linear part ``-A s`` (the ``A_T``
columns), the force columns ``B f``, one state derivative (all of the above plus copies), one
step of the method (RK4: four derivatives and the stage states; generalized-alpha: one derivative and
the update) and one whole step of
:func:`sim_core.integrator.advance` (with the angle rotation, dead-zone and blade
bookkeeping and the output; from a whole run).  The parts are what to attack next; the whole step is what a
simulated second costs (divide by the step).

``--row-blocks`` instead times whole steps of ``advance`` with the pass rows of each block size
(:data:`sim_core.linear_part.ROW_BLOCK`: 16, 8, 4 and 1), the variants interleaved in one
process, 30 short rounds each; the results are the same bit for bit (checked).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402
from sim_core.jit import inner_kernel  # noqa: E402
from sim_core.linear_part import accumulate_columns, linear_part  # noqa: E402
from sim_core import integrator as kernel  # noqa: E402
from sim_core.angles import exact_stage_phases  # noqa: E402
from sim_core.presets import build_scenario  # noqa: E402
from sim_core.simulate import planned_steps, prepare, run  # noqa: E402

REPEATS = 5
CALLS = 20000
#: simulated time before the profiled state [s] (past the start's first impacts)
SETTLE = 0.1
#: simulated time of the run whose CPU time per step is the whole step [s] (long enough that
#: the driver's per-run costs do not count)
TIMED_RUN = 0.5


@inner_kernel
def _forces(S, n, el, ph, contacts, f, rub_out, calls):
    for _ in range(calls):
        for m in range(S.shape[0]):
            kernel.nonlinear_forces(S[m], n, el, ph, kernel._member(contacts, m), f[m], rub_out[m])
    return f[0, 0]


@inner_kernel
def _columns(columns, values, dS, n, rows, calls):
    for _ in range(calls):
        accumulate_columns(columns, values, -1.0, dS, n, rows)
    return dS[0, n]


@inner_kernel
def _derivatives(S, lin, el, ph, contacts, f, rub_out, dS, calls):
    for _ in range(calls):
        kernel._derivative(S, lin, el, ph, contacts, f, rub_out, dS)
    return dS[0, 0]


@inner_kernel
def _steps(S, h, lin, el, ph3, contacts, work, method, trial, calls):
    for _ in range(calls):
        kernel._step(S, h, lin, el, ph3, contacts, work, method, trial)
    return trial[0, 0]


def _best(call, calls: int) -> float:
    call(2)                                        # compile / warm
    best = np.inf
    for _ in range(REPEATS):
        t = time.thread_time()
        call(calls)
        best = min(best, time.thread_time() - t)
    return best / calls


def profile(preset: str, members: int, method: str) -> dict[str, float]:
    """Microseconds per member of each part of a step of ``preset`` (see the module docstring)."""
    overrides = {"simulation.duration": SETTLE, "simulation.discard": 0.0, "simulation.ensemble.size": members,
                 "simulation.method": method}
    prep = prepare(build_scenario(preset, None, overrides))
    timed = prepare(build_scenario(preset, None, {**overrides, "simulation.duration": TIMED_RUN}))
    cpu = min(run(timed).info["cpu_time_s"] for _ in range(3))     # the first loads the kernels
    step_us = cpu / (TIMED_RUN / timed.step) / members * 1e6
    # the state at the end of the run: integrate it again with the kernel's own records
    S = prep.S0.copy()
    contacts = kernel.contact_state(members, prep.el, prep.n_coordinates)
    n_out = prep.R.shape[0]
    n_rub = prep.el.rub_dof.shape[0]
    fs = prep.scenario.simulation.sample_rate
    out = np.zeros((members, int(round(SETTLE * fs)), n_out + 2 * max(n_rub, 1)))
    steps = planned_steps(SETTLE, fs, prep.step)
    kernel.advance(S, kernel.Schedule(0.0, prep.step, steps, fs, 0, 0, prep.method), prep.lin, prep.el, contacts,
                   kernel.output_probes(prep.R, np.inf, prep.bound_idx), out)
    n = prep.lin.A_T.shape[1]
    work = kernel.scratch(S, prep.lin, prep.el)
    f, rub_out, trial, ph3 = work.f, work.rub_out, work.trial, work.phases
    exact_stage_phases(prep.el.angles, steps * prep.step, prep.step, ph3)
    dS = np.zeros_like(S)
    el, lin, ph = prep.el, prep.lin, ph3[0]
    parts = {
        "forces": lambda c: _forces(S, n, el, ph, contacts, f, rub_out, c),
        "linear A": lambda c: _columns(lin.A_T, S, dS, n, lin.A_rows, c),
        "columns B": lambda c: _columns(lin.B_T, f, dS, n, lin.B_rows, c),
        "derivative": lambda c: _derivatives(S, lin, el, ph, contacts, f, rub_out, dS, c),
        f"{method} step": lambda c: _steps(S, prep.step, lin, el, ph3, contacts, work, prep.method, trial, c),
    }
    result = {name: _best(call, max(CALLS // members, 100)) / members * 1e6 for name, call in parts.items()}
    result["advance step"] = step_us
    return result


def row_blocks(preset: str, members: int, method: str, blocks=(16, 8, 4, 1),
               rounds: int = 30) -> dict[int, tuple[float, float]]:
    """(min, median) over ``rounds`` of the microseconds per member of one step of
    :func:`sim_core.integrator.advance` (2000 steps from a settled state, samples included) with
    the pass rows of each block size, the sizes timed in turn in every round: this machine
    swings between two speeds (about 2x apart) on a scale of seconds, and many short rounds
    give each variant its share of both."""
    prep = prepare(build_scenario(preset, None, {"simulation.duration": SETTLE + 0.1, "simulation.discard": 0.0,
                                                 "simulation.ensemble.size": members, "simulation.method": method}))
    lin, el, fs = prep.lin, prep.el, prep.scenario.simulation.sample_rate
    variants = {block: linear_part(lin.A_T.T, lin.B_T.T, lin.a_const, list(lin.G_T.transpose(0, 2, 1)), block)
                for block in blocks}
    probes = kernel.output_probes(prep.R, np.inf, prep.bound_idx)
    width = prep.R.shape[0] + 2 * max(el.rub_dof.shape[0], 1)
    S0, contacts0 = prep.S0.copy(), kernel.contact_state(members, el, prep.n_coordinates)
    settle = planned_steps(SETTLE, fs, prep.step)
    kernel.advance(S0, kernel.Schedule(0.0, prep.step, settle, fs, 0, 0, prep.method), lin, el, contacts0, probes,
                   np.zeros((members, int(round(SETTLE * fs)) + 1, width)))
    t0, steps = settle * prep.step, 2000
    first = int(np.floor(t0 * fs + 1e-9))

    def advance_step(variant) -> tuple[float, np.ndarray]:
        state, contacts = S0.copy(), kernel.ContactState(*(a.copy() for a in contacts0))
        out = np.zeros((members, int(steps * prep.step * fs) + 2, width))
        t = time.thread_time()
        kernel.advance(state, kernel.Schedule(t0, prep.step, steps, fs, first, first, prep.method), variant, el,
                       contacts, probes, out)
        return (time.thread_time() - t) / steps / members * 1e6, out

    reference = advance_step(variants[blocks[0]])[1]
    if not all(np.array_equal(advance_step(v)[1], reference) for v in variants.values()):
        raise AssertionError("the block sizes gave different results")
    times = {block: [] for block in blocks}
    for _ in range(rounds):
        for block, variant in variants.items():
            times[block].append(advance_step(variant)[0])
    return {block: (min(v), float(np.median(v))) for block, v in times.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("presets", nargs="*", default=["paper", "loose", "rub", "loose_rub"])
    parser.add_argument("--members", type=int, default=1, help="ensemble members integrated together")
    parser.add_argument("--method", choices=["rk4", "generalized_alpha"], default="rk4", help="simulation.method")
    parser.add_argument("--row-blocks", action="store_true", help="compare the pass rows' block sizes")
    args = parser.parse_args()
    print(f"us per member (CPU of this thread, best of {REPEATS}); load {os.getloadavg()[0]:.1f}")
    if args.row_blocks:
        for preset in args.presets:
            for block, (fastest, median) in row_blocks(preset, args.members, args.method).items():
                print(f"{preset:10s} ROW_BLOCK {block:2d}: advance step min {fastest:6.3f}  median {median:6.3f}", flush=True)
        return 0
    for preset in args.presets:
        parts = profile(preset, args.members, args.method)
        print(f"{preset:10s} " + "  ".join(f"{name} {us:6.3f}" for name, us in parts.items()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
