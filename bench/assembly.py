"""Timing of model assembly and of the Campbell diagram against their targets.

    python bench/assembly.py [--repeat 5] [--campbell-repeat 2] [--blas-threads N]

* build: ``build_model(build_scenario('paper'))``, best of ``--repeat`` (target 0.5 s);
* campbell: ``campbell(model, eta=1.2, max_speed=600, n_speeds=100)`` on the built model,
  best of ``--campbell-repeat`` (target 5 s).

The Campbell time is dominated by 100 dense eigenproblems of ~150 x 150 state matrices.
On a small or shared machine OpenBLAS's default threading can make each one ~10x slower
than a single thread, so the BLAS thread count in effect is printed, and
``--blas-threads N`` sets it (through the environment, before numpy loads) to compare.
Exit status 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

BUILD_TARGET_S = 0.5
CAMPBELL_TARGET_S = 5.0
_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=5, help="model builds to time (best is reported)")
    p.add_argument("--campbell-repeat", type=int, default=2, help="Campbell diagrams to time")
    p.add_argument("--blas-threads", type=int, default=None,
                   help="set the BLAS/OpenMP thread count (default: leave the environment alone)")
    return p.parse_args()


def _blas_threads() -> str:
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        env = {v: os.environ[v] for v in _THREAD_VARS if v in os.environ}
        return f"threadpoolctl not installed; environment {env or 'unset'}"
    pools = [f"{p.get('internal_api')} {p.get('num_threads')}" for p in threadpool_info()]
    return ", ".join(pools) or "no BLAS pool reported"


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(max(repeat, 1)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _line(label: str, seconds: float, target: float) -> str:
    verdict = "PASS" if seconds <= target else "FAIL"
    return f"{label:<40} {seconds:8.3f} s   target {target:5.1f} s   {verdict}"


def main() -> int:
    args = _args()
    if args.blas_threads is not None:
        for var in _THREAD_VARS:
            os.environ[var] = str(args.blas_threads)

    import numpy as np  # noqa: F401  (after the thread settings)

    from sim_core.linear import campbell
    from sim_core.model import build_model
    from sim_core.presets import build_scenario

    build_model(build_scenario("paper"))     # warm imports and caches outside the timing
    t_build, model = _best(lambda: build_model(build_scenario("paper")), args.repeat)
    t_campbell, result = _best(lambda: campbell(model, eta=1.2, max_speed=600.0, n_speeds=100),
                               args.campbell_repeat)

    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; "
          f"BLAS threads: {_blas_threads()}")
    print(f"paper model: {model.structure.n_dof} DOFs; Campbell: {len(result.omega_L)} speeds x "
          f"{len(result.frequencies_hz[0])} modes, {len(result.critical_speeds)} critical speeds")
    lines = [_line(f"build paper model (best of {args.repeat})", t_build, BUILD_TARGET_S),
             _line(f"Campbell 100 pts (best of {args.campbell_repeat})", t_campbell, CAMPBELL_TARGET_S)]
    print("\n".join(lines))
    return 0 if all(line.endswith("PASS") for line in lines) else 1


if __name__ == "__main__":
    sys.exit(main())
