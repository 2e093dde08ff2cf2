"""sim_core.unbalance: against ROSS 2.3's ``run_unbalance_response`` and, on the ``paper``
layout, against the Campbell diagram's forward critical speed."""

from __future__ import annotations

import numpy as np
import pytest
from test_ross_comparison import (DISC_GEOMETRY, DISC_NODE, E, K_BEARING, N_ELEMENTS, POISSON, RHO,
                                  SHAFT_LENGTH, R_SHAFT, _import_ross, r_SHAFT)

from sim_core import order_tracking as ot
from sim_core.elements import rigid_disc
from sim_core.linear import campbell
from sim_core.model import Imbalance, ModelBuilder, RotorModel, build_model
from sim_core.presets import build_scenario
from sim_core.unbalance import probe_stations, unbalance_response

# ---------------------------------------------------------------- ROSS comparison rotor
#: bearing damping added to the ROSS comparison rotor so that the response is finite at the
#: criticals [N s/m]
C_BEARING = 800.0
UNBALANCE = 1e-4                        # m e [kg m]
UNBALANCE_PHASE = 0.7                   # [rad]
PROBE_NODES = (2, DISC_NODE, 8)
SPEEDS = np.linspace(50.0, 1500.0, 59)  # [rad/s], through the first two criticals (316, ~1200)
# Same elements, same bearing law, same force and the same complex solve as in ROSS: they
# agree to round-off (measured 1e-11 in amplitude, 1e-9 deg in phase); 1e-6 is far above solver noise and far below any
# modelling difference.  Phase to 1e-4 deg, for the same reason.
AMPLITUDE_RTOL, PHASE_DEG = 1e-6, 1e-4


@pytest.fixture(scope="module")
def ross_response():
    rs = _import_ross()
    disc = rigid_disc(**DISC_GEOMETRY)
    steel = rs.Material(name="steel_ross_unbalance", rho=RHO, E=E, Poisson=POISSON)
    shaft = [rs.ShaftElement(L=SHAFT_LENGTH / N_ELEMENTS, idl=2 * r_SHAFT, odl=2 * R_SHAFT, material=steel,
                             n=i, shear_effects=False, rotary_inertia=True, gyroscopic=True)
             for i in range(N_ELEMENTS)]
    rotor = rs.Rotor(shaft, [rs.DiskElement(n=DISC_NODE, m=disc.mass, Id=disc.diametral, Ip=disc.polar)],
                     [rs.BearingElement(n=n, kxx=K_BEARING, cxx=C_BEARING) for n in (0, N_ELEMENTS)])
    response = rotor.run_unbalance_response(node=DISC_NODE, unbalance_magnitude=UNBALANCE,
                                            unbalance_phase=UNBALANCE_PHASE, frequency=SPEEDS)
    # ROSS's own probe reading: angle 0 is x, pi/2 is y; amplitude [m] and phase [rad]
    probes = [rs.Probe(n, angle) for n in PROBE_NODES for angle in (0.0, np.pi / 2)]
    magnitude = response.data_magnitude(probe=probes, amplitude_units="m")
    phase = response.data_phase(probe=probes, phase_units="rad")
    columns = [c for c in magnitude.columns if c != "frequency"]
    assert len(columns) == len(probes)
    return magnitude[columns].to_numpy(), phase[columns].to_numpy()


@pytest.fixture(scope="module")
def our_response():
    b = ModelBuilder()
    nodes = b.add_shaft("LP", np.linspace(0.0, SHAFT_LENGTH, N_ELEMENTS + 1), R_SHAFT, r_SHAFT, E, RHO)
    disc = b.add_disc("disc", nodes[DISC_NODE], **DISC_GEOMETRY)
    for n in (0, N_ELEMENTS):
        b.add_link(nodes[n], None, K_BEARING, C_BEARING)
    model = RotorModel(structure=b.build(), imbalances=[Imbalance(disc, "LP", UNBALANCE, UNBALANCE_PHASE)])
    return unbalance_response(model, SPEEDS, eta=0.0, stations=[f"LP_node{n}" for n in PROBE_NODES])


def test_amplitude_matches_ross(ross_response, our_response):
    ross_amplitude, _ = ross_response
    assert our_response.channels[2:4] == [f"LP_node{DISC_NODE}.x", f"LP_node{DISC_NODE}.y"]
    ours = our_response.amplitude("LP")
    assert ours.max() > 20 * ours[0].max()           # the sweep passes a critical
    np.testing.assert_allclose(ours, ross_amplitude, rtol=AMPLITUDE_RTOL)


