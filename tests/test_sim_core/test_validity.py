"""Validity warnings (sim_core.signatures.validity): on presets at operating points whose answer
is known to lie outside the model, on a healthy point, and on synthetic signals."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.presets import build_scenario
from sim_core.result import SimulationResult
from sim_core.signatures.validity import (CONTACT_LAW_MAX_PENETRATION_SHARE, NOT_STATIONARY_GROWTH,
                                          validity_warnings)
from sim_core.simulate import prepare, simulate
from sim_core.stations import OUTPUT_STATIONS

FS = 2000.0


def _result(preset: str, signals: dict[str, np.ndarray], **overrides) -> SimulationResult:
    """A result of ``preset``'s scenario whose channels are the given signals (zeros elsewhere)."""
    scenario = build_scenario(preset=preset, overrides={"simulation.sample_rate": FS, **overrides})
    n = next(iter(signals.values())).size
    channels = {f"{s}.{d}": np.zeros(n) for s in OUTPUT_STATIONS for d in ("x", "y")}
    channels.update({f"rub_{r}.{k}": np.zeros(n) for r in "LH" for k in ("force", "contacts")})
    channels.update(signals)
    return SimulationResult(t=0.3 + np.arange(1, n + 1) / FS, channels=channels,
                            scenario=scenario.model_dump(mode="json"))


def _codes(result: SimulationResult) -> set[str]:
    return {w["code"] for w in result.warnings}


def test_loose_rub_at_275_is_dry_whirl_beyond_the_contact_law():
    """The dry whirl is the attractor reached from the linear steady orbit (which starts the
    discs beyond their gaps); from the default gap-limited start the same point settles on HP
    full annular rub (docs/validation.md: two attractors).  The LP disc 1.2 mm through its gap
    stiffens the contact beyond what the automatic step was chosen for: that step diverges at
    0.3 s, and the run is repeated at 0.75 of it, which says so."""
    result = simulate(build_scenario(preset="loose_rub", overrides={"operating.omega_L": 275.0,
                                                                   "operating.omega_H": 275.0,
                                                                   "simulation.initial_state": "linear_steady"}))
    assert {"dry_whirl", "contact_law_exceeded", "step_reduced"} <= _codes(result)
    reduced = next(w for w in result.warnings if w["code"] == "step_reduced")
    assert 0.0 < reduced["time_s"] < 1.3 and reduced["channel"] and "diverged" in reduced["message"]
    assert result.info["stability_share"] == pytest.approx(0.75 * 0.8)
    assert result.summary()["warnings"] == result.warnings
    for w in result.warnings:
        assert set(w) == {"code", "message", "time_s", "channel"} and w["message"]
    assert SimulationResult.from_npz(result.to_npz_bytes()).warnings == result.warnings


def test_paper_at_200_240_has_no_warnings():
    assert simulate(build_scenario(preset="paper", overrides={"operating.omega_L": 200.0,
                                                             "operating.omega_H": 240.0})).warnings == []


def test_growing_orbit_is_not_stationary_and_a_beat_is_not():
    t = np.arange(1400) / FS
    # the amplitude grows 2x over the window: the last third's RMS ~1.7x the first's
    growing = 1e-5 * (1.0 + t / t[-1]) * np.sin(2 * np.pi * 40.0 * t)
    flagged = validity_warnings(_result("paper", {"HP_turbine_disc.x": growing}))
    assert [(w["code"], w["channel"]) for w in flagged] == [("not_stationary", "HP_turbine_disc.x")]
    # a beat of 38.2 and 31.8 Hz (the paper's two speeds): its envelope swings 0..2 but the
    # thirds' RMS stay within NOT_STATIONARY_GROWTH (4.5 beat periods in the window)
    beat = 1e-5 * (np.sin(2 * np.pi * 38.2 * t) + np.sin(2 * np.pi * 31.8 * t))
    assert validity_warnings(_result("paper", {"HP_turbine_disc.x": beat})) == []
    assert NOT_STATIONARY_GROWTH == pytest.approx(0.25)


def test_the_default_window_starts_after_the_start_transient_and_is_judged():
    """The default discard (0.6 s) lets the slowest linear mode decay below 10 % (its 1 % time is
    1.08 s at 200/240 rad/s), and the default window keeps 0.7 s, whose thirds span the beat:
    growth over it is flagged (docs/model.md section 13, discarded start)."""
    prep = prepare(build_scenario(preset="paper"))
    sim = prep.scenario.simulation
    assert prep.slowest_decay_time == pytest.approx(1.08, abs=0.01)
    assert 0.5 * prep.slowest_decay_time <= sim.discard
    t = np.arange(round((sim.duration - sim.discard) * FS)) / FS
    growing = 1e-5 * (1.0 + t / t[-1]) * np.sin(2 * np.pi * 40.0 * t)
    assert [w["code"] for w in validity_warnings(_result("paper", {"HP_turbine_disc.x": growing}))] == ["not_stationary"]


def test_a_window_shorter_than_three_beat_periods_is_not_judged():
    """0.3 s kept at 200/240 rad/s: thirds of 0.1 s, shorter than the 0.157 s beat, where a
    beat's swell reads as growth (the paper preset's 0.4 s runs did)."""
    t = np.arange(600) / FS
    growing = 1e-5 * (1.0 + 2.0 * t / t[-1]) * np.sin(2 * np.pi * 40.0 * t)
    assert validity_warnings(_result("paper", {"HP_turbine_disc.x": growing})) == []
    assert [w["code"] for w in validity_warnings(_result("paper", {"HP_turbine_disc.x": growing},
                                                         **{"operating.omega_H": 200.0}))] == ["not_stationary"]


@pytest.mark.parametrize("depth_share, flagged", [(0.9 * CONTACT_LAW_MAX_PENETRATION_SHARE, False),
                                                  (1.1 * CONTACT_LAW_MAX_PENETRATION_SHARE, True)])
def test_contact_law_flag_at_its_penetration_share(depth_share, flagged):
    """A circular HP orbit of radius gap (1 + share) relative to a still casing."""
    gap = 2e-5
    t = np.arange(1400) / FS
    radius = gap * (1.0 + depth_share)
    signals = {"HP_turbine_disc.x": radius * np.cos(2 * np.pi * 38.2 * t),
               "HP_turbine_disc.y": radius * np.sin(2 * np.pi * 38.2 * t)}
    codes = [w["code"] for w in validity_warnings(_result("rub", signals))]
    assert codes == (["contact_law_exceeded"] if flagged else [])


def test_dry_whirl_needs_full_contact_and_backward_whirl():
    t = np.arange(1400) / FS
    w = 2 * np.pi * 38.2
    backward = {"HP_turbine_disc.x": 1e-5 * np.cos(w * t), "HP_turbine_disc.y": -1e-5 * np.sin(w * t)}
    full_contact = {"rub_H.contacts": np.full(t.size, 3.0), "rub_H.force": np.full(t.size, 10.0)}
    assert [x["code"] for x in validity_warnings(_result("rub", {**backward, **full_contact}))] == ["dry_whirl"]
    forward = {"HP_turbine_disc.x": 1e-5 * np.cos(w * t), "HP_turbine_disc.y": 1e-5 * np.sin(w * t)}
    assert validity_warnings(_result("rub", {**forward, **full_contact})) == []
    assert validity_warnings(_result("rub", backward)) == []
