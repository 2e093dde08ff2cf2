"""Run each claim of the paper (docs/model.md section 16.7) on the presets; write docs/validation.md tables.

    python bench/paper_claims.py            # all claims, ~3 minutes on one core
    python bench/paper_claims.py --quick    # coarser speed sweeps

Every number in docs/validation.md's generated section comes from this script.  Single runs
are chaotic (docs/model.md section 16.5): the tables report steady-window statistics.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

from signal_helpers import envelope_period  # noqa: E402  (shared with the tests)
from signal_helpers import line_amplitude_lsq as line  # noqa: E402

from sim_core.presets import build_scenario  # noqa: E402
from sim_core.signatures import rub_indicators  # noqa: E402
from sim_core.simulate import simulate  # noqa: E402

STEADY = {"simulation.duration": 1.5, "simulation.discard": 0.3}


def sim(preset: str, **overrides):
    settings = dict(STEADY)
    settings.update(overrides)
    return simulate(build_scenario(preset, overrides=settings))


def table(header: list[str], rows: list[list]) -> str:
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(out)


def rub_facts(r, rotor: str):
    omega = r.omega_L if rotor == "L" else r.omega_H
    return rub_indicators(r.channels[f"rub_{rotor}.force"], r.channels[f"rub_{rotor}.contacts"],
                          r.sample_rate, omega, 8)


def beat_section() -> str:
    rows = []
    for wL, wH in ((200.0, 240.0), (300.0, 360.0), (180.0, -216.0)):
        r = sim("paper", **{"operating.omega_L": wL, "operating.omega_H": wH})
        expected = 2 * np.pi / abs(abs(wH) - abs(wL))
        got = envelope_period(r.channels["LP_turbine_disc.x"], r.sample_rate)
        rows.append([wL, wH, expected, got, 100 * (got / expected - 1)])
    return table(["omega_L [rad/s]", "omega_H [rad/s]", "2pi/abs(abs(wH)-abs(wL)) [s]",
                  "envelope period of LP_turbine_disc.x [s]", "difference [%]"], rows)


def eta1_section() -> str:
    rows = []
    for preset in ("paper", "loose"):
        r = sim(preset, **{"operating.eta": 1.0})
        ic, oc = r.channels["inner_casing.x"], r.channels["outer_casing.x"]
        rows.append([preset, np.ptp(ic), np.ptp(oc), ic.mean(), oc.mean()])
    return table(["preset (eta = 1, 200 rad/s)", "inner casing x p-p [m]", "outer casing x p-p [m]",
                  "inner casing mean [m]", "outer casing mean [m]"], rows)


def looseness_section() -> str:
    rows = []
    for gravity in (False, True):
        for preset in ("paper", "loose"):
            r = sim(preset, **{"operating.eta": 1.0, "structure.gravity.enabled": gravity})
            for ch in ("bearing3_pedestal.x", "inner_casing.x"):
                x = r.channels[ch]
                amps = [line(x, r.t, n * 200.0) for n in range(1, 8)]
                rows.append([f"{preset}, gravity {'on' if gravity else 'off'}", ch, x.mean()]
                            + amps)
    return table(["case", "channel", "mean [m]"] + [f"{n}X [m]" for n in range(1, 8)], rows)


def rub_lines_section() -> str:
    base = {"operating.omega_L": 184.0, "operating.omega_H": 276.0}
    rows = []
    for label, preset, extra in (("rub disabled", "paper", {}),
                                 ("LP rub, gap_L 16 um", "rub", {"faults.rub.gap_L": 1.6e-5,
                                                                 "faults.rub.gap_H": 1e-3}),
                                 ("LP rub, gap_L 14 um", "rub", {"faults.rub.gap_L": 1.4e-5,
                                                                 "faults.rub.gap_H": 1e-3}),
                                 ("both rub, gaps 20 um (Table 1)", "rub", {})):
        r = sim(preset, **base, **extra)
        x = r.channels["LP_turbine_disc.x"]
        lines = [line(x, r.t, w) for w in (184.0, 276.0, 92.0, 460.0, 552.0)]
        rows.append([label] + lines + [rub_facts(r, "L").rub_class, rub_facts(r, "H").rub_class])
    return table(["case (184/276 rad/s)", "wL [m]", "wH [m]", "wH-wL [m]", "wL+wH [m]", "2wH [m]",
                  "LP rub", "HP rub"], rows)


def impact_section(speeds: np.ndarray) -> str:
    rows = []
    for eta in (1.0, 1.2):
        for preset in ("rub", "loose_rub"):
            for wL in speeds:
                r = sim(preset, **{"operating.omega_L": float(wL), "operating.eta": eta,
                                   "simulation.duration": 1.0})
                L, H = rub_facts(r, "L"), rub_facts(r, "H")
                rows.append([eta, preset, float(wL), L.peak_force, L.contact_fraction, L.rub_class,
                             H.peak_force, H.contact_fraction, H.rub_class])
    return table(["eta", "preset", "omega_L [rad/s]", "LP peak force [N]", "LP contact fraction",
                  "LP class", "HP peak force [N]", "HP contact fraction", "HP class"], rows)


def gap_section() -> str:
    rows = []
    for gap in (5e-5, 3.5e-5, 2.5e-5, 1e-5):
        r = sim("rub", **{"faults.rub.gap_L": gap, "faults.rub.gap_H": gap})
        L = rub_facts(r, "L")
        orbit = np.max(np.hypot(r.channels["LP_turbine_disc.x"], r.channels["LP_turbine_disc.y"]))
        rows.append([gap, L.peak_force, L.rms_force, L.contact_fraction, L.contacts_per_rev, L.rub_class,
                     orbit])
    return table(["gap_L = gap_H [m]", "LP peak force [N]", "LP RMS force [N]", "contact fraction",
                  "contact onsets per rev", "class", "LP orbit max [m]"], rows)


def eccentricity_section() -> str:
    rows = []
    for e in (0.25e-5, 0.5e-5, 1e-5, 2e-5):
        for preset in ("paper", "loose"):
            r = sim(preset, **{"imbalance.e_L": e, "imbalance.e_H": e})
            rows.append([e, preset] + [float(np.max(np.abs(r.channels[f"{s}.x"]))) for s in
                                       ("LP_turbine_disc", "HP_turbine_disc", "inner_casing", "outer_casing")])
    return table(["e_L = e_H [m]", "preset", "LP turbine x max [m]", "HP turbine x max [m]",
                  "inner casing x max [m]", "outer casing x max [m]"], rows)


MARK = "<!-- generated by bench/paper_claims.py: everything below is overwritten -->"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", default=str(pathlib.Path(__file__).parents[1] / "docs" / "validation.md"))
    args = parser.parse_args()
    speeds = np.arange(100.0, 451.0, 50.0 if args.quick else 25.0)
    sections = [
        ("Beat (Figs. 11-14)", beat_section),
        ("eta = 1: casings (Fig. 16)", eta1_section),
        ("Looseness k_p1 = 0, eta = 1, 200 rad/s: harmonics (Figs. 16, 18)", looseness_section),
        ("Rub lines at 184/276 rad/s, LP turbine disc x (Fig. 15)", rub_lines_section),
        ("Impact force versus speed, gaps 0.02 mm (Figs. 20-21)", lambda: impact_section(speeds)),
        ("Initial gap at 200/240 rad/s (Figs. 24-25)", gap_section),
        ("Eccentricity at 200/240 rad/s (Fig. 19)", eccentricity_section),
    ]
    parts = [MARK, ""]
    for title, fn in sections:
        print(f"running: {title}", file=sys.stderr, flush=True)
        parts += [f"### {title}", "", fn(), ""]
    path = pathlib.Path(args.out)
    head = path.read_text().split(MARK)[0] if path.exists() else "# Validation against the paper\n\n"
    path.write_text(head + "\n".join(parts))
    print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