def test_phase_matches_ross(ross_response, our_response):
    """ROSS's probe phase is ``2 pi - mod(arg X, 2 pi)`` [rad] for x = Re(X e^{i w t}): the
    same lag as ours (``-arg X`` wrapped to 0-360 deg), in radians and in (0, 2 pi]; so
    ours = degrees(ROSS) mod 360."""
    _, ross_phase = ross_response
    expected = np.mod(np.degrees(ross_phase), 360.0)
    error = (our_response.phase_lag_deg("LP") - expected + 180.0) % 360.0 - 180.0
    assert np.abs(error).max() < PHASE_DEG


def test_isotropic_rotor_y_lags_x_by_a_quarter_turn(our_response):
    """Forward circular whirl of an isotropic rotor: the y probe (90 deg along the rotation
    from x) sees each peak a quarter turn later."""
    lag = our_response.phase_lag_deg("LP")
    np.testing.assert_allclose(np.mod(lag[:, 1::2] - lag[:, 0::2], 360.0), 90.0, atol=1e-6)


# ---------------------------------------------------------------- paper layout
ETA = 1.2


@pytest.fixture(scope="module")
def paper_model():
    return build_model(build_scenario(preset="paper"))


@pytest.fixture(scope="module")
def forward_critical(paper_model):
    """The lowest forward critical of the LP 1X line (Campbell, 10 rad/s grid to 400 rad/s)."""
    c = campbell(paper_model, eta=ETA, max_speed=400.0, n_speeds=41, n_modes=4)
    forward = [k for k in c.critical_speeds if k.excitation == "1X_L" and k.whirl == "forward"]
    return forward[0].omega_L


def test_paper_peak_sits_at_the_forward_critical(paper_model, forward_critical):
    """The LP imbalance response at the LP turbine disc peaks at the Campbell diagram's
    first forward 1X_L critical.  Tolerance 1 %: the Campbell crossing is a linear
    interpolation on a 10 rad/s grid, the Bode grid is 0.5 rad/s, and the damped peak of
    that mode (2.2 % damping, modal analysis at the operating point) sits within 0.1 % of
    its natural frequency."""
    speeds = np.arange(150.0, 400.0, 0.5)
    response = unbalance_response(paper_model, speeds, ETA, stations=["LP_turbine_disc"])
    amplitude = response.amplitude("LP")[:, 0]
    peak = speeds[np.argmax(amplitude)]
    assert peak == pytest.approx(forward_critical, rel=0.01)
    assert amplitude.max() > 3 * max(amplitude[0], amplitude[-1])     # a real resonance peak
    # the phase lag grows by more than 90 deg through the critical (+-15 % in speed)
    lag = np.degrees(np.unwrap(np.radians(response.phase_lag_deg("LP")[:, 0])))
    below, above = np.searchsorted(speeds, [0.85 * peak, 1.15 * peak])
    assert lag[above] - lag[below] > 90.0


def test_paper_phase_agrees_with_order_tracking_of_the_linear_response(paper_model):
    """The Bode phase is what order tracking reads from the time signal it describes:
    x(t) = Re(X e^{i w t}) for the LP and HP responses at 300 rad/s (HP counter-rotating
    at -1.5 x, so both senses of rotation are read), each tracked against its own
    keyphasor; to 1e-4 deg (the tracker is exact on pure sinusoids, test_order_tracking)."""
    eta = -1.5
    response = unbalance_response(paper_model, np.array([300.0]), eta, stations=["HP_turbine_disc"])
    t = np.arange(0.0, 0.5, 1e-4)
    for rotor in ("LP", "HP"):
        w = response.speed(rotor)[0]
        X = response.response[rotor][0, 0]                # HP_turbine_disc.x
        x = np.real(X * np.exp(1j * w * t))
        track = ot.track_orders(t, x, ot.keyphasor_from_speed(t, w), orders=(1.0,))[1.0]
        error = (track.phase_lag_deg - response.phase_lag_deg(rotor)[0, 0] + 180.0) % 360.0 - 180.0
        assert np.abs(error).max() < 1e-4
        np.testing.assert_allclose(track.amplitude, abs(X), rtol=1e-6)


def test_probe_stations_of_the_paper_system_are_the_result_stations(paper_model):
    assert sorted(probe_stations(paper_model)) == sorted([
        "LP_compressor_disc", "LP_turbine_disc", "HP_compressor_disc", "HP_turbine_disc",
        "bearing1_ring", "bearing3_ring", "bearing4_ring", "bearing1_pedestal",
        "bearing3_pedestal", "bearing4_pedestal", "inner_casing", "outer_casing"])


def test_unknown_station_is_refused(paper_model):
    with pytest.raises(ValueError, match="stations: unknown station"):
        unbalance_response(paper_model, np.array([100.0]), ETA, stations=["no_such_disc"])
