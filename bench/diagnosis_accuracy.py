"""How often the diagnosis names the right fault family and brackets its severity.

    python bench/diagnosis_accuracy.py                 # 5 cases per family, the test grid
    python bench/diagnosis_accuracy.py --per-family 10 --grid default --seed 3
    python bench/diagnosis_accuracy.py --sensors discs      # no pedestal, no casing probe

Each case is a hold-out synthetic measurement: a simulation with parameters drawn off the
library grid (uniformly between grid values), an imbalance drawn in 0.85 .. 1.25 x the
nominal 1e-5 m per rotor, true speeds 0.5 % above or below the stated 200/240 rad/s (a speed
drift the recording does not know about), a random initial LP disc offset (-1 .. 1 um), 2 %
white sensor noise (of each channel's RMS), written to CSV in um with a header (half of the
cases with rpm speed columns instead of constant speeds) and parsed back as an upload.
Sensors: both turbine discs, the bearing-3 pedestal and the inner casing, x and y
(``--sensors discs``: the turbine discs only, where looseness should come out "cannot tell
apart" rather than wrong).

Prints one line per case, the confusion matrix (truth rows, ranked-first columns; a case
flagged "cannot tell apart" counts under its first family and is listed), and the share of
right families whose severity lies within the diagnosis' severity range (the grid neighbours
around the values whose hypotheses are within the margin: tied hypotheses, the best among them
is chance).  Each hypothesis is an ensemble of ``sim_core.diagnosis.LIBRARY_MEMBERS`` members.
Runs single-process (the library runs of the rub families are shared between cases through
the cache).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sim_core import diagnosis as dg  # noqa: E402
from sim_core import diagnosis_driver as driver  # noqa: E402
from services import ingest as ms  # noqa: E402
from sim_core.presets import build_scenario  # noqa: E402
from sim_core.simulate import simulate  # noqa: E402

SENSORS = ("LP_turbine_disc.x", "LP_turbine_disc.y", "HP_turbine_disc.x", "HP_turbine_disc.y",
           "bearing3_pedestal.x", "bearing3_pedestal.y", "inner_casing.x", "inner_casing.y")
STATED = (200.0, 240.0)
#: the grid the tests use (small: 1 + 9 + 3 + 6 = 19 hypotheses)
TEST_GRID = {"loose": {"k_p1_ratio": [0.0, 0.1, 0.3], "delta_1": [3e-5, 5e-5, 7e-5]},
             "rub": {"gap": [1.2e-5, 2e-5, 3e-5]},
             "loose_rub": {"k_p1_ratio": [0.0], "delta_1": [3e-5, 5e-5], "gap": [1.2e-5, 2e-5, 3e-5]}}
#: measured channels: the full set, or the turbine discs only (no pedestal, no casing)
SENSOR_SETS = {"full": SENSORS, "discs": SENSORS[:4]}
NOISE = 0.02
DRIFT = 0.005


def truth_overrides(family: str, params: dict[str, float]) -> dict[str, object]:
    ov: dict[str, object] = {}
    if family in ("loose", "loose_rub"):
        ov.update({"faults.looseness.enabled": True, "faults.looseness.delta_1": params["delta_1"],
                   "faults.looseness.k_p1": params["k_p1_ratio"] * 250e6})
    if family in ("rub", "loose_rub"):
        ov.update({"faults.rub.enabled": True, "faults.rub.gap_L": params["gap"], "faults.rub.gap_H": params["gap"]})
    return ov


def holdout_csv(family: str, params: dict[str, float], e: tuple[float, float], drift: float, offset: float,
                seed: int, speed_columns: bool, duration: float = 1.1, sensors=SENSORS) -> str:
    """The CSV text of one hold-out measurement."""
    ov = {"operating.omega_L": STATED[0] * (1 + drift), "operating.omega_H": STATED[1] * (1 + drift),
          "imbalance.e_L": e[0], "imbalance.e_H": e[1], "simulation.initial_offset": offset,
          "simulation.duration": duration, "simulation.discard": 0.3}
    ov.update(truth_overrides(family, params))
    result = simulate(build_scenario("paper", overrides=ov))
    return ms.synthetic_recording(result, sensors, noise=NOISE, seed=seed, speed_columns=speed_columns,
                                  reported_speeds=STATED)


def parse_upload(text: str, speed_columns: bool) -> ms.MeasuredRecord:
    if speed_columns:
        return ms.read_csv(text.encode())
    return ms.read_csv(text.encode(), omega_L=STATED[0], omega_H=STATED[1])


def draw_case(family: str, grid: dict, rng: np.random.Generator) -> dict[str, float]:
    """Severity parameters strictly between the grid's first and last values (off the grid)."""
    params: dict[str, float] = {}
    for name in dg.FAMILY_PARAMS[family]:
        axis = grid[family][name]
        if name == "k_p1_ratio":
            # the zero-stiffness dead zone, or a soft seat between the grid's positive values
            if len(axis) == 1 or rng.random() < 0.5:
                params[name] = 0.0
            else:
                positive = [v for v in axis if v > 0]
                params[name] = float(rng.uniform(0.4 * positive[0], positive[-1] * 0.8))
        else:
            lo, hi = axis[0], axis[-1]
            span = hi - lo
            params[name] = float(rng.uniform(lo + 0.1 * span, hi - 0.1 * span))
    return params


