#!/usr/bin/env python
"""Which integration method is nearer the converged answer where RK4 and generalized-alpha
differ (docs/validation.md): each method at its default step h, at h/2 and at h/4.

- A regular response (``paper``, eta = 1, 200 rad/s, gravity on; one run each): the 1X-7X
  lines [m] of ``bearing3_pedestal.x`` and ``inner_casing.x`` (least-squares amplitudes, as
  ``bench/paper_claims.py``), each as its difference [%] from RK4 at h/4.
- A chaotic one (``paper``, eta = 1, 200 rad/s, gravity off; ``--members`` members): the
  casings' x p-p [m], as the members' mean +- its standard error.

Usage: ``python bench/method_accuracy.py [--members 8]`` (about 2 minutes on one core).
"""

from __future__ import annotations

import argparse
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.join(ROOT, "tests"))

import numpy as np  # noqa: E402
from signal_helpers import line_amplitude_lsq as line  # noqa: E402  (shared with the tests)

from sim_core.presets import build_scenario  # noqa: E402
from sim_core.simulate import prepare, simulate  # noqa: E402

METHODS = ("rk4", "generalized_alpha")
DIVISORS = (1, 2, 4)
#: the claims' steady window (bench/paper_claims.py) at eta = 1, 200 rad/s
BASE = {"operating.eta": 1.0, "simulation.duration": 1.8, "simulation.discard": 0.6}
LINE_CHANNELS = ("bearing3_pedestal.x", "inner_casing.x")
CASINGS = ("inner_casing.x", "outer_casing.x")


def runs(overrides: dict):
    """(method, divisor) -> the result at the method's default step / divisor."""
    out = {}
    for method in METHODS:
        settings = {**BASE, **overrides, "simulation.method": method}
        step = prepare(build_scenario("paper", overrides=settings)).step
        for div in DIVISORS:
            out[method, div] = simulate(build_scenario("paper", overrides={**settings, "simulation.step": step / div}))
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--members", type=int, default=8, help="ensemble members of the chaotic case")
    args = parser.parse_args()
    regular = runs({"structure.gravity.enabled": True, "simulation.ensemble.size": 1})
    for ch in LINE_CHANNELS:
        lines = {key: np.array([line(r.channels[ch], r.t, n * 200.0) for n in range(1, 8)])
                 for key, r in regular.items()}
        reference = lines["rk4", 4]
        print(f"[regular] {ch} 1X-7X lines, RK4 at h/4 [m]: " + " ".join(f"{a:.3e}" for a in reference))
        for (method, div), amplitudes in lines.items():
            differences = " ".join(f"{d:+.3f}" for d in 100 * (amplitudes / reference - 1))
            print(f"[regular]   {method:17s} h/{div}: {differences} % against RK4 at h/4")
    chaotic = runs({"structure.gravity.enabled": False, "simulation.ensemble.size": args.members})
    for ch in CASINGS:
        for (method, div), r in chaotic.items():
            pp = np.array([np.ptp(m[ch]) for m in r.member_channels()])
            error = pp.std(ddof=1) / np.sqrt(pp.size)
            print(f"[chaotic] {ch} p-p, {method:17s} h/{div}: {pp.mean():.4e} +- {error:.1e} m "
                  f"(mean +- standard error of {pp.size} members)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
