"""Fingerprints of simulated presets: each fault moves the indicators docs/model.md section 16.7 expects."""

from __future__ import annotations

import functools
import json
import subprocess
import sys

import pytest

from sim_core.presets import build_scenario
from sim_core.signatures import FINGERPRINT_KEYS, fingerprint
from sim_core.simulate import simulate

#: one operating point for all presets (200/240 rad/s, eta = 1.2); the HP gap is opened in the
#: rub cases so that the LP blades, whose orbit (~60 um) exceeds the 20 um gap, do the rubbing
POINT = {"simulation.duration": 1.2, "simulation.discard": 0.3}
LP_ONLY_RUB = {"faults.rub.gap_H": 1e-3}


@functools.lru_cache(maxsize=None)
def fp(preset: str) -> dict:
    overrides = dict(POINT, **(LP_ONLY_RUB if "rub" in preset else {}))
    return fingerprint(simulate(build_scenario(preset, overrides=overrides)))


@pytest.mark.parametrize("preset", ["paper", "loose", "rub", "loose_rub"])
def test_same_keys_json_safe(preset):
    f = fp(preset)
    assert set(f) == set(FINGERPRINT_KEYS)
    json.dumps(f, allow_nan=False)


def test_paper_does_not_rub():
    assert fp("paper")["rub_L.class"] == "none"
    assert fp("paper")["rub_H.class"] == "none"


@pytest.mark.parametrize("preset", ["rub", "loose_rub"])
def test_lp_rubs_where_its_orbit_exceeds_the_gap(preset):
    assert fp("paper")["LP_turbine_disc.orbit.major"] > 2e-5      # the healthy orbit passes the gap
    assert fp(preset)["rub_L.class"] in ("partial", "full_annular")
    assert fp(preset)["rub_L.contact_fraction"] > 0.5


def test_looseness_indicators_move():
    """docs/model.md 16.7: the loose pedestal shows an offset and a strong 2X; rub does not."""
    healthy, loose, rub = fp("paper"), fp("loose"), fp("rub")
    assert loose["bearing3_pedestal.x.mean"] > 1e-5 > abs(healthy["bearing3_pedestal.x.mean"]) * 100
    assert loose["bearing3_pedestal.x.1X_H_amp"] > 10 * healthy["bearing3_pedestal.x.1X_H_amp"]
    assert loose["bearing3_pedestal.x.2X_H_amp"] > 10 * healthy["bearing3_pedestal.x.2X_H_amp"]
    assert abs(rub["bearing3_pedestal.x.mean"]) < 1e-7


def test_rub_indicators_move():
    """Rub bounds the LP orbit at the casing and shows force and contact; looseness alone does not."""
    healthy, rub, loose = fp("paper"), fp("rub"), fp("loose")
    assert rub["rub_L.peak_force"] > 1.0 and healthy["rub_L.peak_force"] == 0.0
    assert loose["rub_L.contact_fraction"] == 0.0
    assert rub["LP_turbine_disc.orbit.major"] < 0.7 * healthy["LP_turbine_disc.orbit.major"]


def test_cli_signature_round_trip(tmp_path):
    out = tmp_path / "r.npz"
    cmd = [sys.executable, "-m", "dualrotor.cli", "simulate", "--preset", "paper", "--quiet",
           "--set", "simulation.duration=0.3", "--set", "simulation.discard=0.1", "--out", str(out), "--json"]
    summary = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    assert set(summary["fingerprint"]) == set(FINGERPRINT_KEYS)
    printed = json.loads(subprocess.run([sys.executable, "-m", "dualrotor.cli", "signature", str(out)],
                                        check=True, capture_output=True, text=True).stdout)
    assert printed == summary["fingerprint"]
