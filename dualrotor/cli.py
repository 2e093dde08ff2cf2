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


def cmd_unbalance_response(args: argparse.Namespace) -> int:
    import numpy as np

    from sim_core.model import build_model
    from sim_core.scenario import ScenarioError
    from sim_core.unbalance import speed_ratio, unbalance_response

    if not 0.0 <= args.min_speed < args.max_speed:
        raise ScenarioError([("--min-speed", f"must be >= 0 and below --max-speed ({args.max_speed:g} rad/s)")])
    if args.points < 2:
        raise ScenarioError([("--points", "must be >= 2")])
    model = build_model(_scenario_from_args(args))
    eta = speed_ratio(model)
    result = unbalance_response(model, np.linspace(args.min_speed, args.max_speed, args.points), eta)
    if args.json:
        _print_json(result.to_dict())
        return 0
    print(f"linear unbalance response along omega_H = {eta:g} omega_L, omega_L = "
          f"{args.min_speed:g}..{args.max_speed:g} rad/s ({args.points} points); 1X of each rotor's imbalance")
    print(f"{'channel':<22} {'rotor':<5} {'peak [um pk-pk]':>15} {'[m peak]':>10} {'at omega_L [rad/s]':>18} "
          f"{'[rpm]':>8} {'phase [deg]':>11}")
    for series in result.to_dict()["series"]:
        k = int(np.argmax(series["amplitude_m_peak"]))
        w = result.omega_L[k]
        print(f"{series['channel']:<22} {series['rotor']:<5} {series['amplitude_um_pk_pk'][k]:>15.3f} "
              f"{series['amplitude_m_peak'][k]:>10.3e} {w:>18.1f} {w * 60 / (2 * np.pi):>8.0f} "
              f"{series['phase_lag_deg'][k]:>11.1f}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from services.settings import get_settings
    from services.submission import check_steps
    from sim_core.simulate import prepare, simulate, simulate_and_fingerprint

    scenario = _scenario_from_args(args)
    prep = prepare(scenario)
    check_steps(prep.step, scenario, get_settings(), prefix="")
    with tqdm(total=100, unit="%", desc="simulating", file=sys.stderr, disable=args.quiet,
              bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}") as bar:
        def progress(share: float) -> None:
            bar.n = round(100 * share)
            bar.refresh()

        # with --json the fingerprint too, computed once (an ensemble has it among its members')
        result, result_fingerprint = (simulate_and_fingerprint(scenario, progress, prepared=prep) if args.json
                                      else (simulate(scenario, progress, prepared=prep), None))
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
        out["fingerprint"] = result_fingerprint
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


def _read_result(path: str):
    """The saved result at ``path``, or None after a one-line error naming FILE."""
    from sim_core.result import SimulationResult

    try:
        return SimulationResult.from_npz(path)
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: FILE: cannot read {path} as a dualrotor result: {exc}", file=sys.stderr)
        return None


def cmd_signature(args: argparse.Namespace) -> int:
    result = _read_result(args.file)
    if result is None:
        return 2
    _print_json(_fingerprint(result))
    return 0


def cmd_bode(args: argparse.Namespace) -> int:
    """Bode/polar vectors of one order of a saved result against a rotor's keyphasor."""
    from sim_core.json_safe import jsonable
    from sim_core.signatures.runup import bode_data

    result = _read_result(args.file)
    if result is None:
        return 2
    try:
        data = bode_data(result, args.channel, {"LP": "L", "HP": "H"}[args.rotor], args.order, args.revolutions)
    except ValueError as exc:
        field, _, message = str(exc).partition(": ")
        print(f"error: --{field}: {message}", file=sys.stderr)
        return 2
    if args.json:
        _print_json(jsonable({**data, "rotor": args.rotor}))
        return 0
    unit = "um pk-pk" if data["amplitude_um_pk_pk"] is not None else f"{data['unit']} peak"
    amplitude = data["amplitude_um_pk_pk"] if data["amplitude_um_pk_pk"] is not None else data["amplitude"]
    print(f"{args.channel} {data['order']:g}X against the {args.rotor} keyphasor ({data['keyphasor']['source']}); "
          f"{data['revolutions_per_window']} revolution(s) per vector")
    print(f"{'t [s]':>10} {'speed [rad/s]':>14} {'speed [rpm]':>12} {'amp [' + unit + ']':>18} {'phase lag [deg]':>16}")
    for row in zip(data["time_s"], data["speed_rad_s"], data["speed_rpm"], amplitude, data["phase_lag_deg"]):
        print(f"{row[0]:10.4f} {row[1]:14.2f} {row[2]:12.1f} {row[3]:18.4g} {row[4]:16.1f}")
    print(data["phase_convention"])
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from .service import serve
    from services.settings import get_settings

    return serve(get_settings(), args.host, args.port, not args.no_worker, args.concurrency)


def cmd_worker(args: argparse.Namespace) -> int:
    from .service import run_worker
    from services.settings import get_settings

    return run_worker(get_settings(), args.concurrency, args.queues, args.loglevel)


def cmd_table(args: argparse.Namespace) -> int:
    from .download import DownloadError, download_table

    try:
        download_table(args.kind, args.id, args.format, args.out, args.url, args.token, args.quiet)
    except DownloadError as exc:
        print(f"error: {exc.parameter}: {exc}", file=sys.stderr)
        return 2
    if args.out:
        print(f"wrote {os.path.abspath(args.out)}", file=sys.stderr)
    return 0


def _add_table_command(sub, kind: str) -> None:
    group = sub.add_parser(kind, help=f"a {kind} on a running service")
    p = group.add_subparsers(dest="action", required=True).add_parser(
        "table", help=f"download the table of the {kind}'s points: ids, status, warnings, swept parameters, "
                      "fingerprint values, with units")
    p.add_argument("id", metavar="ID", help=f"{kind} id")
    p.add_argument("--format", choices=("csv", "json", "parquet"), default="csv",
                   help="csv (headers `name [unit]`, default), json (columns with units, rows) or parquet "
                        "(units in the field metadata)")
    p.add_argument("--out", metavar="FILE", help="write here (default: stdout)")
    p.add_argument("--url", default=os.environ.get("DUALROTOR_URL", "http://127.0.0.1:8000"),
                   help="the service (default $DUALROTOR_URL, else http://127.0.0.1:8000)")
    p.add_argument("--token", help="bearer token, when the service sets DUALROTOR_API_TOKENS")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_table, kind=kind)


