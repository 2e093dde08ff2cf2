"""Gravity and the static equilibrium: the state every gravity run starts from and measures
its gaps from."""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.linear import nonlinear_static_force, static_equilibrium
from sim_core.model import build_model
from sim_core.presets import build_scenario
from sim_core.signatures import amplitude_spectrum
from sim_core.simulate import simulate

GRAVITY = {"structure.gravity.enabled": True}


@pytest.mark.parametrize("preset", ["paper", "loose"])
def test_static_equilibrium_balances_the_weight(preset):
    model = build_model(build_scenario(preset, overrides=GRAVITY))
    q = static_equilibrium(model)
    fg = model.gravity_force
    residual = fg + nonlinear_static_force(model, q) - model.structure.K @ q
    assert np.linalg.norm(residual) <= 1e-8 * np.linalg.norm(fg)
    # everything sags (x is vertical, gravity along -x) and by less than a clearance-scale amount
    for name in ("LP_turbine_disc", "HP_turbine_disc", "inner_casing", "bearing3_pedestal"):
        st = model.structure.stations[name]
        assert -1e-3 < q[st.x] < 0.0
        assert q[st.y] == pytest.approx(0.0, abs=1e-12)


def test_loose_pedestal_is_seated_by_gravity():
    """With gravity the bearing-3 pedestal is pressed onto its seat (k_p2 branch, d < 0), so
    a looseness that opens only upwards stays closed under the small imbalance forces."""
    model = build_model(build_scenario("loose", overrides=GRAVITY))
    q = static_equilibrium(model)
    lp = model.looseness[0]
    d = q[lp.pedestal.x] - q[lp.casing.x]
    assert d < 0.0


def test_a_balanced_rotor_vibrates_about_its_static_equilibrium_at_the_ball_pass_frequency():
    """Without imbalance a run from the static equilibrium stays there on average; what is
    left is the varying-compliance vibration of the ball bearings under the weight, at
    N_b x cage speed of a support bearing (eq. 20), not a drift."""
    scenario = build_scenario("paper", overrides={**GRAVITY, "imbalance.e_L": 0.0, "imbalance.e_H": 0.0,
                                                  "simulation.duration": 0.6, "simulation.discard": 0.1})
    model = build_model(scenario)
    q = static_equilibrium(model)
    result = simulate(scenario)
    vc = {b["varying_compliance"] for b in result.info["bearing_frequencies"].values()}
    for name in ("LP_turbine_disc", "HP_turbine_disc", "inner_casing"):
        x = result.channels[f"{name}.x"]
        q_x = q[model.structure.stations[name].x]
        assert abs(x.mean() - q_x) < 1e-3 * abs(q_x)
        spectrum = amplitude_spectrum(x - x.mean(), result.sample_rate)
        k = int(np.argmax(spectrum.amplitude[1:])) + 1
        bin_omega = 2 * np.pi * result.sample_rate / x.size
        assert min(abs(2 * np.pi * spectrum.frequency_hz[k] - w) for w in vc) <= 2 * bin_omega
