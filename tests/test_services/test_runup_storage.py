"""A decimated storage policy keeps the keyphasor pulses: each event still marks the first kept
sample at or after it (a filter would smear the one-sample pulse away)."""

from __future__ import annotations

import numpy as np

from services.results import kept_arrays
from signal_helpers import ResonanceRunup
from sim_core.presets import preset_dict
from sim_core.result import SimulationResult
from sim_core.signatures.runup import rotor_keyphasor


def test_decimated_pulses_mark_the_first_kept_sample_after_each_event():
    ramp = ResonanceRunup(duration=2.0, sample_rate=10_000.0)
    result = SimulationResult(t=ramp.t, channels={"keyphasor_L": ramp.pulse, "speed_L": ramp.speed},
                              scenario=preset_dict("paper"))
    rate, kept = kept_arrays(result, {"policy": "decimated", "sample_rate": 2000.0})
    assert rate == 2000.0
    events = ramp.t[ramp.pulse > 0]
    marked = kept["t"][kept["keyphasor_L"] > 0.5]
    first_after = kept["t"][np.searchsorted(kept["t"], events)[events <= kept["t"][-1]]]
    np.testing.assert_array_equal(marked, first_after)
    # from the decimated speed and pulses, the events are found again within one original sample
    decimated = SimulationResult(t=kept["t"], channels=kept, scenario=result.scenario)
    # (matched by time: an event within a sample of the record's start may be seen in one record
    # and not the other, as their angle integrations start at slightly different phases)
    found = rotor_keyphasor(decimated, "L").events
    true = rotor_keyphasor(result, "L").events
    nearest = found[np.abs(found[:, None] - true[None, :]).argmin(axis=0)]
    assert np.abs(nearest - true).max() < 1.0 / 10_000.0
    assert abs(found.size - true.size) <= 1 and min(found[0], true[0]) < 1.0 / 2000.0 or found.size == true.size
