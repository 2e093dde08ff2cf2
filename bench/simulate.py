#!/usr/bin/env python
"""Benchmark of the simulation core: start-up time, speed, a scipy comparison, reduction
accuracy and memory.  Run once: ``python bench/simulate.py [--quick]``.

Printed, in one run:

1. start-up time, cold and cached.  "Start" is measured in a fresh ``python -c`` process,
   from the parent's spawn (so interpreter start-up and ``site`` count) to the first
   result of a tiny loose_rub scenario (0.01 s simulated): imports (numpy, scipy.linalg,
   numba, pydantic, sim_core), scenario validation, numba's one-off runtime initialisation,
   ``prepare`` (model, Craig-Bampton, eigenvalues, static equilibrium), loading ``advance``
   from the on-disk cache plus type dispatch, and the run itself (wall and CPU time of
   each).  Process teardown is not counted.  Cold: a fresh ``NUMBA_CACHE_DIR`` (compiles
   every kernel) and a fresh copy of ``sim_core`` (compiles its Python bytecode); cached:
   further fresh processes on the same cache directory and copy (the kernels' cache hits and
   misses are checked; median of 3 runs, target < 2 s).  The children write bytecode
   whatever ``PYTHONDONTWRITEBYTECODE`` says, so that a cached start reads sim_core's
   bytecode as it reads an installed package's (pip compiles it at install), in every shell.
2. wall and CPU seconds per simulated second of the four presets (paper, loose, rub,
   loose_rub at 200/240 rad/s) and of loose_rub run up from 200/240 to 240/288 rad/s over the run
   (``SPEED_CASES``) at their default step, by each method (``simulation.method`` rk4
   and generalized_alpha), in-process after warm-up, side by side
   with the previous integrator by the same method (``bench/baseline.py``: its commit extracted
   from git history into a temporary folder and run in child processes of its own): each
   figure is the best of ``SPEED_CHILDREN`` x ``SPEED_RUNS_PER_CHILD`` runs, the integrators'
   processes in turn so that both see the same load, with the median of those runs beside it
   (target <= 0.1 wall s for the best; CPU s is what a run costs when other work shares the cores).
   Then the CPU time of an ensemble of N members in one simulation (N in ``ENSEMBLE_SIZES``)
   against as many single simulations, scenario to fingerprint as N separate jobs compute them
   (target <= 0.6), and of its integration alone, the two alternating; then the step-halving check
   (``simulation.check_step``) of each preset: how many fingerprint values move by more than
   1 % at half the default step, and the largest move.
3. the same model through ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-12) on
   :func:`sim_core.reference.numpy_state_derivative`, over a short window scaled to one
   simulated second, and the speed ratio (target >= 50).  Blade contact bookkeeping: the
   onset record of each blade is updated once per *accepted* step, from the step's end
   points, by :func:`sim_core.reference.numpy_update_contacts` (the twin of the kernel's
   bookkeeping).  solve_ivp has no step hook, so this is done in an ``events`` function,
   which solve_ivp calls exactly once per accepted step (it always returns 1.0, so no
   event ever fires).  Inside a step, including rejected trials, a blade that starts to
   penetrate uses its present approach velocity (the kernel's provisional rule); RK45's
   first-same-as-last stage is evaluated before the update, so a new contact's record
   enters one stage late.  Both runs are also compared with RK4 at h/16 over the window.
4. steady-window line amplitudes at omega_L and omega_H of LP_turbine_disc.x for the
   reduced model vs the full mesh (``simulation.reduction.enabled=false``), ensemble means
   over runs whose initial LP disc position differs by 0..1e-11 m (the response is chaotic:
   docs/model.md section 16.5); target within 2 %.  The paper preset, which is regular, is
   shown as well for a single-run comparison free of chaos scatter.
5. peak memory (``ru_maxrss`` of a fresh subprocess) of a 2 s loose_rub run; target < 300 MB.

``--start-only`` runs part 1 alone, ``--speed-only`` the speed comparison of part 2 alone.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for folder in (ROOT, os.path.join(ROOT, "bench")):
    if folder not in sys.path:
        sys.path.insert(0, folder)

from sim_core.blas import one_blas_thread  # noqa: E402

# as in a worker: the fingerprints' BLAS calls would otherwise leave threads spinning into the
# next timed run, whose process time counts them (measured: single runs up to 2x)
one_blas_thread()

import numpy as np  # noqa: E402

from baseline import BASELINE_COMMIT, baseline_tree, copy_sim_core, run_child  # noqa: E402
from sim_core.forces import RUB_N  # noqa: E402
from sim_core.presets import build_scenario  # noqa: E402
from sim_core.reference import numpy_state_derivative, numpy_update_contacts  # noqa: E402
from sim_core.simulate import METHODS, prepare, run  # noqa: E402

SPEED_RATIO_TARGET = 50.0
PRESETS = ("paper", "loose", "rub", "loose_rub")
#: the speed cases: the presets at constant speed, and loose_rub run up by 20 % over the run
#: (speed-dependent gyroscopic terms, cage and blade angles advanced per step)
SPEED_CASES = {**{preset: (preset, {}) for preset in PRESETS},
               "loose_rub run-up": ("loose_rub", {"operating.profile.kind": "ramp", "operating.profile.omega_L_end": 240.0,
                                                  "operating.profile.omega_H_end": 288.0})}
SPEED_TARGET = 0.1
#: fresh processes per integrator and method, and runs of each case in each (bench_speed)
SPEED_CHILDREN = 4
SPEED_RUNS_PER_CHILD = 2
ENSEMBLE_SIZES = (4, 8)
ENSEMBLE_REPEATS = 5
ENSEMBLE_COST_TARGET = 0.6
LINE_TARGET = 0.02
MEMORY_TARGET_MB = 300.0
CHANNEL = "LP_turbine_disc.x"

START_TARGET_S = 2.0
START_CACHED_RUNS = 3

# Wall times are time.monotonic() (CLOCK_MONOTONIC, system-wide), so the parent can subtract
# its own spawn instant from the child's marks; CPU times are the child's own (its start-up
# up to the first mark is in the total only).  numba's runtime is set up before prepare, whose
# first kernel call (a force parameter row) would otherwise do it and be charged for it.
_START_CHILD = """
import time
marks = [("python start-up", time.monotonic(), time.process_time())]
def mark(name):
    marks.append((name, time.monotonic(), time.process_time()))
