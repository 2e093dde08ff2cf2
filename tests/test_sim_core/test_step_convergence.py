"""Step convergence per preset family (issue 15; docs/validation.md, "Step convergence"):
the default step's run and its h/2 twin (``simulation.check_step``) at the default window.

The default window starts at 0.6 s, when the slowest linearised mode (the 30.5 Hz backward
mode, 2.2 % damping) has decayed to 10 % (``info.transient`` gives its 1 % time, 1.08 s).  From
the former 0.3 s the window kept a remnant of the start transient whose size depends on the
step through the first ~30 ms, where the start amplifies step-level differences ~1000-fold;
on ``paper`` it moved 4 of 181 values by > 1 % (bearing3_ring.x.max_abs 1.8 %, 1.1 % at h/4),
which a smaller step does not remove; from 0.6 s none moves by 1 %.

Chaotic presets are compared as 8-member ensemble means with the family-wise test of
:func:`sim_core.ensemble.statistic_differences`; a value within 1 % or within that scatter has
not moved.  The criterion itself is tested on synthetic fingerprints below (it flags a real
shift and not scatter).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.ensemble import _circular_statistics, circular_difference, statistic_differences
from sim_core.presets import build_scenario
from sim_core.signatures import FINGERPRINT_KEYS
from sim_core.signatures.fingerprint import FINGERPRINT_TEXT_KEYS
from sim_core.simulate import simulate

#: members of the chaotic presets' ensembles.  With 8, the RMS rub force of ``rub`` moved by
#: 0.05-1.07 % at h/2 over six starts 1e-10 m apart (RK4; resolution 2.2-3.3 %): the default start
#: sat at 0.97 % and, after a round-off change of the ball loop, at 1.07 %, so "< 1 %" read one
#: realisation's luck.  16 members halve the scatter of the means
MEMBERS = 16
#: rub statistics an analyst reads first (issue 15.3) and the turbine disc's response: in the rub
#: presets they are resolved to < 5 % by 16 members and move by < 1 % (measured, rub / loose_rub:
#: RMS rub force 0.65 % / 0.41 % with resolution 1.7 % / 1.9 %, contact fraction 0.20 % / 0.14 %,
#: HP disc RMS and 1X_H <= 0.03 %)
RESOLVED = ("rub_H.rms_force", "rub_H.contact_fraction", "HP_turbine_disc.x.rms", "HP_turbine_disc.x.1X_H_amp")

def _checked(preset: str, members: int, **overrides) -> dict:
    r = simulate(build_scenario(preset=preset, overrides={"simulation.check_step": True,
                                                          "simulation.ensemble.size": members, **overrides}))
    return r.info["step_check"] | {"warnings": [w["code"] for w in r.warnings]}


@pytest.mark.slow
def test_paper_every_value_within_one_percent_at_half_the_step():
    """paper (regular, one member): every one of the ~209 numeric fingerprint values moves by
    less than 1 % at h/2 (measured: largest 0.85 %, bearing3_ring.y.max_abs), the 28 phase lags
    among them as the move of their line's vector (largest 0.39 %, bearing3_pedestal.x.2X_H)."""
    check = _checked("paper", 1)
    assert len(check["differences"]) >= 175
    assert sum(key.endswith("_phase") for key in check["differences"]) == 28
    worst = {k: round(d["relative"], 4) for k, d in check["differences"].items() if d["relative"] >= 0.01}
    assert worst == {}
    assert check["not_converged"] == [] and check["warnings"] == []


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["loose", "rub", "loose_rub"])
def test_fault_presets_no_value_moves_beyond_the_ensemble_scatter(preset):
    """Every numeric fingerprint value of the 16-member ensemble moves by < 1 % at h/2 or by less
    than the ensemble's scatter (no value significant).  In the rub presets the robust
    statistics are also resolved (< 5 %) and within 1 %.  ``loose`` (no rub) is more chaotic:
    its disc RMS is resolved only to ~7 % by 16 members (moved 0.74 %, not significant)."""
    _assert_converged(_checked(preset, MEMBERS), preset)


def _assert_converged(check: dict, preset: str, within_percent=RESOLVED) -> None:
    d = check["differences"]
    assert len(d) >= 175
    assert check["not_converged"] == [], {k: d[k] for k in check["not_converged"]}
    assert "step_not_converged" not in check["warnings"]
    if preset != "loose":
        for key in within_percent:
            assert d[key]["resolution"] < 0.05 and d[key]["relative"] < 0.01, (key, d[key])


