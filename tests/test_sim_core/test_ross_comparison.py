"""Cross-check against ROSS 2.3 (``ross-rotordynamics``): one shaft, one disc, two bearings.

Same model in both codes: hollow steel shaft 1.0 m (R = 25 mm, r = 10 mm), 10 Rayleigh beam
elements (ROSS ``ShaftElement(shear_effects=False, rotary_inertia=True, gyroscopic=True)``),
a rigid disc at the mid node whose m, Id, Ip come from :func:`sim_core.elements.rigid_disc`
(ROSS ``DiskElement(n, m, Id, Ip)``), and isotropic linear bearings k = 5e6 N/m, c = 0 at
both ends (ours: ``add_link`` to ground).  We compare the first four damped natural
frequencies at rest and at +/-300 rad/s, and the whirl labels of the split pairs.

Whirl conventions: ROSS calls an orbit forward when y lags x (``kappa > 0``), i.e. x turns
towards y; sim_core calls forward the ``e^{+i w t}`` component of ``x + i y``, also x -> y.
Both label against the fixed frame (not against the sign of the speed), and in both a
positive speed spins x -> y, so at +300 rad/s the upper (stiffened) mode of each pair is
forward and at -300 rad/s the labels swap.

ROSS 2.3 cannot be imported with plotly 7: ``ross/plotly_theme.py`` builds its template
with a ``scattermapbox`` entry that plotly 7 removed (ValueError: Invalid property
'scattermapbox' in plotly.graph_objs.layout.template.Data).  ``_import_ross`` shims this
in this test only: while ``import ross`` runs, ``plotly.graph_objs.layout.Template``
is constructed with ``skip_invalid=True`` (the unknown trace type is dropped from the
theme, nothing else changes); the constructor and plotly's default template/renderer,
which ROSS's ``__init__`` overwrites, are restored right after.  If ROSS still cannot be
imported the tests error (fail), they never skip.
"""

from __future__ import annotations

import importlib
import warnings

import numpy as np
import pytest

from sim_core.elements import rigid_disc
from sim_core.linear import modal_analysis
from sim_core.model import ModelBuilder, RotorModel

E, RHO, POISSON = 210e9, 7850.0, 0.3
SHAFT_LENGTH, N_ELEMENTS = 1.0, 10
R_SHAFT, r_SHAFT = 0.025, 0.010
DISC_GEOMETRY = dict(outer_radius=0.125, inner_radius=0.025, thickness=0.04, density=7850.0)
DISC_NODE = N_ELEMENTS // 2
K_BEARING = 5e6
N_COMPARED = 4
SPEEDS = (0.0, 300.0, -300.0)

# Identical element formulations (consistent Hermite mass + rotary inertia, same gyro
# matrix, same disc and bearing terms) should agree to round-off; measured 1e-12.  1e-6
# is still 5000x tighter than the brief's 0.5 % and far above eigen-solver noise.
FREQ_RTOL = 1e-6
# The forward/backward split itself (0.16 rad/s on 316 rad/s for mode 1) to 0.1 %: this
# checks the gyroscopic matrices, which barely move the frequencies themselves.
SPLIT_RTOL = 1e-3


def _import_ross():
    import plotly.graph_objs.layout as layout
    import plotly.io as pio

    original_init = layout.Template.__init__
    default_template, default_renderer = pio.templates.default, pio.renderers.default

    def tolerant_init(self, *args, **kwargs):
        kwargs.setdefault("skip_invalid", True)
        original_init(self, *args, **kwargs)

    layout.Template.__init__ = tolerant_init
    try:
        with warnings.catch_warnings():
            # ROSS pulls in ccp, which warns that the optional REFPROP library is absent
            warnings.filterwarnings("ignore", message=".*REFPROP", category=UserWarning)
            ross = importlib.import_module("ross")
    finally:
        layout.Template.__init__ = original_init
        pio.templates.default = default_template
        pio.renderers.default = default_renderer
    assert ross.__version__ == "2.3.0", f"comparison written for ROSS 2.3.0, found {ross.__version__}"
    return ross


@pytest.fixture(scope="module")
def rs():
    return _import_ross()


@pytest.fixture(scope="module")
def disc():
    return rigid_disc(**DISC_GEOMETRY)