import json
import numpy
mark("import numpy")
import scipy.linalg
mark("import scipy.linalg")
import numba
mark("import numba")
import pydantic
mark("import pydantic")
from sim_core.presets import build_scenario
from sim_core.simulate import prepare, run
from sim_core.integrator import advance
mark("import sim_core")
scenario = build_scenario(preset="loose_rub", overrides={"simulation.duration": 0.01, "simulation.discard": 0.0})
mark("scenario")
try:   # numba's one-off runtime set-up, otherwise done inside the first kernel call (internal API)
    from numba.core.registry import cpu_target
    cpu_target.target_context.refresh()
    mark("numba runtime init")
except Exception:
    pass
prep = prepare(scenario)
mark("prepare")
run(prep)
mark("first run")
import resource
usage = resource.getrusage(resource.RUSAGE_SELF)
cpu = usage.ru_utime + usage.ru_stime
t = time.monotonic()
run(prep)
compute = time.monotonic() - t
stats = advance.stats
print(json.dumps({"marks": marks, "run_compute_s": compute, "cpu_s": cpu,
                  "blas_threads": prep.info.get("blas_threads"),
                  "cache_hits": sum(stats.cache_hits.values()), "cache_misses": sum(stats.cache_misses.values())}))
"""


# one child per integrator (and method) and repeat: warm-up, then each case at its default step,
# its runs one after the other
_SPEED_CHILD = """
import json
from sim_core.presets import build_scenario
from sim_core.simulate import prepare, run, warm_up
warm_up()
out = {}
for label, (preset, case) in %r.items():
    prep = prepare(build_scenario(preset=preset, overrides={"simulation.duration": %r, "simulation.discard": 0.1,
                                                            **case, **%r}))
    out[label] = [{key: result.info[key] for key in ("wall_per_simulated_s", "cpu_per_simulated_s", "step",
                                                     "coordinates", "highest_linearized_frequency_hz")}
                  for result in [run(prep) for _ in range(%d)]]