def within_severity_range(result: dict, params: dict[str, float]) -> bool:
    """Every severity parameter of the truth within the diagnosis' severity ``range``: the grid
    neighbours around the values within the margin (``sim_core.diagnosis.severity``)."""
    for name, info in result["severity"]["params"].items():
        if name == "delta_1" and params.get("k_p1_ratio", 0.0) > 0.0:
            continue        # a held pedestal never reaches its gap: delta_1 has no effect to recover
        lo, hi = info["range"]
        if not lo - 1e-12 <= params[name] <= hi + 1e-12:
            return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--per-family", type=int, default=5)
    parser.add_argument("--grid", choices=("test", "default"), default="test")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--families", default=",".join(dg.FAMILIES))
    parser.add_argument("--sensors", choices=tuple(SENSOR_SETS), default="full",
                        help="full: discs, bearing-3 pedestal, inner casing; discs: the turbine discs only")
    args = parser.parse_args()
    grid = dg.parse_grid(TEST_GRID if args.grid == "test" else None)
    runner = driver.cached_runner()
    rng = np.random.default_rng(args.seed)
    families = args.families.split(",")
    confusion = {f: dict.fromkeys(dg.FAMILIES, 0) for f in families}
    severity_ok, flagged, t_start = {f: 0 for f in families}, [], time.perf_counter()
    for k in range(args.per_family):
        for family in families:
            params = draw_case(family, grid, rng)
            e = tuple(float(v) for v in rng.uniform(0.85e-5, 1.25e-5, 2))
            drift = DRIFT * (1 if rng.random() < 0.5 else -1)
            offset = float(rng.uniform(-1e-6, 1e-6))
            speed_columns = bool(k % 2)
            t0 = time.perf_counter()
            measurement = parse_upload(holdout_csv(family, params, e, drift, offset, seed=int(rng.integers(1 << 30)),
                                                   speed_columns=speed_columns, sensors=SENSOR_SETS[args.sensors]),
                                       speed_columns)
            result = driver.diagnose(measurement.fingerprint(), grid, runner)
            got = result["family"]
            confusion[family][got] += 1
            ok_sev = got == family and within_severity_range(result, params)
            severity_ok[family] += ok_sev
            if not result["distinguishable"]:
                flagged.append((family, got, result["indistinguishable_from"]))
            shown = ", ".join(f"{n}={v * 1e6:.1f}um" if n != "k_p1_ratio" else f"{n}={v:.3f}"
                              for n, v in params.items())
            print(f"{family:9s} [{shown}] e=({e[0]:.2e},{e[1]:.2e}) drift={drift:+.3f} -> {result['best']['label']} "
                  f"conf={result['confidence']:.2f}{'' if result['distinguishable'] else ' CANNOT TELL APART'}"
                  f"{' severity ok' if ok_sev else (' severity MISSED' if got == family else ' WRONG')} "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)
    n = args.per_family
    print(f"\nconfusion matrix ({n} cases per family, grid '{args.grid}', sensors '{args.sensors}', seed {args.seed}; "
          "rows truth, columns ranked first)")
    print("truth".ljust(11) + "".join(f.rjust(11) for f in dg.FAMILIES) + "  severity".rjust(11))
    for f in families:
        print(f.ljust(11) + "".join(str(confusion[f][g]).rjust(11) for g in dg.FAMILIES)
              + f"{severity_ok[f]}/{n}".rjust(11))
    right = sum(confusion[f][f] for f in families)
    wrong_unflagged = sum(confusion[f][g] for f in families for g in dg.FAMILIES if g != f) - sum(
        1 for truth, got, close in flagged if got != truth and truth in close)
    print(f"right family {right}/{n * len(families)} (wrong and not flagged: {wrong_unflagged}), "
          "severity within its range "
          f"{sum(severity_ok.values())}/{n * len(families)}; flagged cannot-tell-apart: {flagged or 'none'}; "
          f"{time.perf_counter() - t_start:.0f} s, {runner.cache_info().currsize} distinct simulations")


if __name__ == "__main__":
    main()
