"""Run-up against coast-down of the `rub` preset over the same speed range: is there hysteresis?

    python bench/runup_hysteresis.py [--ramp 10 20] [--cache DIR] [--step S]   # table + docs/images/runup_rub_hysteresis.png

Each pair ramps omega_L between 150 and 350 rad/s (omega_H between 180 and 420 rad/s, eta = 1.2
held), up and down, over ``--ramp`` seconds, after a 1 s dwell at the starting speed that is
discarded (so neither direction starts inside its start transient: the two records differ only
by the direction of the ramp).  Read at the same LP speeds (bins of 10 rad/s): the 1X of
LP_turbine_disc.x against the LP keyphasor (5 revolutions per vector: the HP 1X at 1.2 orders
does not leak in), the 1X of HP_turbine_disc.x against the HP keyphasor (6 revolutions), and the
RMS normal rub force of each rotor and the share of samples with a blade in contact.  Two ramp
rates tell a lag behind a slow change (shrinks as the ramp slows) from two attractors (does not).
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

from runup_faults import record
from sim_core.result import SimulationResult
from sim_core.signatures.order_tracking import m_peak_to_um_pk_pk, rad_s_to_rpm, track_orders
from sim_core.signatures.runup import rotor_keyphasor

IMAGE = pathlib.Path(__file__).resolve().parents[1] / "docs" / "images" / "runup_rub_hysteresis.png"
LOW, HIGH = (150.0, 180.0), (350.0, 420.0)     # (omega_L, omega_H) [rad/s]
DWELL = 1.0                                     # [s], discarded
BINS = np.arange(160.0, 341.0, 10.0)            # LP speed bin centres [rad/s]


def profile(start, end, ramp: float) -> dict:
    """A dwell at ``start`` then a linear ramp to ``end`` (a table profile), the dwell discarded."""
    return {"operating.omega_L": start[0], "operating.omega_H": start[1], "operating.profile.kind": "table",
            "operating.profile.t": [0.0, DWELL, DWELL + ramp],
            "operating.profile.omega_L": [start[0], start[0], end[0]],
            "operating.profile.omega_H": [start[1], start[1], end[1]],
            "simulation.discard": DWELL}


def binned(speed: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Mean of ``values`` in each LP speed bin of :data:`BINS` (NaN where empty)."""
    idx = np.rint((speed - BINS[0]) / 10.0).astype(int)
    out = np.full(BINS.size, np.nan, dtype=np.result_type(values, float))
    for k in range(BINS.size):
        inside = idx == k
        if inside.any():
            out[k] = values[inside].mean()
    return out


def readings(result: SimulationResult) -> dict[str, np.ndarray]:
    lp, hp = rotor_keyphasor(result, "L"), rotor_keyphasor(result, "H")
    lp_1x = track_orders(result.t, result.channels["LP_turbine_disc.x"], lp.events, (1.0,), revolutions=5)[1.0]
    hp_1x = track_orders(result.t, result.channels["HP_turbine_disc.x"], hp.events, (1.0,), revolutions=6)[1.0]
    speed_L = result.channels["speed_L"]
    hp_speed_L = np.interp(hp_1x.time, result.t, speed_L)      # HP vectors placed at the LP speed
    out = {"lp_um": binned(lp_1x.speed, m_peak_to_um_pk_pk(lp_1x.amplitude)),
           # phase lags averaged as unit vectors (a lag near 0/360 would average to 180)
           "lp_lag": np.degrees(np.angle(binned(lp_1x.speed, np.exp(1j * np.radians(lp_1x.phase_lag_deg))))) % 360,
           "hp_um": binned(hp_speed_L, m_peak_to_um_pk_pk(hp_1x.amplitude))}
    for rotor in ("L", "H"):
        force = result.channels[f"rub_{rotor}.force"]
        out[f"rms_{rotor}"] = np.sqrt(binned(speed_L, force ** 2))
        out[f"contact_{rotor}"] = binned(speed_L, (result.channels[f"rub_{rotor}.contacts"] > 0).astype(float))
    return out


def lag_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs((a - b + 180.0) % 360.0 - 180.0)