print(json.dumps(out))
"""


_MEMORY_CHILD = """
import json, resource, time
from sim_core.integrator import advance
from sim_core.presets import build_scenario
from sim_core.simulate import simulate
t0 = time.perf_counter()
r = simulate(build_scenario(preset="loose_rub", overrides={"simulation.duration": %r, "simulation.discard": %r}))
print(json.dumps({"maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                  "samples": int(r.t.size), "channels": len(r.channels), "wall_s": time.perf_counter() - t0,
                  "cache_misses": sum(advance.stats.cache_misses.values())}))
"""


def _start_child(env: dict, tree: str) -> dict:
    """One fresh process of ``_START_CHILD`` on the sim_core in ``tree``: the wall and CPU
    time of each phase and the spawn-to-result total."""
    t_spawn = time.monotonic()
    out = run_child(_START_CHILD, tree, env)
    phases, cpu_phases, prev, prev_cpu = [], {}, t_spawn, None
    for name, t, cpu in out["marks"]:
        phases.append((name, t - prev))
        if prev_cpu is not None:
            cpu_phases[name] = cpu - prev_cpu
        prev, prev_cpu = t, cpu
    # the first run = cache load + dispatch of advance (or compilation, cold) + the run itself
    name, first = phases[-1]
    phases[-1:] = [("advance: load/compile + dispatch", max(first - out["run_compute_s"], 0.0)),
                   ("run 0.01 s simulated", out["run_compute_s"])]
    cpu_phases["advance: load/compile + dispatch"] = max(cpu_phases.pop(name) - out["run_compute_s"], 0.0)
    return {"phases": phases, "cpu_phases": cpu_phases, "total_s": prev - t_spawn, "cpu_s": out["cpu_s"],
            "blas_threads": out["blas_threads"],
            "cache_hits": out["cache_hits"], "cache_misses": out["cache_misses"]}


def _scenario(preset: str, **overrides):
    return build_scenario(preset=preset, overrides=overrides)


def line_amplitudes(t, x, omegas):
    """Joint least-squares fit of cos/sin at exactly ``omegas`` plus a constant."""
    cols = [np.ones_like(t)]
    for w in omegas:
        cols += [np.cos(w * t), np.sin(w * t)]
    coef = np.linalg.lstsq(np.column_stack(cols), x, rcond=None)[0]
    return np.hypot(coef[1::2], coef[2::2])


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


# ----------------------------------------------------------------------------- 1. start-up time
def bench_start(n_cached: int = START_CACHED_RUNS) -> dict:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache, tempfile.TemporaryDirectory(prefix="this-") as tree:
        copy_sim_core(tree)
        env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
        env["NUMBA_CACHE_DIR"] = cache
        cold = _start_child(env, tree)
        cached = [_start_child(env, tree) for _ in range(n_cached)]
    median = sorted(cached, key=lambda c: c["total_s"])[len(cached) // 2]
    return {"cold": cold, "cached": cached, "median": median, "load_1min": load}


def _phase_line(run: dict) -> str:
    """Each phase's wall seconds, with its CPU seconds in brackets where the child measured them."""
    return ", ".join(f"{name} {dt:.3f}" + (f" ({run['cpu_phases'][name]:.3f})" if name in run["cpu_phases"] else "")
                     for name, dt in run["phases"])


