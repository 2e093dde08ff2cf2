"""Names of the stations a result reports, derived from the model (docs/model.md, "Layout").

A result holds ``{station}.x`` and ``{station}.y`` [m] for each of :data:`OUTPUT_STATIONS`,
in this order; the API serves the list with each station's kind.
"""

from __future__ import annotations

from .model import DISC_STATIONS, SUPPORT_BEARINGS

CASINGS = ("inner_casing", "outer_casing")
#: kind of each output station, in channel order
STATION_KINDS: dict[str, str] = {
    **{name: "disc" for name in DISC_STATIONS},
    **{f"{b}_ring": "bearing_ring" for b in SUPPORT_BEARINGS},
    **{f"{b}_pedestal": "pedestal" for b in SUPPORT_BEARINGS},
    **{name: "casing" for name in CASINGS},
}
#: output stations, in channel order
OUTPUT_STATIONS = tuple(STATION_KINDS)

#: channels of the prescribed speeds every result carries (docs/model.md section 17): the rotor
#: speeds [rad/s] and once-per-turn keyphasor pulses [-] (1.0 on the first sample at or after
#: each event), per rotor L, H
SPEED_CHANNELS = ("speed_L", "speed_H")
KEYPHASOR_CHANNELS = ("keyphasor_L", "keyphasor_H")
PROFILE_CHANNELS = SPEED_CHANNELS + KEYPHASOR_CHANNELS
