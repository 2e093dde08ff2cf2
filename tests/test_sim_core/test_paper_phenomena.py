"""The paper's phenomena that the physics makes robust, checked on the presets.

The response without preload is chaotic (docs/model.md section 16.5), so every check here is a
statistic of a steady window (line amplitudes by least squares at an exact frequency,
envelope periods, contact fractions, mean forces), never a point-by-point comparison.
Thresholds are stated with their reasons; docs/validation.md reports the values.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from signal_helpers import envelope_period
from signal_helpers import line_amplitude_lsq as line_amplitude

from sim_core.presets import build_scenario
from sim_core.simulate import simulate

pytestmark = pytest.mark.slow     # each test runs presets for 1.8 s of simulated time


@functools.lru_cache(maxsize=None)
def run(preset: str, **overrides):
    # bench/paper_claims.py's steady window, 1.2 s after the default discard
    settings = {"simulation.duration": 1.8, "simulation.discard": 0.6}
    settings.update(overrides)
    return simulate(build_scenario(preset, overrides=settings))



@pytest.mark.parametrize("omega_L, omega_H, beat_omega", [
    (200.0, 240.0, 40.0),      # co-rotation, eta = 1.2: 2 pi / |omega_H - omega_L|
    # counter-rotation: a channel in a fixed direction sees cos(-216 t) = cos(216 t), so its
    # envelope beats at ||omega_H| - |omega_L||; the whirl orbit beats at |omega_H - omega_L|
    (180.0, -216.0, 36.0),
])
def test_beat_period(omega_L, omega_H, beat_omega):
    r = run("paper", **{"operating.omega_L": omega_L, "operating.omega_H": omega_H})
    period = envelope_period(r.channels["LP_turbine_disc.x"], r.sample_rate)
    # 3 %: the bound; the window holds ~7 beats, the padded grid resolves 0.3 %
    assert period == pytest.approx(2 * np.pi / beat_omega, rel=0.03)


#: light partial rub of the LP blades alone (the paper's rig has its rub device at the LP disc,
#: Fig. 10c): at 184/276 rad/s the healthy LP orbit peaks near 18 um, so a 16 um gap is touched
#: only at the beat maxima.  The 0.02 mm gap of Table 1 is never touched at this speed here.
RUB_184 = {"operating.omega_L": 184.0, "operating.omega_H": 276.0,
           "faults.rub.gap_L": 1.6e-5, "faults.rub.gap_H": 1e-3}
HEALTHY_184 = {"operating.omega_L": 184.0, "operating.omega_H": 276.0}


def test_light_partial_rub_at_184_276():
    """The LP blades touch only with the 16 um gap, and a light rub leaves the excitation
    lines within 10 %.

    The paper's rub lines (omega_L + omega_H, omega_H - omega_L, 2 omega_H, Fig. 15) are not
    asserted: over three initial states (offsets 0, +-0.1 um) their ratio rub / healthy
    scatters between 0.4 and 1.6 on the disc, casings and pedestal, with no consistent rise
    (docs/validation.md), so this model does not reproduce them beyond the chaotic scatter.
    """
    rub = run("rub", **RUB_184)
    healthy = run("paper", **HEALTHY_184)
    assert np.mean(rub.channels["rub_L.contacts"] > 0) > 0.0
    assert np.mean(healthy.channels["rub_L.contacts"] > 0) == 0.0
    x_rub, x_ok = rub.channels["LP_turbine_disc.x"], healthy.channels["LP_turbine_disc.x"]
    for omega in (184.0, 276.0):
        assert line_amplitude(x_rub, rub.t, omega) == pytest.approx(
            line_amplitude(x_ok, healthy.t, omega), rel=0.10)


def test_smaller_gap_harder_rub_smaller_orbit():
    """Figs. 24-25 at 200/240 rad/s, LP blades only: the LP rubs full annular at every gap,
    and a smaller gap gives a larger mean (and RMS) impact force and a smaller LP orbit.

    The peak force is not asserted: in full annular rub it is set by the beat maxima and
    scatters by ~20 % between runs (docs/model.md section 16.5), more than its change with the gap.
    """
    forces, orbits = [], []
    for gap in (2e-5, 1.2e-5, 8e-6):
        r = run("rub", **{"faults.rub.gap_L": gap, "faults.rub.gap_H": 1e-3})
        assert np.mean(r.channels["rub_L.contacts"] > 0) > 0.9
        forces.append(float(np.sqrt(np.mean(r.channels["rub_L.force"] ** 2))))
        orbits.append(float(np.max(np.hypot(r.channels["LP_turbine_disc.x"],
                                            r.channels["LP_turbine_disc.y"]))))
    assert forces[0] < forces[1] < forces[2]
    assert orbits[0] > orbits[1] > orbits[2]


def test_looseness_offset_and_2x_at_eta_1():
    loose = run("loose", **{"operating.eta": 1.0})
    healthy = run("paper", **{"operating.eta": 1.0})
    delta_1 = 5e-5
    x_loose = loose.channels["bearing3_pedestal.x"] - loose.channels["inner_casing.x"]
    x_ok = healthy.channels["bearing3_pedestal.x"] - healthy.channels["inner_casing.x"]
    # the loose pedestal sits inside its dead zone [0, delta_1], clearly off zero
    assert 0.1 * delta_1 < x_loose.mean() < delta_1
    assert abs(x_ok.mean()) < 1e-8
    w = 200.0
    ped_loose, ped_ok = loose.channels["bearing3_pedestal.x"], healthy.channels["bearing3_pedestal.x"]
    # 10x: measured ~100x; the healthy pedestal is held by k_p2 = 250 MN/m and barely moves
    assert line_amplitude(ped_loose, loose.t, 2 * w) > 10 * line_amplitude(ped_ok, healthy.t, 2 * w)
    # the loosened support amplifies the vertical pedestal and inner-casing vibration
    assert np.ptp(ped_loose) > 10 * np.ptp(ped_ok)
    assert np.ptp(loose.channels["inner_casing.x"]) > 1.5 * np.ptp(healthy.channels["inner_casing.x"])
