"""The previous integrator, from git history, for measurements side by side with this one.

``BASELINE_COMMIT`` is the last accepted kernel (session 8: the generalized-alpha method beside
RK4, with numba's reference counting in every kernel); move it on when a faster kernel is accepted.  :func:`baseline_tree` extracts its ``sim_core`` into a folder and
:func:`run_child` runs code in a fresh interpreter on either tree, so both integrators see
the same machine and load in one run (``bench/simulate.py``) and the test of the kernel
against its predecessor (``tests/test_sim_core/test_kernel_baseline.py``) compares them.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: the last accepted integrator (issue 16, session 8)
BASELINE_COMMIT = "1d62022"


def baseline_tree(folder: str, commit: str = BASELINE_COMMIT) -> str:
    """The ``sim_core`` of ``commit`` (the previous integrator by default) from git history,
    extracted under ``folder``."""
    archive = subprocess.run(["git", "archive", commit, "sim_core"], cwd=ROOT, capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
    return folder


def copy_sim_core(folder: str) -> str:
    """This work tree's ``sim_core`` copied (without bytecode) under ``folder``: a tree timed
    against an extracted one runs from a folder like it (from the work tree, one run measured
    the same kernel 1.35-1.44x faster in wall time)."""
    shutil.copytree(os.path.join(ROOT, "sim_core"), os.path.join(folder, "sim_core"),
                    ignore=shutil.ignore_patterns("__pycache__"))
    return folder


def run_child(code: str, tree: str = ROOT, env: dict | None = None) -> dict:
    """Run ``code`` in a fresh interpreter importing ``sim_core`` from ``tree``; its last stdout
    line is JSON.  ``python -c`` puts the working folder first on sys.path."""
    env = dict(os.environ if env is None else env, PYTHONPATH=tree)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tree,
                          check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])