@pytest.mark.slow
def test_generalized_alpha_paper_every_value_within_one_percent_at_half_the_step():
    """``simulation.method = generalized_alpha`` at its default step (0.8 of 1.762 / omega_max,
    2.75e-5 s): every value of the regular paper response moves by < 1 % at h/2 (measured largest
    0.35 %, bearing3_pedestal.x.max_abs; RK4 0.52 %).  Its dissipation of the unresolved 8.2 kHz
    contact mode matters: without it (rho_b = 1, leapfrog-like) the LP disc's 1X_L orbit
    inclination moved 1.48 %, a line beside the 30.5 Hz backward mode whose step-dependent start
    transient leaks into it; rho_b = 0.5 moved it 1.02 %."""
    check = _checked("paper", 1, **{"simulation.method": "generalized_alpha"})
    assert len(check["differences"]) >= 175
    assert check["not_converged"] == [] and check["max_relative"] < 0.01 and check["warnings"] == []


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["loose", "rub", "loose_rub"])
def test_generalized_alpha_fault_presets_no_value_moves_beyond_the_ensemble_scatter(preset):
    """The fault presets' check with the generalized-alpha method: no value of the 16-member
    ensembles moves significantly, and the robust rub and disc statistics are resolved and move
    < 1 % (measured, rub / loose_rub: RMS rub force 0.35 % / 0.31 %, contact fraction <= 0.04 %, HP
    disc RMS and 1X_H <= 0.07 %)."""
    _assert_converged(_checked(preset, MEMBERS, **{"simulation.method": "generalized_alpha"}), preset)


# ----------------------------------------------------------------------------- the criterion
def _fingerprint(mean: float, std: float) -> dict:
    return {k: {"mean": mean, "std": std, "min": mean - 2 * std, "max": mean + 2 * std}
            for k in FINGERPRINT_KEYS if k not in FINGERPRINT_TEXT_KEYS}


def test_the_check_flags_a_shift_beyond_the_scatter_and_not_the_scatter():
    """8 members, std 0.1 (standard error of a difference 0.053): over ~180 compared values a
    shift of 0.2 (3.8 standard errors, what chance gives about once per check) is scatter, a
    shift of 0.5 (9.4) is a moved value; one member: anything above 1 % is."""
    a, b = _fingerprint(1.0, 0.1), _fingerprint(1.0, 0.1)
    b["LP_turbine_disc.x.rms"] = {**b["LP_turbine_disc.x.rms"], "mean": 1.2}
    b["HP_turbine_disc.x.rms"] = {**b["HP_turbine_disc.x.rms"], "mean": 1.5}
    d = statistic_differences(a, b, 8)
    assert len(d) > 150
    assert [k for k, v in d.items() if v["significant"]] == ["HP_turbine_disc.x.rms"]
    assert d["LP_turbine_disc.x.rms"]["relative"] == pytest.approx(0.2 / 1.2)
    # the threshold: Student's t at 1 % / 2n two-sided with 14 degrees of freedom (~5.7), over the scale 1.2
    assert d["LP_turbine_disc.x.rms"]["resolution"] == pytest.approx(5.7 * 0.1 * math.sqrt(2 / 7) / 1.2, rel=0.03)
    single = statistic_differences(_fingerprint(1.0, 0.0), {**_fingerprint(1.0, 0.0), "LP_turbine_disc.x.rms":
                                                            {"mean": 1.011, "std": 0.0, "min": 1.011, "max": 1.011}}, 1)
    assert [k for k, v in single.items() if v["significant"]] == ["LP_turbine_disc.x.rms"]


def test_inclinations_are_axes_modulo_pi():
    """-1.56 and +1.56 rad are nearly one axis: they differ by 0.02 rad, not 3.12, and their
    ensemble mean is near +-pi/2, not 0."""
    assert circular_difference(1.56, -1.56, math.pi) == pytest.approx(math.pi - 3.12)
    assert circular_difference(0.3, 0.5, math.pi) == pytest.approx(0.2)
    stats = _circular_statistics(np.array([1.56, -1.56, 1.55]), math.pi)
    assert abs(abs(stats["mean"]) - math.pi / 2) < 0.02
    assert stats["max"] - stats["min"] == pytest.approx((math.pi - 1.56) - 1.55, abs=1e-9)   # -1.56 is pi - 1.56
    a = {"LP_turbine_disc.orbit_1X_L.inclination": {"mean": 1.56, "std": 0.0, "min": 1.56, "max": 1.56},
         "LP_turbine_disc.orbit_1X_L.major": {"mean": 1.0, "std": 0.0, "min": 1.0, "max": 1.0},
         "LP_turbine_disc.orbit_1X_L.minor": {"mean": 0.1, "std": 0.0, "min": 0.1, "max": 0.1}}
    b = {**a, "LP_turbine_disc.orbit_1X_L.inclination": {"mean": -1.56, "std": 0.0, "min": -1.56, "max": -1.56}}
    d = statistic_differences(a, b, 1)["LP_turbine_disc.orbit_1X_L.inclination"]
    assert d["relative"] == pytest.approx((math.pi - 3.12) / 1.56)