def print_start(c: dict) -> str:
    """Print the start-up breakdown; returns the verdict line."""
    cold, med = c["cold"], c["median"]
    print(f"[start] fresh process, spawn -> first result of a 0.01 s loose_rub run (teardown not counted); "
          f"BLAS threads in prepare: {med['blas_threads']}; load average before: {c['load_1min']:.2f} on "
          f"{os.cpu_count()} cores; sim_core from a temporary copy whose bytecode the cold start writes", flush=True)
    for label, start in [("cold cache ", cold)] + [(f"cached #{k + 1}  ", r) for k, r in enumerate(c["cached"])]:
        print(f"[start] {label}: {start['total_s']:.2f} s, cpu {start['cpu_s']:.2f} s (wall (cpu): {_phase_line(start)}) | "
              f"kernel cache {start['cache_hits']} hit / {start['cache_misses']} miss", flush=True)
    imports = sum(dt for name, dt in med["phases"] if name.startswith("import"))
    phase = dict(med["phases"])
    numba_first = phase.get("numba runtime init", 0.0) + phase["advance: load/compile + dispatch"]
    total = med["total_s"]
    print(f"[start] cached median {total:.2f} s = start-up {phase['python start-up']:.2f} + imports {imports:.2f} "
          f"+ scenario {phase['scenario']:.2f} + prepare {phase['prepare']:.2f} + numba init/cache load/dispatch "
          f"{numba_first:.2f} + run {phase['run 0.01 s simulated']:.2f} s (cpu {med['cpu_s']:.2f} s; wall well "
          f"above cpu = waiting for cores busy with other work, or for the disk); compile share of the cold start ~ "
          f"{cold['total_s'] - total:.2f} s", flush=True)
    hit = all(r["cache_misses"] == 0 and r["cache_hits"] > 0 for r in c["cached"])
    return (f"{_verdict(total < START_TARGET_S and hit)} cached start (fresh process to first result, median of "
            f"{len(c['cached'])}): {total:.2f} s = {total / START_TARGET_S:.2f} x the {START_TARGET_S:.0f} s target"
            + ("" if hit else " (kernel cache MISSED: not a cached start)"))


# ----------------------------------------------------------------------------- 2. speed
def bench_speed(duration: float) -> dict:
    """Every run's wall (and CPU) s per simulated s of each case, this integrator and the previous
    one, both from a copy in a temporary folder (like for like: one run measured the same kernel
    from the work tree 1.35-1.44x faster in wall time than from an extracted copy): ``SPEED_CHILDREN``
    fresh processes per integrator and method, in turn, each running every case
    ``SPEED_RUNS_PER_CHILD`` times.  The machine's speed swings by up to 2x over seconds to
    minutes (other tenants of the host: docs/model.md section 13), and contention only ever adds
    time, so the least disturbed run, the best, is what the code costs; the median is what a run
    cost on this machine while the bench ran.  Both are printed; the verdict reads the best."""
    alpha = {"simulation.method": "generalized_alpha"}
    runs = {("new", "rk4"): {}, ("new", "generalized_alpha"): {}, ("old", "rk4"): {}, ("old", "generalized_alpha"): {}}
    with tempfile.TemporaryDirectory(prefix="baseline-") as old, tempfile.TemporaryDirectory(prefix="this-") as new:
        copy_sim_core(new)
        baseline_tree(old)
        trees = {("new", "rk4"): (new, {}), ("new", "generalized_alpha"): (new, alpha),
                 ("old", "rk4"): (old, {}), ("old", "generalized_alpha"): (old, alpha)}
        for _ in range(SPEED_CHILDREN):
            for label, (tree, overrides) in trees.items():
                child = _SPEED_CHILD % (SPEED_CASES, duration, overrides, SPEED_RUNS_PER_CHILD)
                for case, measured in run_child(child, tree).items():
                    runs[label].setdefault(case, []).extend(measured)
    return {label: {case: _best_and_median(measured) for case, measured in cases.items()}
            for label, cases in runs.items()}


def _best_and_median(measured: list[dict]) -> dict:
    """The best run (least wall time) of ``measured``, with the median wall and CPU time of all
    of them and their count."""
    best = min(measured, key=lambda r: r["wall_per_simulated_s"])
    return {**best, "median_wall_per_simulated_s": statistics.median(r["wall_per_simulated_s"] for r in measured),
            "median_cpu_per_simulated_s": statistics.median(r["cpu_per_simulated_s"] for r in measured),
            "runs": len(measured)}


