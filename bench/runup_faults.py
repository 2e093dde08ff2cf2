"""Run-ups of each fault preset, read as the dashboard's run-up views read them: the table of
docs/analyst-guide.md section "Reading a run-up of each fault".

    python bench/runup_faults.py [--duration 10] [--cache DIR]     # prints the table (Markdown)

Each preset (healthy `paper`, `loose`, `rub`, `loose_rub`) ramps from omega_L = 150 to 350 rad/s
(omega_H = 180 to 420 rad/s, eta = 1.2 held) over `--duration` seconds, the issue-17 run-up;
`rub` also coasts down over the same range.  The readings use the functions behind the API's
/bode, /full-cascade answers (sim_core.signatures.order_tracking and .runup): the 1X of
LP_turbine_disc.x against the LP keyphasor over 5 revolutions per vector (5 x (1.2 - 1) is whole:
the HP 1X does not leak in), the 1X of HP_turbine_disc.x against the HP keyphasor over 6, the 2X
and 0.5X of LP_turbine_disc.x over 10, the backward share of the LP turbine disc's full cascade,
and the share of samples with a blade in contact.  `--cache` keeps each run's NPZ for a second reading.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import pathlib

import numpy as np

from sim_core.result import SimulationResult
from sim_core.presets import build_scenario
from sim_core.signatures.order_tracking import m_peak_to_um_pk_pk, rad_s_to_rpm, track_orders
from sim_core.signatures.runup import full_cascade, rotor_keyphasor
from sim_core.simulate import simulate

# the first 0.3 s of the record discarded, as for the figures of docs/analyst-guide.md (the scenario
# default is 0.6 s, where a steady run's start transient has decayed; a run-up's record starts with the ramp)
RAMP = {"operating.omega_L": 150.0, "operating.omega_H": 180.0, "operating.profile.kind": "ramp",
        "operating.profile.omega_L_end": 350.0, "operating.profile.omega_H_end": 420.0, "simulation.discard": 0.3}
COAST = {**RAMP, "operating.omega_L": 350.0, "operating.omega_H": 420.0,
         "operating.profile.omega_L_end": 150.0, "operating.profile.omega_H_end": 180.0}
CASES = (("paper", "run-up", RAMP), ("loose", "run-up", RAMP), ("rub", "run-up", RAMP), ("rub", "coast-down", COAST),
         ("loose_rub", "run-up", RAMP))


def record(preset: str, overrides: dict, duration: float, cache: pathlib.Path | None) -> SimulationResult:
    key = hashlib.sha1(json.dumps([preset, overrides, duration], sort_keys=True).encode()).hexdigest()[:12]
    path = cache / f"{preset}-{key}.npz" if cache else None
    if path is not None and path.exists():
        return SimulationResult.from_npz(str(path))
    result = simulate(build_scenario(preset=preset, overrides={**overrides, "simulation.duration": duration}))
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        result.save_npz(str(path))
    return result


def readings(result: SimulationResult) -> dict:
    lp, hp = rotor_keyphasor(result, "L"), rotor_keyphasor(result, "H")
    x = result.channels["LP_turbine_disc.x"]
    one = track_orders(result.t, x, lp.events, (1.0,), revolutions=5)[1.0]
    hp_one = track_orders(result.t, result.channels["HP_turbine_disc.x"], hp.events, (1.0,), revolutions=6)[1.0]
    more = track_orders(result.t, x, lp.events, (2.0, 0.5), revolutions=10)
    k, kh = int(np.argmax(one.amplitude)), int(np.argmax(hp_one.amplitude))
    full = full_cascade(result.t, x, result.channels["LP_turbine_disc.y"], result.sample_rate, lp,
                        16 * 2 * np.pi / 250.0, "hz", 200.0, 60, "hann")
    force = result.channels["rub_L.force"] + result.channels["rub_H.force"]
    touched = np.flatnonzero(force > 0)
    return {
        "lp_peak_um": float(m_peak_to_um_pk_pk(one.amplitude[k])), "lp_peak_rpm": float(rad_s_to_rpm(one.speed[k])),
        "lp_lag_at_peak": float(one.phase_lag_deg[k]),
        "lp_lag_start_end": (float(one.phase_lag_deg[0]), float(one.phase_lag_deg[-1])),
        "lp_start_end_um": (float(m_peak_to_um_pk_pk(one.amplitude[0])), float(m_peak_to_um_pk_pk(one.amplitude[-1]))),
        "hp_peak_um": float(m_peak_to_um_pk_pk(hp_one.amplitude[kh])),
        "hp_peak_lp_rpm": float(rad_s_to_rpm(np.interp(hp_one.time[kh], result.t, result.channels["speed_L"]))),
        "x2_max_um": float(m_peak_to_um_pk_pk(more[2.0].amplitude.max())),
        "x05_max_um": float(m_peak_to_um_pk_pk(more[0.5].amplitude.max())),
        "backward_share_max": float(np.nanmax(full.backward_share)),
        "contact_share": float(touched.size / force.size),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=10.0, help="ramp duration [s]")
    p.add_argument("--cache", type=pathlib.Path, help="folder keeping each run's NPZ")
    args = p.parse_args()
    print("| preset | profile | 1X LP disc peak [um pk-pk] | at [rpm] | lag at peak [deg] | 1X first / last [um pk-pk] "
          "| lag first / last [deg] | 1X HP disc peak [um pk-pk] | at LP [rpm] | 2X max [um pk-pk] "
          "| 0.5X max [um pk-pk] | backward share max [-] | blades in contact [share of samples] |")
    print("|" + "---|" * 13)
    for preset, profile, overrides in CASES:
        r = readings(record(preset, overrides, args.duration, args.cache))
        print(f"| `{preset}` | {profile} | {r['lp_peak_um']:.1f} | {r['lp_peak_rpm']:.0f} | {r['lp_lag_at_peak']:.0f} "
              f"| {r['lp_start_end_um'][0]:.1f} / {r['lp_start_end_um'][1]:.1f} "
              f"| {r['lp_lag_start_end'][0]:.0f} / {r['lp_lag_start_end'][1]:.0f} | {r['hp_peak_um']:.1f} "
              f"| {r['hp_peak_lp_rpm']:.0f} | {r['x2_max_um']:.2f} | {r['x05_max_um']:.2f} "
              f"| {r['backward_share_max']:.3f} | {r['contact_share']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
