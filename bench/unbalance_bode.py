"""Bode and polar plots of the `paper` layout's linear unbalance response, and the table
of docs/analyst-guide.md section "Bode and polar of the linear unbalance response".

    python bench/unbalance_bode.py                 # writes docs/images/unbalance_*.png, prints the table

Speeds 10..600 rad/s LP along omega_H = 1.2 omega_L (the preset's operating ratio), both
imbalances of the preset (e = 10 um on each turbine disc, phase 0).
"""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sim_core.linear import campbell  # noqa: E402
from sim_core.model import build_model  # noqa: E402
from sim_core.order_tracking import m_peak_to_um_pk_pk, rad_s_to_rpm  # noqa: E402
from sim_core.presets import build_scenario  # noqa: E402
from sim_core.unbalance import speed_ratio, unbalance_response  # noqa: E402

IMAGES = pathlib.Path(__file__).resolve().parent.parent / "docs" / "images"
#: (channel, exciting rotor) pairs shown
SHOWN = (("LP_turbine_disc.x", "LP"), ("HP_turbine_disc.x", "HP"), ("bearing3_pedestal.x", "HP"))
POLAR_MARKS_RPM = (2000, 2400, 2500, 2600, 2700, 3000, 4000)


def main() -> None:
    model = build_model(build_scenario(preset="paper"))
    eta = speed_ratio(model)
    speeds = np.linspace(10.0, 600.0, 1181)
    response = unbalance_response(model, speeds, eta)
    crit = [c for c in campbell(model, eta=eta, max_speed=600.0, n_speeds=61, n_modes=6).critical_speeds
            if c.whirl == "forward"]

    fig, (amp_ax, phase_ax) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for channel, rotor in SHOWN:
        j = response.channels.index(channel)
        lag = np.degrees(np.unwrap(np.radians(response.phase_lag_deg(rotor)[:, j])))
        label = f"{channel}, 1X of the {rotor} imbalance"
        amp_ax.semilogy(rad_s_to_rpm(speeds), m_peak_to_um_pk_pk(response.amplitude(rotor)[:, j]), label=label)
        phase_ax.plot(rad_s_to_rpm(speeds), lag, label=label)
    for c in crit:
        for ax in (amp_ax, phase_ax):
            ax.axvline(rad_s_to_rpm(c.omega_L), color="grey", lw=0.8, ls="--")
        amp_ax.text(rad_s_to_rpm(c.omega_L), amp_ax.get_ylim()[1], f" {c.excitation}\n {c.frequency_hz:.1f} Hz",
                    va="top", fontsize=7, color="grey")
    top = amp_ax.secondary_xaxis("top", functions=(lambda rpm: rpm * 2 * np.pi / 60, rad_s_to_rpm))
    top.set_xlabel("omega_L [rad/s]", fontsize=8)
    amp_ax.set_ylabel("amplitude [um pk-pk]")
    phase_ax.set_ylabel("phase lag [deg] (unwrapped)")
    phase_ax.set_xlabel("LP speed omega_L [rpm]  (omega_H = 1.2 omega_L)")
    amp_ax.legend(fontsize=7, loc="lower right")
    amp_ax.grid(True, which="both", alpha=0.3)
    phase_ax.grid(True, alpha=0.3)
    fig.suptitle("paper layout: linear unbalance response (Bode); dashed: forward criticals (Campbell)", fontsize=9,
                 y=0.995)
    fig.tight_layout()
    fig.savefig(IMAGES / "unbalance_bode.png", dpi=110)

    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")       # the probe at the top
    ax.set_theta_direction(-1)            # lag grows against the rotation (x -> y counter-clockwise)
    ax.set_rlabel_position(250)
    channel, rotor = SHOWN[0]
    j = response.channels.index(channel)
    window = (speeds >= 100.0) & (speeds <= 450.0)
    amp = m_peak_to_um_pk_pk(response.amplitude(rotor)[window, j])
    lag = np.radians(response.phase_lag_deg(rotor)[window, j])
    ax.plot(lag, amp, color="C0")
    rpm = rad_s_to_rpm(speeds[window])
    for mark in POLAR_MARKS_RPM:
        k = int(np.argmin(np.abs(rpm - mark)))
        ax.plot(lag[k], amp[k], "o", color="C0", ms=3)
        ax.annotate(f"{mark}", (lag[k], amp[k]), fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_title(f"{channel}, 1X of the {rotor} imbalance, 955..4300 rpm (dots: rpm)\n"
                 "radius um pk-pk, angle = phase lag [deg], clockwise", fontsize=8)
    fig.tight_layout()
    fig.savefig(IMAGES / "unbalance_polar.png", dpi=110)

    print("| channel | exciting rotor | peak [um pk-pk] | at omega_L [rad/s] | [rpm] | exciting speed [rad/s] | "
          "phase lag at 0.8 / 1.0 / 1.2 x peak speed [deg] |")
    print("|---|---|---|---|---|---|---|")
    for channel, rotor in SHOWN:
        j = response.channels.index(channel)
        a = response.amplitude(rotor)[:, j]
        k = int(np.argmax(a))
        lags = [response.phase_lag_deg(rotor)[int(np.argmin(np.abs(speeds - f * speeds[k]))), j] for f in (0.8, 1.0, 1.2)]
        print(f"| `{channel}` | {rotor} | {m_peak_to_um_pk_pk(a[k]):.1f} | {speeds[k]:.1f} | "
              f"{rad_s_to_rpm(speeds[k]):.0f} | {response.speed(rotor)[k]:.1f} | "
              f"{' / '.join(f'{x:.0f}' for x in lags)} |")
    print("\nforward criticals (Campbell):")
    for c in crit:
        print(f"  {c.excitation}: omega_L = {c.omega_L:.1f} rad/s ({rad_s_to_rpm(c.omega_L):.0f} rpm), "
              f"omega_H = {c.omega_H:.1f} rad/s, {c.frequency_hz:.2f} Hz, mode {c.mode_index}")


if __name__ == "__main__":
    main()