def bench_ensemble_cost(method: str) -> dict[int, dict]:
    """CPU time of one N-member loose_rub simulation over N single ones, for each N of
    ENSEMBLE_SIZES, at the scenario's default duration, as N separate jobs would compute them
    (``worker.tasks``): ``simulate_and_fingerprint`` (the model, its reduction and start, the integration, the
    signatures; an ensemble's fingerprint of each member, member 1's the job's, and their statistics), the queue and the
    store left out.  Also the integration alone (``run`` of a prepared model, the kernel's own
    sharing).  Each of ENSEMBLE_REPEATS rounds times the two one after the other, in alternating
    order, and gives a ratio: the machine's speed swings by up to 2x over minutes (one run's 4
    members took 0.78 of 4 single runs best of 5 against best of 5, where rounds a second apart
    gave 0.56), and a round sees one speed.  The verdict reads the median of the rounds' ratios;
    the best of each is printed too."""
    from sim_core.simulate import simulate_and_fingerprint

    def cpu(scenario):
        start = time.process_time()
        simulate_and_fingerprint(scenario)
        return time.process_time() - start

    common = {"simulation.method": method}
    single_scenario = _scenario("loose_rub", **common)
    single_prep = prepare(single_scenario)
    costs = {}
    for size in ENSEMBLE_SIZES:
        scenario = _scenario("loose_rub", **common, **{"simulation.ensemble.size": size})
        prep = prepare(scenario)
        measures = {"single_s": lambda: run(single_prep).info["cpu_time_s"],
                    "ensemble_s": lambda: run(prep).info["cpu_time_s"],
                    "single_job_s": lambda: cpu(single_scenario), "ensemble_job_s": lambda: cpu(scenario)}
        rounds = {key: [] for key in measures}
        for repeat in range(ENSEMBLE_REPEATS):
            for pair in (("single_s", "ensemble_s"), ("single_job_s", "ensemble_job_s")):
                for key in (pair if repeat % 2 == 0 else pair[::-1]):
                    rounds[key].append(measures[key]())
        integration = [e / (size * s) for s, e in zip(rounds["single_s"], rounds["ensemble_s"])]
        job = [e / (size * s) for s, e in zip(rounds["single_job_s"], rounds["ensemble_job_s"])]
        costs[size] = {**{key: min(values) for key, values in rounds.items()}, "ratio": statistics.median(integration),
                       "job_ratio": statistics.median(job), "job_ratio_range": (min(job), max(job))}
    return costs


def bench_step_halving(members: int, method: str) -> dict:
    """check_step of each preset at the method's default step and window (the window starts
    after the start transient's slowest mode has decayed to 10 %, docs/model.md section 13):
    values moving > 1 % at h/2."""
    from sim_core.ensemble import is_resolved
    from sim_core.simulate import simulate

    out = {}
    for preset in PRESETS:
        r = simulate(_scenario(preset, **{"simulation.check_step": True, "simulation.method": method,
                                          "simulation.ensemble.size": 1 if preset == "paper" else members}))
        check = r.info["step_check"]
        diffs = check["differences"]
        top = sorted(check["not_converged"], key=lambda k: -diffs[k]["relative"])[:3]
        resolved = [k for k, d in diffs.items() if is_resolved(d)]
        worst_resolved = max(resolved, key=lambda k: diffs[k]["relative"]) if resolved else None
        out[preset] = {"members": check["members"], "compared": len(diffs),
                       "not_converged": len(check["not_converged"]), "max_relative": check["max_relative"],
                       "worst_key": check["worst_key"], "resolved": len(resolved), "worst_resolved": worst_resolved,
                       "max_resolved": diffs[worst_resolved]["relative"] if worst_resolved else 0.0,
                       "top": [(k, diffs[k]["relative"]) for k in top]}
    return out


# ----------------------------------------------------------------------------- 3. solve_ivp
def solve_ivp_reference(prep, window: float, rtol: float = 1e-6, atol: float = 1e-12) -> dict:
    from scipy.integrate import solve_ivp

    n_rub = prep.el.rub_dof.shape[0]
    width = max([int(p[RUB_N]) for p in prep.el.rub_par] + [1])
    onset = np.zeros((max(n_rub, 1), width))
    contact = np.zeros((max(n_rub, 1), width), dtype=np.bool_)
    last = {}

    def rhs(t, y):
        return numpy_state_derivative(t, y, prep, onset, contact)

    def contact_bookkeeping(t, y):
        """Called by solve_ivp once per accepted step: update the blade onset records."""
        if last and n_rub:
            numpy_update_contacts(last["t"], t - last["t"], last["y"], y, prep, onset, contact)
        last["t"], last["y"] = t, np.array(y, copy=True)
        return 1.0

    fs = prep.scenario.simulation.sample_rate
    t_eval = (np.arange(int(round(window * fs))) + 1) / fs
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, window), prep.s0.copy(), method="RK45", rtol=rtol, atol=atol,
                    t_eval=t_eval, events=contact_bookkeeping)
    wall = time.perf_counter() - t0
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    n = prep.n_coordinates
    x = prep.R[prep.channel_names.index(CHANNEL)] @ sol.y[:n]
    return {"wall_s": wall, "nfev": int(sol.nfev), "x": x, "t": sol.t}


