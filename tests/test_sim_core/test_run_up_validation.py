"""A slow run-up of the `paper` layout through its first forward 1X_L critical against the
linear unbalance response (sim_core.unbalance), and the effect of the ramp rate (issue 17).

Why these settings: on the gravity-free `paper` preset the steady 1X at 150 rad/s is 2.7-4x
the linear response, because the ball bearings run inside their clearance, where the Hertz
law has no stiffness at all.  The linear response linearises the bearings at their static
load.  So here gravity is on (the static load presses the balls), the clearance is 0, and
the LP imbalance is 1e-7 m (0.4 um at the critical), so the orbit stays far below the
static ball deflection and the bearings are linear-like.  Measured at 240, 268 and 300 rad/s
at constant speed: 1X within 0.15 % of the linear amplitude and 0.3 deg of its phase.  The
HP imbalance is 0, so the LP disc's response is LP-synchronous only.  omega_H / omega_L =
1.2 along the ramp, as in the linear response.

The run-up goes 250 -> 290 rad/s (the critical is near 268 rad/s, 2.2 % damping, half-power
band about 12 rad/s).  At 2.5 rad/s^2 (16 s), the slow ramp, it matches the quasi-static
linear answer.  At 20 rad/s^2 (2 s) the peak comes out lower and later, as the classical
passage-through-resonance result says (F. M. Lewis, Trans. ASME 54 (1932) 253-261; the
single-mode Jeffcott reference is test_passage_through_resonance.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.model import build_model
from sim_core.presets import build_scenario
from sim_core.signatures import order_tracking as ot
from sim_core.simulate import simulate
from sim_core.unbalance import unbalance_response

ETA = 1.2
LINEAR_LIKE = {"structure.gravity.enabled": True, "structure.bearings.balls.clearance": 0.0,
               "imbalance.e_L": 1e-7, "imbalance.e_H": 0.0, "simulation.discard": 0.5}


def _bode(duration: float):
    """1X of LP_turbine_disc.x against the LP keyphasor over a 250 -> 290 rad/s ramp, and the
    linear response at the same speeds (windows of 4 revolutions: 0.5 rad/s of speed at the
    slow ramp)."""
    scenario = build_scenario("paper", overrides={
        **LINEAR_LIKE, "operating.omega_L": 250.0, "operating.omega_H": 250.0 * ETA,
        "operating.profile.kind": "ramp", "operating.profile.omega_L_end": 290.0,
        "operating.profile.omega_H_end": 290.0 * ETA, "simulation.duration": duration})
    result = simulate(scenario)
    x = result.channels["LP_turbine_disc.x"]
    track = ot.track_orders(result.t, x - x.mean(), ot.result_keyphasor(result, "L"), orders=(1.0,),
                            revolutions=4)[1.0]
    linear = unbalance_response(build_model(scenario), track.speed, ETA, stations=["LP_turbine_disc"])
    return track, linear.amplitude("LP")[:, 0], linear.phase_lag_deg("LP")[:, 0]


@pytest.fixture(scope="module")
def slow():
    return _bode(16.0)


def test_slow_run_up_reproduces_the_linear_unbalance_response(slow):
    """Tolerances: the peak amplitude within 2 % (measured +0.06 %) and its speed within 1 %
    (measured +0.35 %, 0.9 rad/s later: the passage delay, which halves with the ramp rate,
    0.5 %, 1.4 rad/s at 5 rad/s^2).  Along the whole sweep, amplitude within 6 % (measured
    -3.7 % / +4.0 % on the flanks of the peak, which the delay shifts) and phase within 5 deg
    (measured -3.3 / +1.4 deg)."""
    track, amplitude, phase = slow
    peak = np.argmax(track.amplitude)
    assert track.amplitude[peak] == pytest.approx(amplitude.max(), rel=0.02)
    assert track.speed[peak] == pytest.approx(track.speed[np.argmax(amplitude)], rel=0.01)
    np.testing.assert_allclose(track.amplitude, amplitude, rtol=0.06)
    assert np.abs((track.phase_lag_deg - phase + 180.0) % 360.0 - 180.0).max() < 5.0
    assert amplitude.max() > 2.5 * max(amplitude[0], amplitude[-1])        # a resonance inside the range (2.7x)


def test_phase_lag_grows_by_more_than_90_degrees_through_the_critical(slow):
    track = slow[0]
    lag = np.degrees(np.unwrap(np.radians(track.phase_lag_deg)))
    assert lag[-1] - lag[0] > 90.0                                          # measured 138 deg


def test_a_faster_ramp_lowers_and_delays_the_peak(slow):
    """20 rad/s^2 against 2.5 rad/s^2: a lower peak (measured 0.966 of the linear peak, against
    1.0006) at a higher speed (measured 272.6 rad/s, against 269.0)."""
    fast = _bode(2.0)[0]
    slow_track = slow[0]
    assert fast.amplitude.max() < 0.99 * slow_track.amplitude.max()
    assert fast.speed[np.argmax(fast.amplitude)] > slow_track.speed[np.argmax(slow_track.amplitude)] + 1.0
