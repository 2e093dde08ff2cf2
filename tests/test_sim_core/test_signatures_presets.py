"""Fingerprints of simulated presets: each fault moves the indicators docs/model.md section 16.7 expects."""

from __future__ import annotations

import functools
import json
import subprocess
import sys

import pytest

from sim_core.presets import build_scenario
from sim_core.signatures import (DISPLACEMENT_CHANNELS, FINGERPRINT_KEYS, amplitude_spectrum, bearing_lines,
                                 find_peaks_labelled, fingerprint, label_margin_db)
from sim_core.simulate import simulate

#: one operating point for all presets (200/240 rad/s, eta = 1.2); the HP gap is opened in the
#: rub cases so that the LP blades, whose orbit (~60 um) exceeds the 20 um gap, do the rubbing
POINT = {"simulation.duration": 1.2, "simulation.discard": 0.3}
LP_ONLY_RUB = {"faults.rub.gap_H": 1e-3}


@functools.lru_cache(maxsize=None)
def run(preset: str):
    overrides = dict(POINT, **(LP_ONLY_RUB if "rub" in preset else {}))
    return simulate(build_scenario(preset, overrides=overrides))


@functools.lru_cache(maxsize=None)
def fp(preset: str) -> dict:
    return fingerprint(run(preset))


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


def test_healthy_peaks_carry_no_combination_labels_on_noise():
    """The healthy run's spectra hold many small bumps in broadband stretches (bearing
    rattle), each within the tolerance of some combination up to order 8.  Only lines clear
    of the noise floor by label_margin_db are named: the two 1X lines everywhere, and lines
    that stand out on several stations (3X_L on the LP side, X_L+3X_H on the HP side, 22-29 dB
    above the floor when measured); nothing of order 5 or more (before: 4X_L+3X_H, 6X_L+6X_H
    and the like on bumps 2-3 orders below 1X).  The rest are named by frequency."""
    result = run("paper")
    named_by_frequency = 0
    for channel in DISPLACEMENT_CHANNELS:
        table = find_peaks_labelled(amplitude_spectrum(result.channels[channel], result.sample_rate),
                                    result.omega_L, result.omega_H, extra_lines=bearing_lines(result.info))
        assert {"1X_L", "1X_H"} <= {p.label for p in table.peaks}, channel
        for peak in table.peaks:
            if peak.line_omega is None:
                assert peak.label == f"{peak.frequency_hz:.2f} Hz"
                named_by_frequency += 1
                continue
            order = abs(peak.m) + abs(peak.n) if peak.m is not None else 2.5
            assert order <= 4 and peak.floor_margin_db >= label_margin_db(order), (channel, peak.label)
    assert named_by_frequency > 100       # the bumps are there, named by their frequency


def test_paper_1X_H_phase_equals_the_bode_phase_at_constant_speed():
    """Both read the same keyphasor (the HP imbalance along +x).  The Bode window is the longest
    multiple of 6 revolutions: with omega_L / omega_H = 5/6 the LP's 1X then fits whole cycles
    and does not leak into the HP's 1X (order_tracking docstring); 0.5 deg leaves the
    difference between that window and the fingerprint's (the whole result, by least squares)."""
    from sim_core.signatures.runup import bode_data, rotor_keyphasor
    result, channel = run("paper"), "HP_turbine_disc.x"
    assert result.omega_L / result.omega_H == pytest.approx(5 / 6)
    revolutions = 6 * ((rotor_keyphasor(result, "H").events.size - 1) // 6)
    bode = bode_data(result, channel, "H", revolutions=revolutions)
    assert bode["n_points"] == 1
    phase = fp("paper")[f"{channel}.1X_H_phase"]
    assert abs((phase - bode["phase_lag_deg"][0] + 180.0) % 360.0 - 180.0) < 0.5