def bench_solve_ivp(window: float, rk4_wall_per_s: float) -> dict:
    common = {"simulation.duration": window, "simulation.discard": 0.0}
    prep = prepare(_scenario("loose_rub", **common))
    ivp = solve_ivp_reference(prep, window)
    rk4 = run(prep)
    ref = run(prepare(_scenario("loose_rub", **common, **{"simulation.step": prep.step / 16})))
    x_ref = ref.channels[CHANNEL]
    peak = np.abs(x_ref).max()
    ivp_per_s = ivp["wall_s"] / window
    return {"window_s": window, "wall_s": ivp["wall_s"], "nfev": ivp["nfev"], "wall_per_simulated_s": ivp_per_s,
            "ratio": ivp_per_s / rk4_wall_per_s,
            "err_ivp_vs_rk4_h16": float(np.abs(ivp["x"] - x_ref).max() / peak),
            "err_rk4_vs_rk4_h16": float(np.abs(rk4.channels[CHANNEL] - x_ref).max() / peak)}


# ----------------------------------------------------------------------------- 4. reduced vs full
def ensemble_lines(preset: str, reduced: bool, offsets, duration: float, discard: float) -> dict:
    amps, walls = [], []
    for off in offsets:
        r = run(prepare(_scenario(preset, **{
            "simulation.duration": duration, "simulation.discard": discard,
            "simulation.reduction.enabled": reduced, "simulation.initial_offset": float(off)})))
        amps.append(line_amplitudes(r.t, r.channels[CHANNEL], (r.omega_L, r.omega_H)))
        walls.append(r.info["wall_time_s"])
    amps = np.array(amps)
    sem = amps.std(0, ddof=1) / math.sqrt(len(offsets)) if len(offsets) > 1 else np.zeros(2)
    return {"mean": amps.mean(0), "sem": sem, "runs": amps, "wall_s": float(np.sum(walls)),
            "step": r.info["step"]}


def bench_reduction(n_runs: int, duration: float, discard: float, with_paper: bool) -> dict:
    offsets = np.linspace(0.0, 1e-11, n_runs)
    out = {}
    cases = [("loose_rub", offsets)] + ([("paper", [0.0])] if with_paper else [])
    for preset, offs in cases:
        red = ensemble_lines(preset, True, offs, duration, discard)
        full = ensemble_lines(preset, False, offs, duration, discard)
        out[preset] = {"reduced": red, "full": full, "ratio": red["mean"] / full["mean"]}
    return out


# ----------------------------------------------------------------------------- 5. memory
def bench_memory(duration: float) -> dict:
    """Peak RSS of a ``duration`` run in a fresh process whose kernels load from the cache: a
    short run first writes any the cache misses (a compilation holds LLVM's memory), and the
    line prints the misses.  One run of this bench read 457 MB where every other read 240-262 MB;
    its cause was not found (a modified integrator source did not reproduce it)."""
    run_child(_MEMORY_CHILD % (0.01, 0.0))
    return run_child(_MEMORY_CHILD % (duration, 0.3))


