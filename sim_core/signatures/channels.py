"""The channels the signatures read: stations, rotors and the channels of each indicator."""

from __future__ import annotations

from ..stations import OUTPUT_STATIONS

STATIONS = OUTPUT_STATIONS
ROTORS = ("L", "H")
#: structure key of each rotor in the scenario
ROTOR_STRUCTURE = {"L": "LP", "H": "HP"}

# fingerprint content
DISPLACEMENT_CHANNELS = tuple(f"{s}.{d}" for s in STATIONS for d in ("x", "y"))
SPECTRAL_CHANNELS = ("LP_turbine_disc.x", "HP_turbine_disc.x", "bearing1_pedestal.x",
                     "bearing3_pedestal.x", "bearing4_pedestal.x", "inner_casing.x", "outer_casing.x")
#: (m, n) of the lines whose amplitudes the fingerprint reports per spectral channel
FINGERPRINT_LINES = ((1, 0), (0, 1), (2, 0), (0, 2), (1, 1), (-1, 1))
#: (m, n) of the lines whose phase lags the fingerprint reports per spectral channel (1X, 2X of each rotor)
PHASE_LINES = ((1, 0), (0, 1), (2, 0), (0, 2))
LOOSENESS_CHANNELS = ("bearing1_pedestal.x", "bearing3_pedestal.x", "bearing4_pedestal.x",
                      "inner_casing.x", "outer_casing.x")
RATIO_CHANNELS = ("bearing3_pedestal.x", "inner_casing.x")
BEAT_CHANNEL = "LP_turbine_disc.x"
ORBIT_DISCS = (("LP_turbine_disc", "1X_L"), ("HP_turbine_disc", "1X_H"))