@pytest.fixture(scope="module")
def ross_rotor(rs, disc):
    steel = rs.Material(name="steel_ross_cmp", rho=RHO, E=E, Poisson=POISSON)
    shaft = [rs.ShaftElement(L=SHAFT_LENGTH / N_ELEMENTS, idl=2 * r_SHAFT, odl=2 * R_SHAFT,
                             material=steel, n=i, shear_effects=False, rotary_inertia=True,
                             gyroscopic=True)
             for i in range(N_ELEMENTS)]
    discs = [rs.DiskElement(n=DISC_NODE, m=disc.mass, Id=disc.diametral, Ip=disc.polar)]
    bearings = [rs.BearingElement(n=n, kxx=K_BEARING, cxx=0.0) for n in (0, N_ELEMENTS)]
    return rs.Rotor(shaft, discs, bearings)


@pytest.fixture(scope="module")
def ross_modes(ross_rotor):
    """speed -> (wd [rad/s], whirl labels) of the first modes.  The whirl of a mode is read
    from ROSS's own orbit (sign of kappa) at the node with the largest orbit: ROSS's
    per-mode label is 'Mixed' whenever one near-zero orbit (a mode-shape node) has a noisy
    kappa, which says nothing about the mode."""
    out = {}
    for speed in SPEEDS:
        modal = ross_rotor.run_modal(speed=speed, num_modes=2 * (N_COMPARED + 4), sparse=False)
        whirls = []
        for k in range(N_COMPARED):
            orbits = modal.shapes[k].orbits
            big = max(orbits, key=lambda o: o.major_axis)
            whirls.append("forward" if big.kappa > 0 else "backward")
        out[speed] = (np.asarray(modal.wd[:N_COMPARED]), whirls)
    return out


@pytest.fixture(scope="module")
def our_structure(disc):
    b = ModelBuilder()
    nodes = b.add_shaft("LP", np.linspace(0.0, SHAFT_LENGTH, N_ELEMENTS + 1), R_SHAFT, r_SHAFT, E, RHO)
    b.add_disc("disc", nodes[DISC_NODE], **DISC_GEOMETRY)
    for n in (0, N_ELEMENTS):
        b.add_link(nodes[n], None, K_BEARING, 0.0)
    s = b.build()
    assert s.M[nodes[DISC_NODE].x, nodes[DISC_NODE].x] > disc.mass   # disc really added
    return s


def our_modes(structure, speed):
    result = modal_analysis(RotorModel(structure=structure, speeds={"LP": speed}), n_modes=N_COMPARED)
    return (np.array([m.frequency_rad_s for m in result.modes]), [m.whirl for m in result.modes])


def test_ross_import_shim_leaves_plotly_usable(rs):
    import plotly.graph_objects as go
    import plotly.io as pio

    assert "ross" in pio.templates
    assert pio.templates.default != "ross"          # ROSS's global default was restored
    with pytest.raises(ValueError):                 # plotly validation is back on
        go.layout.Template(data={"no_such_trace": [{}]})


@pytest.mark.parametrize("speed", SPEEDS)
def test_damped_frequencies_match_ross(speed, our_structure, ross_modes):
    wd_ross, _ = ross_modes[speed]
    wd_ours, _ = our_modes(our_structure, speed)
    assert wd_ross.shape == (N_COMPARED,)
    np.testing.assert_allclose(wd_ours, wd_ross, rtol=FREQ_RTOL)


@pytest.mark.parametrize("speed", [300.0, -300.0])
def test_gyroscopic_split_matches_ross(speed, our_structure, ross_modes):
    wd_ross, _ = ross_modes[speed]
    wd_ours, _ = our_modes(our_structure, speed)
    split_ross = wd_ross[1::2] - wd_ross[0::2]
    split_ours = wd_ours[1::2] - wd_ours[0::2]
    assert np.all(split_ross > 0.1)                 # the pairs really split at this speed
    np.testing.assert_allclose(split_ours, split_ross, rtol=SPLIT_RTOL)
    wd_rest, _ = ross_modes[0.0]
    assert np.all(wd_ours[0::2] < wd_rest[0::2])    # backward branch falls
    assert np.all(wd_ours[1::2] > wd_rest[1::2])    # forward branch rises


@pytest.mark.parametrize(("speed", "upper_label"), [(300.0, "forward"), (-300.0, "backward")])
def test_whirl_labels_match_ross(speed, upper_label, our_structure, ross_modes):
    _, whirl_ross = ross_modes[speed]
    _, whirl_ours = our_modes(our_structure, speed)
    assert whirl_ours == whirl_ross
    lower_label = {"forward": "backward", "backward": "forward"}[upper_label]
    assert whirl_ours == [lower_label, upper_label] * (N_COMPARED // 2)
