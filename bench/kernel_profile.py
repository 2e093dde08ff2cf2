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
from sim_core.linear_part import accumulate_columns  # noqa: E402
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
                   kernel.Probes(np.ascontiguousarray(prep.R.T), np.inf, prep.bound_idx), out)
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("presets", nargs="*", default=["paper", "loose", "rub", "loose_rub"])
    parser.add_argument("--members", type=int, default=1, help="ensemble members integrated together")
    parser.add_argument("--method", choices=["rk4", "generalized_alpha"], default="rk4", help="simulation.method")
    args = parser.parse_args()
    print(f"us per member (CPU of this thread, best of {REPEATS}); load {os.getloadavg()[0]:.1f}")
    for preset in args.presets:
        parts = profile(preset, args.members, args.method)
        print(f"{preset:10s} " + "  ".join(f"{name} {us:6.3f}" for name, us in parts.items()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
