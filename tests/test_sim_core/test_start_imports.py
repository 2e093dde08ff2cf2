"""What a run's start imports: scipy's signal-processing submodules (scipy.signal pulls in
scipy.stats, ~1 s of a fresh process's start; issue 16's cached start under 2 s) load only
when a signature needs them, not for the validity warnings every run computes.

Checked in a fresh interpreter (an in-process check would see the modules other tests
loaded); the same interpreter then computes a fingerprint, which must load scipy.signal, so
the check sees a module that is loaded."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: scipy submodules a run does not need (scipy.linalg it does)
SIGNAL_PROCESSING = ("scipy.signal", "scipy.stats", "scipy.interpolate", "scipy.ndimage")

_CHILD = f"""
import json, sys
from sim_core.presets import build_scenario
from sim_core.simulate import prepare, run
result = run(prepare(build_scenario(preset="loose_rub", overrides={{"simulation.duration": 0.01,
                                                                   "simulation.discard": 0.0}})))
after_run = [m for m in {SIGNAL_PROCESSING!r} if m in sys.modules]
from sim_core.signatures import fingerprint
fingerprint(result)
print(json.dumps({{"after_run": after_run, "after_fingerprint": "scipy.signal" in sys.modules}}))
"""


def test_a_run_imports_no_signal_processing_module():
    proc = subprocess.run([sys.executable, "-c", _CHILD], cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["after_run"] == []
    assert out["after_fingerprint"] is True