def _store_and_artifacts():
    from services.artifacts import get_artifacts
    from services.store import get_store

    store = get_store()
    store.create_schema()
    return store, get_artifacts()


def cmd_delete(args: argparse.Namespace) -> int:
    from services import retention

    delete = {"simulation": retention.delete_simulation, "sweep": retention.delete_sweep,
              "study": retention.delete_study}[args.kind]
    try:
        n = delete(*_store_and_artifacts(), args.id)
    except retention.InUse as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if n is None:
        print(f"error: id: no {args.kind} {args.id!r}", file=sys.stderr)
        return 2
    print(f"deleted {args.kind} {args.id} and {n} simulation(s) with their results and arrays")
    return 0


def _size(n: int | None) -> str:
    return "?" if n is None else f"{n / 1e6:.2f} MB"


def cmd_store_stats(args: argparse.Namespace) -> int:
    from services.retention import store_stats

    from services.settings import get_settings

    stats = store_stats(*_store_and_artifacts())
    settings = get_settings()
    if settings.embedded:       # the embedded broker's file holds only the messages waiting
        broker = settings.data_dir / "broker.sqlite"
        stats["broker"] = {"file": str(broker), "bytes": broker.stat().st_size if broker.exists() else 0}
    if args.json:
        _print_json(stats)
        return 0
    db = stats["database"]
    print(f"database {db['url']}: {_size(db['bytes'])}")
    for name, t in db["tables"].items():
        print(f"  {name:16} {t['rows']:>9} rows  {_size(t['bytes']):>12}")
    print("results by storage policy:")
    for policy, p in stats["results_by_storage"].items():
        print(f"  {policy:16} {p['results']:>9} results  arrays {_size(p['array_bytes']):>12}")
    a = stats["artifacts"]
    print(f"artifact store ({a['kind']}): {a['objects']} objects, {_size(a['bytes'])}")
    if "broker" in stats:
        print(f"embedded broker {stats['broker']['file']}: {_size(stats['broker']['bytes'])}")
    return 0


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

    p = sub.add_parser("unbalance-response",
                       help="linear unbalance response (Bode data) along omega_H = eta omega_L")
    _add_scenario_options(p)
    p.add_argument("--min-speed", type=float, default=10.0, help="lowest omega_L [rad/s]")
    p.add_argument("--max-speed", type=float, default=600.0, help="highest omega_L [rad/s]")
    p.add_argument("--points", type=int, default=120, help="speed points [-]")
    p.add_argument("--json", action="store_true",
                   help="every channel's amplitude (m peak, um pk-pk) and phase lag (deg) against speed")
    p.set_defaults(func=cmd_unbalance_response)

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

    p = sub.add_parser("delete", help="delete a simulation, sweep or study with its results and arrays")
    p.add_argument("kind", choices=("simulation", "sweep", "study"))
    p.add_argument("id")
    p.set_defaults(func=cmd_delete)

    p = sub.add_parser("store", help="the store: `store stats` prints what uses the space")
    store_sub = p.add_subparsers(dest="store_command", required=True)
    q = store_sub.add_parser("stats", help="rows and bytes per table, arrays per storage policy, artifact store")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=cmd_store_stats)

    p = sub.add_parser("signature", help="print the fingerprint of a saved result")
    p.add_argument("file", metavar="FILE.npz")
    p.set_defaults(func=cmd_signature)

    p = sub.add_parser("bode", help="Bode/polar data of a saved result: an order's amplitude and phase lag "
                                    "against speed")
    p.add_argument("file", metavar="RESULT.npz")
    p.add_argument("--channel", default="LP_turbine_disc.x", help="channel (default LP_turbine_disc.x)")
    p.add_argument("--rotor", choices=("LP", "HP"), default="LP", help="reference rotor of the keyphasor")
    p.add_argument("--order", type=float, default=1.0, help="order n of nX: 0.5, 1, 2, ... (default 1)")
    p.add_argument("--revolutions", type=int, default=None, help="revolutions per vector (default: the fewest)")
    p.add_argument("--json", action="store_true", help="print the API's /bode payload as JSON")
    p.set_defaults(func=cmd_bode)

    _add_table_command(sub, "study")
    _add_table_command(sub, "sweep")
    return parser


def _check_positive(args: argparse.Namespace) -> None:
    from sim_core.scenario import ScenarioError

    for name in ("n_modes", "n_speeds", "max_speed", "concurrency", "revolutions"):
        value = getattr(args, name, None)
        if value is not None and value <= 0:
            raise ScenarioError([(f"--{name.replace('_', '-')}", "must be > 0")])
    port = getattr(args, "port", None)
    if port is not None and not 0 < port < 65536:
        raise ScenarioError([("--port", "must be in 1..65535")])


def main(argv: list[str] | None = None) -> int:
    from sim_core.scenario import ScenarioError
    from sim_core.simulate import SimulationDiverged

    from services.artifacts import ArtifactError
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
    except (SettingsError, ServiceError, StoreError, ArtifactError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader left (`dualrotor modes --json | head`): stop quietly, as a command killed
        # by SIGPIPE does; stdout goes to /dev/null so that the exit's flush cannot fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == "__main__":
    sys.exit(main())