# ----------------------------------------------------------------------------- main
def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help="shorter windows and 2-run ensembles (minutes less; verdicts less certain)")
    parser.add_argument("--start-only", action="store_true", help="only the start-up time (part 1)")
    parser.add_argument("--speed-only", action="store_true", help="only the speed comparison (part 2)")
    args = parser.parse_args(argv)
    q = args.quick
    cfg = {"rk4_duration": 0.4 if q else 1.0, "ivp_window": 0.005 if q else 0.02,
           "n_runs": 2 if q else 4, "line_duration": 0.4 if q else 0.6, "line_discard": 0.15 if q else 0.2,
           "memory_duration": 2.0}
    print(f"bench/simulate.py {'--quick ' if q else ''}config: {json.dumps(cfg)}", flush=True)
    verdicts = []

    if not args.speed_only:
        verdicts.append(print_start(bench_start()))
    if args.start_only:
        print()
        print(verdicts[0])
        return 0

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    sp = bench_speed(cfg["rk4_duration"])
    first = sp["new", "rk4"][PRESETS[0]]
    print(f"[speed] {cfg['rk4_duration']} s simulated after warm-up, {first['runs']} runs per case and integrator "
          f"({SPEED_CHILDREN} processes of {SPEED_RUNS_PER_CHILD}, the integrators in turn; load average before "
          f"{load:.2f} on {os.cpu_count()} cores), {first['coordinates']} coordinates, highest linearised mode "
          f"{first['highest_linearized_frequency_hz']:.0f} Hz; wall (cpu) s per simulated s at the default step, "
          f"best run and [median of the runs]:", flush=True)
    for preset in SPEED_CASES:
        for method in METHODS:
            new, old = sp["new", method][preset], sp["old", method][preset]
            ratio = old["wall_per_simulated_s"] / new["wall_per_simulated_s"]
            cpu_ratio = old["cpu_per_simulated_s"] / new["cpu_per_simulated_s"]
            print(f"[speed]   {preset:16s} this {method:17s} {new['wall_per_simulated_s']:.3f} "
                  f"({new['cpu_per_simulated_s']:.3f}) [{new['median_wall_per_simulated_s']:.3f} "
                  f"({new['median_cpu_per_simulated_s']:.3f})] | previous ({BASELINE_COMMIT}) "
                  f"{old['wall_per_simulated_s']:.3f} ({old['cpu_per_simulated_s']:.3f}) "
                  f"[{old['median_wall_per_simulated_s']:.3f} ({old['median_cpu_per_simulated_s']:.3f})] | "
                  f"x{ratio:.2f} wall, x{cpu_ratio:.2f} cpu | step {new['step']:.3e} s", flush=True)
            verdicts.append(f"{_verdict(new['wall_per_simulated_s'] <= SPEED_TARGET)} {preset} speed ({method}): "
                            f"{new['wall_per_simulated_s']:.3f} wall s per simulated s, best of {new['runs']} "
                            f"(cpu {new['cpu_per_simulated_s']:.3f}; median {new['median_wall_per_simulated_s']:.3f}; "
                            f"previous integrator {old['wall_per_simulated_s']:.3f}, x{ratio:.2f}; "
                            f"target <= {SPEED_TARGET})")
    rk4_wall_per_s = sp["new", "rk4"]["loose_rub"]["wall_per_simulated_s"]
    if args.speed_only:
        print()
        print("\n".join(verdicts))
        return 0

    for method in METHODS:
        for size, e in bench_ensemble_cost(method).items():
            low, high = e["job_ratio_range"]
            print(f"[ensemble] loose_rub {method} {size} members in one simulation {e['ensemble_job_s']:.3f} CPU s vs "
                  f"one member {e['single_job_s']:.3f} CPU s (scenario to fingerprint, best of {ENSEMBLE_REPEATS}); "
                  f"integration alone {e['ensemble_s']:.3f} vs {e['single_s']:.3f} CPU s; median of the rounds' "
                  f"ratios {e['job_ratio']:.3f} x {size} (range {low:.3f}-{high:.3f}), integration alone "
                  f"{e['ratio']:.3f} x {size}", flush=True)
            verdicts.append(f"{_verdict(e['job_ratio'] <= ENSEMBLE_COST_TARGET)} ensemble cost ({method}): {size} "
                            f"members = {e['job_ratio']:.3f} x {size} single simulations (median of "
                            f"{ENSEMBLE_REPEATS} rounds, range {low:.3f}-{high:.3f}; target <= "
                            f"{ENSEMBLE_COST_TARGET}); the integration alone {e['ratio']:.3f} x {size} single runs")

    for method in METHODS:
        for preset, h in bench_step_halving(cfg["n_runs"], method).items():
            moved = ("; largest " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in h["top"])) if h["top"] else ""
            print(f"[halving] {preset} {method}: {h['not_converged']} of {h['compared']} fingerprint values move > 1 % "
                  f"at h/2 ({h['members']} member{'s' if h['members'] > 1 else ''}, ensemble scatter excluded), "
                  f"{h['resolved']} resolved to 1 %{moved}", flush=True)
            # a value the members' scatter does not resolve to 1 % (a phase of a line at the noise
            # level) can move by 300 % without the step being at fault: its largest move is named apart
            verdicts.append(f"{_verdict(h['not_converged'] == 0)} {preset} step halving ({method}): "
                            f"{h['not_converged']} values > 1 %; of the {h['resolved']} resolved to 1 % the "
                            f"largest moved {100 * h['max_resolved']:.2f} % ({h['worst_resolved']}); the largest "
                            f"move of all {100 * h['max_relative']:.1f} % ({h['worst_key']})"
                            + ("" if h['worst_key'] == h['worst_resolved'] else ", within the members' scatter"))

    s = bench_solve_ivp(cfg["ivp_window"], rk4_wall_per_s)
    print(f"[solve_ivp] RK45 rtol 1e-6 atol 1e-12 on the numpy RHS over {s['window_s']} s: wall {s['wall_s']:.1f} s, "
          f"{s['nfev']} evaluations -> {s['wall_per_simulated_s']:.0f} wall s per simulated s", flush=True)
    print(f"[solve_ivp] max |x - x_RK4(h/16)| / peak of {CHANNEL} over the window: solve_ivp "
          f"{s['err_ivp_vs_rk4_h16']:.2e}, RK4 at the default step {s['err_rk4_vs_rk4_h16']:.2e}", flush=True)
    ok = s["ratio"] >= SPEED_RATIO_TARGET
    verdicts.append(f"{_verdict(ok)} speed ratio solve_ivp/RK4: {s['wall_per_simulated_s']:.1f} / "
                    f"{rk4_wall_per_s:.2f} wall s per simulated s = {s['ratio']:.0f} (target >= "
                    f"{SPEED_RATIO_TARGET:.0f})")

    red = bench_reduction(cfg["n_runs"], cfg["line_duration"], cfg["line_discard"], with_paper=not q)
    for preset, res in red.items():
        rr, ff = res["reduced"], res["full"]
        print(f"[reduction] {preset} wall: reduced {rr['wall_s']:.1f} s (step {rr['step']:.2e}), full "
              f"{ff['wall_s']:.1f} s (step {ff['step']:.2e})", flush=True)
        label = f"{len(rr['runs'])}-run ensemble means" if len(rr["runs"]) > 1 else "single runs"
        for k, name in enumerate(("omega_L", "omega_H")):
            print(f"[reduction] {preset} {name} line of {CHANNEL}: reduced {rr['mean'][k] * 1e6:.4f} "
                  f"+- {rr['sem'][k] * 1e6:.4f} um, full {ff['mean'][k] * 1e6:.4f} +- {ff['sem'][k] * 1e6:.4f} um "
                  f"(runs reduced {np.round(rr['runs'][:, k] * 1e6, 4).tolist()}, full "
                  f"{np.round(ff['runs'][:, k] * 1e6, 4).tolist()})", flush=True)
            sem = math.hypot(rr["sem"][k] / rr["mean"][k], ff["sem"][k] / ff["mean"][k])
            verdicts.append(f"{_verdict(abs(res['ratio'][k] - 1.0) <= LINE_TARGET)} {preset} {name} line "
                            f"reduced/full: {rr['mean'][k] * 1e6:.4f} / {ff['mean'][k] * 1e6:.4f} um = "
                            f"{res['ratio'][k]:.4f} ({label}, combined standard error {100 * sem:.1f} %; "
                            f"target within {100 * LINE_TARGET:.0f} %)")

    m = bench_memory(cfg["memory_duration"])
    print(f"[memory] {cfg['memory_duration']} s loose_rub run in a fresh process: peak RSS {m['maxrss_mb']:.0f} MB, "
          f"{m['samples']} samples x {m['channels']} channels, {m['wall_s']:.1f} s, kernel cache "
          f"{m['cache_misses']} miss", flush=True)
    verdicts.append(f"{_verdict(m['maxrss_mb'] < MEMORY_TARGET_MB)} peak memory of a 2 s run: "
                    f"{m['maxrss_mb']:.0f} MB (target < {MEMORY_TARGET_MB:.0f} MB)")

    print()
    for line in verdicts:
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
