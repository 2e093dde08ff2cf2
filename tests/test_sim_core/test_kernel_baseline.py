"""The kernel against its predecessor (``bench/baseline.py``'s commit, run from git history in a
child process): a faster kernel must give today's channels within rounding.

0.05 s from the start of each preset, before the chaotic presets amplify rounding (docs/model.md
section 16.5: ~1e4 per 0.1 s), at the predecessor's default step (three per 10 kHz sample; today's
default follows the stability limit alone, and at that step every sample is a step's end).  A kernel that only reorders sums stays far inside the bound: the
linear part by uncoupled blocks (tried in session 5, not kept: slower inside the kernel) gave a
worst relative difference of a channel's RMS of 1.3e-13 (loose_rub, rub_H.force).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from sim_core.stations import PROFILE_CHANNELS

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from baseline import baseline_tree, run_child  # noqa: E402

PRESETS = ("paper", "loose", "rub", "loose_rub")
CHANNEL_RMS = """
import json
import numpy as np
from sim_core.presets import build_scenario
from sim_core.simulate import prepare, run
out = {}
for preset in %r:
    r = run(prepare(build_scenario(preset=preset, overrides={"simulation.duration": 0.05, "simulation.discard": 0.0,
                                                             "simulation.step": 1e-4 / 3})))
    out[preset] = {name: float(np.sqrt(np.mean(x ** 2))) for name, x in r.channels.items()}
print(json.dumps(out))
""" % (PRESETS,)


@pytest.fixture(scope="module")
def channel_rms(tmp_path_factory):
    """RMS of every channel of each preset: (this kernel, the previous one)."""
    folder = tmp_path_factory.mktemp("baseline")
    # the previous tree compiles its kernels once, into a cache of its own
    env = dict(os.environ, NUMBA_CACHE_DIR=str(folder / "numba-cache"))
    old = run_child(CHANNEL_RMS, baseline_tree(str(folder)), env)
    return run_child(CHANNEL_RMS), old


@pytest.mark.slow
@pytest.mark.parametrize("preset", PRESETS)
def test_channels_equal_the_previous_kernel(channel_rms, preset):
    new, old = (rms[preset] for rms in channel_rms)
    # every channel of the previous kernel, plus the speed and keyphasor channels it did not store
    assert set(new) - set(old) <= set(PROFILE_CHANNELS) and set(old) <= set(new)
    for name, value in old.items():
        assert abs(new[name] - value) <= 1e-9 * abs(value), (name, new[name], value)
