"""Run each claim of the paper (docs/model.md section 16.7) on the presets; write docs/validation.md tables.

    python bench/paper_claims.py            # all claims, 4-member ensembles, ~2 minutes on one core
    python bench/paper_claims.py --quick    # coarser speed sweeps
    python bench/paper_claims.py --method generalized_alpha --out /tmp/v.md   # the tables by the other method

Every number in docs/validation.md's generated section comes from this script.  Single runs
are chaotic (docs/model.md section 16.5): every run is an ensemble of ``ENSEMBLE`` members
(default start, ``simulation.ensemble``) and the tables report steady-window statistics as
the members' mean +- standard deviation.  The sweep grid (impact force versus speed) runs over
a stationary window (``STATIONARY``: the start transient's remnant at 0.3 s moves values with
the step, docs/validation.md "Step convergence"), each point with its h/2 twin
(``simulation.check_step``), and reports how many fingerprint values moved (beyond 1 % and the
members' scatter, sim_core.ensemble.statistic_differences), how many the ensemble resolves to
1 %, and the move of the RMS force and contact fraction.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from dataclasses import replace

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

from signal_helpers import envelope_period  # noqa: E402  (shared with the tests)
from signal_helpers import line_amplitude_lsq as line  # noqa: E402

from sim_core.presets import build_scenario  # noqa: E402
from sim_core.signatures import rub_indicators  # noqa: E402
from sim_core.simulate import METHODS, simulate  # noqa: E402

ENSEMBLE = 4
#: the claims' steady window: 1.2 s after the default discard (the slowest linear mode at 10 %)
STEADY = {"simulation.duration": 1.8, "simulation.discard": 0.6, "simulation.ensemble.size": ENSEMBLE}
#: the step-convergence window of tests/test_sim_core/test_step_convergence.py
STATIONARY = {"simulation.duration": 1.3, "simulation.discard": 0.6}


def sim(preset: str, **overrides):
    settings = dict(STEADY)
    settings.update(overrides)
    return simulate(build_scenario(preset, overrides=settings))


def members(r):
    """Each ensemble member as a result of its own."""
    return [replace(r, channels=channels, members=[]) for channels in r.member_channels()]


class Spread:
    """Mean +- standard deviation over the members, printed as such."""

    def __init__(self, values):
        self.values = np.asarray(values, dtype=float)

    def __str__(self) -> str:
        mean, sd = self.values.mean(), self.values.std()
        return f"{mean:.4g}" if sd <= 1e-12 * abs(mean) else f"{mean:.4g} +- {sd:.2g}"


def over_members(r, fn):
    return Spread([fn(m) for m in members(r)])


def classes(r, rotor: str) -> str:
    """The members' rub classes; several mean the point is multistable."""
    return "/".join(sorted({rub_facts(m, rotor).rub_class for m in members(r)}))


def warnings(r) -> str:
    return ", ".join(sorted({w["code"] for w in r.warnings})) or "-"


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
        got = over_members(r, lambda m: envelope_period(m.channels["LP_turbine_disc.x"], m.sample_rate))
        rows.append([wL, wH, expected, got, Spread(100 * (got.values / expected - 1))])
    return table(["omega_L [rad/s]", "omega_H [rad/s]", "2pi/abs(abs(wH)-abs(wL)) [s]",
                  "envelope period of LP_turbine_disc.x [s]", "difference [%]"], rows)


def eta1_section() -> str:
    rows = []
    for preset in ("paper", "loose"):
        r = sim(preset, **{"operating.eta": 1.0})
        rows.append([preset] + [over_members(r, lambda m, ch=ch, f=f: f(m.channels[ch]))
                                for f in (np.ptp, np.mean) for ch in ("inner_casing.x", "outer_casing.x")])
    return table(["preset (eta = 1, 200 rad/s)", "inner casing x p-p [m]", "outer casing x p-p [m]",
                  "inner casing mean [m]", "outer casing mean [m]"], rows)


