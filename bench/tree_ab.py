#!/usr/bin/env python
"""This tree's integrator against the one of a git revision, in alternating processes.

``python bench/tree_ab.py REV [--pairs 16] [--duration 0.3] [--case TEXT]`` extracts
``sim_core`` of REV and copies this tree's (``bench/baseline.py``: both run from a temporary
folder), checks that both trees give the same channels bit for bit on the cases below (or
those whose label holds a ``--case`` TEXT), then runs pairs of fresh processes, one per
tree, in alternating order; each process times every case (CPU s per simulated second and
member, best of ``REPEATS`` runs of ``--duration`` simulated seconds).  Printed: each pair's ratios (this tree / REV) as it ends,
then per case each tree's median and the median and range of the pairs' ratios, and the ratio
of each tree's best run (contention only adds time, so the best is the least disturbed).

One tree per process, because two trees imported side by side in one process do not run
alike: on identical code the one imported second ran 7-25 % slower (single runs).  Many short
pairs, because this machine's speed swings by up to 2x over minutes (docs/model.md section
13); a pair sees one speed, and its ratio is what to read (identical trees: medians within
3 % over 10 pairs).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))

from baseline import baseline_tree, copy_sim_core, run_child  # noqa: E402

#: (label, preset, overrides): the methods, an ensemble and a varying speed
CASES = [("loose_rub rk4", "loose_rub", {}),
         ("paper rk4", "paper", {}),
         ("loose_rub generalized_alpha", "loose_rub", {"simulation.method": "generalized_alpha"}),
         ("rub rk4, 4 members", "rub", {"simulation.ensemble.size": 4}),
         ("loose_rub rk4, 4 members", "loose_rub", {"simulation.ensemble.size": 4}),
         ("loose_rub rk4 ramp", "loose_rub", {"operating.profile.kind": "ramp", "operating.profile.omega_L_end": 260.0,
                                              "operating.profile.omega_H_end": 300.0})]
REPEATS = 3

CHILD = """
import hashlib, json, os, sys
for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(variable, "1")
from sim_core.presets import build_scenario
from sim_core.simulate import prepare, run
cases, duration, repeats = json.loads(sys.argv[1])
out = []
for preset, overrides in cases:
    prep = prepare(build_scenario(preset, None, {"simulation.duration": duration, "simulation.discard": 0.0,
                                                 **overrides}))
    result = run(prep)
    digest = hashlib.sha256()
    for member in result.member_channels():
        for name in sorted(member):
            digest.update(member[name].tobytes())
    best = min(run(prep).info["cpu_time_s"] for _ in range(repeats)) if repeats else None
    members = prep.scenario.simulation.ensemble.size
    out.append([digest.hexdigest(), None if best is None else best / duration / members])
print(json.dumps(out))
"""


def measure(tree: str, cases: list, duration: float, repeats: int) -> list:
    """[channel digest, CPU s per simulated s and member (None if ``repeats`` is 0)] per case,
    from a fresh process on ``tree``."""
    spec = json.dumps([[[preset, overrides] for _, preset, overrides in cases], duration, repeats])
    return run_child(f"import sys; sys.argv[1:] = [{spec!r}]\n" + CHILD, tree)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="the git revision to compare with (its sim_core)")
    parser.add_argument("--pairs", type=int, default=16, help="pairs of processes")
    parser.add_argument("--duration", type=float, default=0.3, help="simulated seconds per timed run")
    parser.add_argument("--case", action="append", default=[], metavar="TEXT",
                        help="only the cases whose label holds TEXT (repeatable; default: all)")
    args = parser.parse_args(argv)
    cases = [case for case in CASES if not args.case or any(text in case[0] for text in args.case)]
    if not cases:
        parser.error(f"--case: no case label holds {' or '.join(map(repr, args.case))} "
                     f"(labels: {', '.join(c[0] for c in CASES)})")
    with tempfile.TemporaryDirectory(prefix="other-") as other, tempfile.TemporaryDirectory(prefix="this-") as this:
        baseline_tree(other, args.rev)
        copy_sim_core(this)                     # like for like: both trees from a copy
        first = {tree: measure(tree, cases, args.duration, 0) for tree in (this, other)}      # compiles both
        same = [a[0] == b[0] for a, b in zip(first[this], first[other])]
        print(f"[tree_ab] this tree against {args.rev}: channels bit-identical on "
              f"{sum(same)} of {len(cases)} cases" + ("" if all(same) else
              " (different: " + ", ".join(c[0] for c, s in zip(cases, same) if not s) + ")"), flush=True)
        times = {this: [], other: []}
        for pair in range(args.pairs):
            for tree in ((this, other) if pair % 2 == 0 else (other, this)):
                times[tree].append([cost for _, cost in measure(tree, cases, args.duration, REPEATS)])
            print(f"[tree_ab] pair {pair + 1}/{args.pairs}: ratios "
                  + " ".join(f"{a / b:.3f}" for a, b in zip(times[this][-1], times[other][-1])), flush=True)
    for i, (label, _, _) in enumerate(cases):
        mine = [run[i] for run in times[this]]
        theirs = [run[i] for run in times[other]]
        ratios = [a / b for a, b in zip(mine, theirs)]
        print(f"[tree_ab] {label:30s} CPU s per simulated s: this {statistics.median(mine):.4f}, "
              f"{args.rev} {statistics.median(theirs):.4f}; ratio median {statistics.median(ratios):.3f} "
              f"(range {min(ratios):.3f}-{max(ratios):.3f}, {args.pairs} pairs); best of all runs: this "
              f"{min(mine):.4f}, {args.rev} {min(theirs):.4f}, ratio {min(mine) / min(theirs):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
