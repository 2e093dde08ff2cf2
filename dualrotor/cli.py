"""``dualrotor`` command line: presets, linear analysis, simulation and signatures."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from typing import Any

from sim_core.blas import one_blas_thread

# before numpy and scipy load their BLAS: the analyses are small dense eigenproblems, where
# a thread pool per core is several times slower than one thread (38 s against 3 s for the
# default Campbell diagram on a shared 2-core machine)
one_blas_thread()


def _scenario_from_args(args: argparse.Namespace):
    from sim_core.presets import build_scenario
    from sim_core.scenario import ScenarioError, parse_set_options

    overrides = parse_set_options(args.set or [])
    if args.scenario:
        try:
            with open(args.scenario) as fh:
                data = json.load(fh)
        except (OSError, json.JSONDecodeError) as exc:
            raise ScenarioError([("--scenario", f"cannot read {args.scenario}: {exc}")]) from None
        return build_scenario(scenario=data, overrides=overrides)
    return build_scenario(preset=args.preset or "paper", overrides=overrides)


def _add_scenario_options(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--preset", help="preset name (see `dualrotor presets`); default paper")
    g.add_argument("--scenario", metavar="FILE.json", help="full scenario as JSON (SI units)")
    p.add_argument("--set", action="append", metavar="PATH=VALUE",
                   help="override a scenario value by dotted path, e.g. operating.omega_H=240")


def _print_json(obj: Any) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False))


def cmd_presets(args: argparse.Namespace) -> int:
    from sim_core.presets import PRESETS, preset_dict

    if args.name:
        _print_json(preset_dict(args.name))
        return 0
    width = max(map(len, PRESETS))
    for name, (description, _) in PRESETS.items():
        print(f"{name:<{width}}  {description}")
    return 0


def cmd_modes(args: argparse.Namespace) -> int:
    from sim_core.linear import modal_analysis
    from sim_core.model import build_model

    result = modal_analysis(build_model(_scenario_from_args(args)), n_modes=args.n_modes)
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(f"speeds: omega_L = {result.speeds['LP']:g} rad/s, omega_H = {result.speeds['HP']:g} rad/s")
    print(f"{'#':>3} {'f [Hz]':>10} {'zeta [-]':>9} {'whirl':>9} {'lives in':>9}")
    for i, m in enumerate(result.modes):
        print(f"{i:>3} {m.frequency_hz:>10.2f} {m.damping_ratio:>9.4f} {m.whirl:>9} {m.dominant:>9}")
    print(f"highest linearised eigenfrequency: {result.highest_frequency_hz:.0f} Hz")
    return 0


def cmd_campbell(args: argparse.Namespace) -> int:
    from sim_core.linear import campbell
    from sim_core.model import build_model
    from sim_core.json_safe import jsonable

    result = campbell(build_model(_scenario_from_args(args)), eta=args.eta, max_speed=args.max_speed,
                      n_speeds=args.n_speeds, n_modes=args.n_modes)
    if args.json:
        _print_json(jsonable(result.to_dict()))
        return 0
    print(f"eta = {result.eta:g}; critical speeds (1X crossings):")
    for c in result.critical_speeds:
        print(f"  omega_L = {c.omega_L:8.1f} rad/s  omega_H = {c.omega_H:8.1f} rad/s  "
              f"f = {c.frequency_hz:7.2f} Hz  {c.excitation}  mode {c.mode_index} ({c.whirl})")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from sim_core.simulate import simulate

    scenario = _scenario_from_args(args)
    with tqdm(total=100, unit="%", desc="simulating", file=sys.stderr, disable=args.quiet,
              bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}") as bar:
        def progress(share: float) -> None:
            bar.n = round(100 * share)
            bar.refresh()

        result = simulate(scenario, progress)
    if args.out:
        try:
            result.save_npz(args.out)
        except OSError as exc:
            print(f"error: --out: cannot write {args.out}: {exc.strerror or exc}", file=sys.stderr)
            return 2
        # with --json stdout carries the JSON alone
        print(f"wrote {os.path.abspath(args.out)} (t and {len(result.channels)} channels, "
              f"{result.t.size} samples)", file=sys.stderr if args.json else sys.stdout)
    if args.json:
        out = result.summary()
        out["fingerprint"] = _fingerprint(result)
        _print_json(out)
    else:
        s = result.summary()
        for rotor, facts in s["rub"].items():
            print(f"{rotor}: RMS force {facts['rms_force_N']:.3g} N, contact fraction "
                  f"{facts['contact_fraction']:.3f}, peak force {facts['peak_force_N']:.3g} N")
        print(f"wall time {s['wall_time_s']:.2f} s, {s['steps']} steps of {s['step_s']:.3e} s")
        for w in result.warnings:
            at = "" if w["time_s"] is None else f" at t = {w['time_s']:.4f} s"
            print(f"warning {w['code']}{at}: {w['message']}")
    return 0


def _fingerprint(result) -> dict[str, Any]:
    from sim_core.signatures import fingerprint

    return fingerprint(result)


def cmd_signature(args: argparse.Namespace) -> int:
    from sim_core.result import SimulationResult

    try:
        result = SimulationResult.from_npz(args.file)
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: FILE: cannot read {args.file} as a dualrotor result: {exc}", file=sys.stderr)
        return 2
    _print_json(_fingerprint(result))
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from .service import serve
    from services.settings import get_settings

    return serve(get_settings(), args.host, args.port, not args.no_worker, args.concurrency)


def cmd_worker(args: argparse.Namespace) -> int:
    from .service import run_worker
    from services.settings import get_settings

    return run_worker(get_settings(), args.concurrency, args.queues, args.loglevel)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="dualrotor", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("presets", help="list the presets, or print one as JSON")
    p.add_argument("name", nargs="?", help="print this preset's full scenario")
    p.set_defaults(func=cmd_presets)

    p = sub.add_parser("modes", help="damped natural frequencies and mode facts at the operating point")
    _add_scenario_options(p)
    p.add_argument("--n-modes", type=int, default=12)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("campbell", help="Campbell diagram along omega_H = eta omega_L")
    _add_scenario_options(p)
    p.add_argument("--eta", type=float, default=1.2, help="speed ratio omega_H/omega_L [-]")
    p.add_argument("--max-speed", type=float, default=600.0, help="highest omega_L [rad/s]")
    p.add_argument("--n-speeds", type=int, default=100)
    p.add_argument("--n-modes", type=int, default=10)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_campbell)

    p = sub.add_parser("simulate", help="time simulation of a scenario")
    _add_scenario_options(p)
    p.add_argument("--out", metavar="FILE.npz", help="write t, every channel and the scenario")
    p.add_argument("--json", action="store_true", help="print a summary with the fingerprint")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("serve", help="run the API, the dashboard and a worker (embedded default)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=8000, help="TCP port (default 8000)")
    p.add_argument("--no-worker", action="store_true", help="API only; workers run elsewhere")
    p.add_argument("--concurrency", type=int, default=None,
                   help="worker processes (default DUALROTOR_CONCURRENCY, else the CPU count)")
    p.set_defaults(func=cmd_serve)

    p = sub.add_parser("worker", help="run Celery workers only (for more machines)")
    p.add_argument("--concurrency", type=int, default=None,
                   help="worker processes (default DUALROTOR_CONCURRENCY, else the CPU count)")
    p.add_argument("--queues", default="interactive,batch", help="queues to consume, in priority order")
    p.add_argument("--loglevel", default="INFO")
    p.set_defaults(func=cmd_worker)

    p = sub.add_parser("signature", help="print the fingerprint of a saved result")
    p.add_argument("file", metavar="FILE.npz")
    p.set_defaults(func=cmd_signature)
    return parser


def _check_positive(args: argparse.Namespace) -> None:
    from sim_core.scenario import ScenarioError

    for name in ("n_modes", "n_speeds", "max_speed", "concurrency"):
        value = getattr(args, name, None)
        if value is not None and value <= 0:
            raise ScenarioError([(f"--{name.replace('_', '-')}", "must be > 0")])
    port = getattr(args, "port", None)
    if port is not None and not 0 < port < 65536:
        raise ScenarioError([("--port", "must be in 1..65535")])


def main(argv: list[str] | None = None) -> int:
    from sim_core.scenario import ScenarioError
    from sim_core.simulate import SimulationDiverged

    from services.settings import SettingsError
    from services.store import StoreError

    from .service import ServiceError

    args = build_parser().parse_args(argv)
    try:
        _check_positive(args)
        status = args.func(args)
        sys.stdout.flush()          # a reader that left fails here, not in the exit's flush
        return status
    except ScenarioError as exc:
        for path, message in exc.errors:
            print(f"error: {path}: {message}", file=sys.stderr)
        return 2
    except SimulationDiverged as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except (SettingsError, ServiceError, StoreError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader left (`dualrotor modes --json | head`): stop quietly, as a command killed
        # by SIGPIPE does; stdout goes to /dev/null so that the exit's flush cannot fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == "__main__":
    sys.exit(main())