def looseness_section() -> str:
    rows = []
    for gravity in (False, True):
        for preset in ("paper", "loose"):
            r = sim(preset, **{"operating.eta": 1.0, "structure.gravity.enabled": gravity})
            for ch in ("bearing3_pedestal.x", "inner_casing.x"):
                amps = [over_members(r, lambda m, ch=ch, n=n: line(m.channels[ch], m.t, n * 200.0)) for n in range(1, 8)]
                rows.append([f"{preset}, gravity {'on' if gravity else 'off'}", ch,
                             over_members(r, lambda m, ch=ch: m.channels[ch].mean())] + amps)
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
        lines = [over_members(r, lambda m, w=w: line(m.channels["LP_turbine_disc.x"], m.t, w))
                 for w in (184.0, 276.0, 92.0, 460.0, 552.0)]
        rows.append([label] + lines + [classes(r, "L"), classes(r, "H"), warnings(r)])
    return table(["case (184/276 rad/s)", "wL [m]", "wH [m]", "wH-wL [m]", "wL+wH [m]", "2wH [m]",
                  "LP rub", "HP rub", "warnings"], rows)


def impact_section(speeds: np.ndarray) -> str:
    rows = []
    for eta in (1.0, 1.2):
        for preset in ("rub", "loose_rub"):
            for wL in speeds:
                r = sim(preset, **{"operating.omega_L": float(wL), "operating.eta": eta, **STATIONARY,
                                   "simulation.check_step": True})
                check = r.info["step_check"]
                moved = [check["differences"].get(f"rub_H.{k}", {}).get("relative", 0.0)
                         for k in ("rms_force", "contact_fraction")]
                row = [eta, preset, float(wL)]
                for rotor in ("L", "H"):
                    row += [over_members(r, lambda m, rotor=rotor: rub_facts(m, rotor).rms_force),
                            over_members(r, lambda m, rotor=rotor: rub_facts(m, rotor).contact_fraction),
                            classes(r, rotor)]
                rows.append(row + [over_members(r, lambda m: rub_facts(m, "H").peak_force),
                                   f"{len(check['not_converged'])} of {len(check['differences'])}",
                                   check["resolved"], f"{100 * moved[0]:.2f} / {100 * moved[1]:.2f}",
                                   warnings(r)])
    return table(["eta", "preset", "omega_L [rad/s]", "LP RMS force [N]", "LP contact fraction", "LP class",
                  "HP RMS force [N]", "HP contact fraction", "HP class", "HP peak force [N]",
                  "values moved at h/2", "values resolved to 1 %", "HP RMS / contact fraction at h/2 [%]",
                  "warnings"], rows)


def gap_section() -> str:
    rows = []
    for gap in (5e-5, 3.5e-5, 2.5e-5, 1e-5):
        r = sim("rub", **{"faults.rub.gap_L": gap, "faults.rub.gap_H": gap})
        facts = [over_members(r, lambda m, k=k: getattr(rub_facts(m, "L"), k))
                 for k in ("peak_force", "rms_force", "contact_fraction", "contacts_per_rev")]
        orbit = over_members(r, lambda m: np.max(np.hypot(m.channels["LP_turbine_disc.x"],
                                                          m.channels["LP_turbine_disc.y"])))
        rows.append([gap] + facts + [classes(r, "L"), orbit])
    return table(["gap_L = gap_H [m]", "LP peak force [N]", "LP RMS force [N]", "contact fraction",
                  "contact onsets per rev", "class", "LP orbit max [m]"], rows)


def eccentricity_section() -> str:
    rows = []
    for e in (0.25e-5, 0.5e-5, 1e-5, 2e-5):
        for preset in ("paper", "loose"):
            r = sim(preset, **{"imbalance.e_L": e, "imbalance.e_H": e})
            rows.append([e, preset] + [over_members(r, lambda m, s=s: float(np.max(np.abs(m.channels[f"{s}.x"]))))
                                       for s in ("LP_turbine_disc", "HP_turbine_disc", "inner_casing",
                                                 "outer_casing")])
    return table(["e_L = e_H [m]", "preset", "LP turbine x max [m]", "HP turbine x max [m]",
                  "inner casing x max [m]", "outer casing x max [m]"], rows)


MARK = "<!-- generated by bench/paper_claims.py: everything below is overwritten -->"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", default=str(pathlib.Path(__file__).parents[1] / "docs" / "validation.md"))
    parser.add_argument("--method", choices=list(METHODS), default="rk4",
                        help="simulation.method of every run (docs/validation.md holds rk4's tables)")
    args = parser.parse_args()
    STEADY["simulation.method"] = args.method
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