def plot(pairs: dict[float, tuple[dict, dict]]) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rpm = rad_s_to_rpm(BINS)
    fig, axes = plt.subplots(4, 1, figsize=(8, 10.5), sharex=True)
    for (ramp, (up, down)), colour in zip(sorted(pairs.items()), ("tab:blue", "tab:green")):
        for reading, style, word in ((up, "-o", "run-up"), (down, "--s", "coast-down")):
            label = f"{word}, {ramp:g} s ramp"
            axes[0].plot(rpm, reading["lp_um"], style, color=colour, ms=3, label=label)
            # signed (-180, 180]: the rub's lag sits near 0, where 0-360 would jump across the plot
            axes[1].plot(rpm, (reading["lp_lag"] + 180.0) % 360.0 - 180.0, style, color=colour, ms=3, label=label)
            axes[2].plot(rpm, reading["hp_um"], style, color=colour, ms=3, label=label)
            axes[3].plot(rpm, reading["rms_H"], style, color=colour, ms=3, label=f"HP, {label}")
            axes[3].plot(rpm, reading["rms_L"], style, color=colour, ms=3, alpha=0.45, label=f"LP, {label}")
    axes[0].set_ylabel("LP disc 1X [µm pk-pk]")
    axes[1].set_ylabel("LP disc 1X phase lag [deg]")
    axes[1].set_ylim(-60, 60)
    axes[2].set_ylabel("HP disc 1X [µm pk-pk]")
    axes[3].set_ylabel("RMS normal rub force [N]")
    axes[3].set_xlabel("LP speed [rpm] (HP = 1.2 x LP)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2)
    axes[3].legend(fontsize=6, ncol=2)
    fig.suptitle("rub preset: run-up against coast-down, 150-350 rad/s LP")
    fig.tight_layout()
    fig.savefig(IMAGE, dpi=100)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ramp", type=float, nargs="+", default=[10.0, 20.0], help="ramp durations [s]")
    p.add_argument("--cache", type=pathlib.Path, help="folder keeping each run's NPZ")
    p.add_argument("--step", type=float, help="simulation.step [s] (default: the scenario's; half of it checks "
                   "the step)")
    args = p.parse_args()
    step = {} if args.step is None else {"simulation.step": args.step}
    pairs = {}
    print("| ramp [s] | LP 1X up-down max [um pk-pk] | LP lag max diff [deg] | HP 1X up-down max [um pk-pk] "
          "| HP RMS rub up / down mean [N] | HP RMS rub max diff [N] | LP RMS rub up / down mean [N] "
          "| HP contact share up / down |")
    print("|" + "---|" * 8)
    for ramp in args.ramp:
        up = readings(record("rub", {**profile(LOW, HIGH, ramp), **step}, DWELL + ramp, args.cache))
        down = readings(record("rub", {**profile(HIGH, LOW, ramp), **step}, DWELL + ramp, args.cache))
        pairs[ramp] = (up, down)
        print(f"| {ramp:g} | {np.nanmax(np.abs(up['lp_um'] - down['lp_um'])):.2f} "
              f"| {np.nanmax(lag_difference(up['lp_lag'], down['lp_lag'])):.0f} "
              f"| {np.nanmax(np.abs(up['hp_um'] - down['hp_um'])):.2f} "
              f"| {np.nanmean(up['rms_H']):.2f} / {np.nanmean(down['rms_H']):.2f} "
              f"| {np.nanmax(np.abs(up['rms_H'] - down['rms_H'])):.2f} "
              f"| {np.nanmean(up['rms_L']):.2f} / {np.nanmean(down['rms_L']):.2f} "
              f"| {np.nanmean(up['contact_H']):.3f} / {np.nanmean(down['contact_H']):.3f} |", flush=True)
    print("\nper speed bin (LP rad/s / rpm): LP 1X up, down [um pk-pk]; HP 1X up, down; HP RMS rub up, down [N]")
    for ramp, (up, down) in sorted(pairs.items()):
        print(f"ramp {ramp:g} s")
        for k, w in enumerate(BINS):
            print(f"  {w:5.0f} / {rad_s_to_rpm(w):5.0f}: {up['lp_um'][k]:6.2f} {down['lp_um'][k]:6.2f} | "
                  f"{up['hp_um'][k]:6.1f} {down['hp_um'][k]:6.1f} | {up['rms_H'][k]:6.2f} {down['rms_H'][k]:6.2f}")
    plot(pairs)
    print(f"\nplot: {IMAGE}")


if __name__ == "__main__":
    main()
