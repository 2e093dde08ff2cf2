"""Scenario validation, presets, overrides, hashing, and the ``dualrotor`` CLI.

CLI commands run in a subprocess as ``python -m dualrotor.cli`` with this interpreter
(``sys.executable``), which works whether or not the ``dualrotor`` console script is on
PATH (a pyenv shim, for instance, may point to another interpreter); the console script's
entry point is checked separately through the package metadata.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.metadata import entry_points

import pytest

from sim_core.model import build_model
from sim_core.presets import PRESETS, build_scenario, preset_dict
from sim_core.scenario import ScenarioError, apply_overrides, parse_scenario, parse_set_options

CLI = [sys.executable, "-m", "dualrotor.cli"]
CODE_VERSION = "test-1"
# one BLAS thread in the child: the eigenproblems are ~300 x 300, where OpenBLAS threading
# on a shared 2-core machine is up to 10x slower (see bench/assembly.py); results are equal
CLI_ENV = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_cli(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, env=CLI_ENV)


def strict_json(text: str):
    """json.loads that refuses NaN / Infinity (Python's json accepts them by default)."""
    def refuse(name):
        raise ValueError(f"non-JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def errors_of(overrides: dict) -> list[tuple[str, str]]:
    with pytest.raises(ScenarioError) as info:
        build_scenario("paper", overrides=overrides)
    return info.value.errors


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize(("path", "value", "fragment"), [
    ("structure.LP.shaft.lenght", 1.0, "unknown key 'lenght' at 'structure.LP.shaft'"),
    ("operating.omega_M", 1.0, "unknown key 'omega_M' at 'operating'"),
    ("structure.ring.mass", -1.0, "greater than 0"),
    ("structure.casings.inner.mass", -5.0, "greater than 0"),
    ("structure.pedestal.mass", 0.0, "greater than 0"),
    ("structure.LP.shaft.inner_radius", 0.0125, "must be < shaft.outer_radius = 0.0125 m"),
    ("structure.HP.shaft.inner_radius", 0.03, "must be < shaft.outer_radius = 0.02 m"),
    ("structure.HP.turbine_disc.inner_radius", 0.2, "must be < outer_radius = 0.125 m"),
    ("structure.LP.turbine_disc.node", 21, "must be <= 20"),
    ("structure.HP.compressor_disc.node", 15, "must be <= 14"),
    ("structure.bearings.bearing3.node", 15, "must be <= 14"),
    ("structure.bearings.bearing2.LP_node", 40, "must be <= 20"),
    ("faults.rub.gap_L", -1e-6, "greater than or equal to 0"),
    ("faults.rub.gap_H", -1e-6, "greater than or equal to 0"),
    ("faults.looseness.delta_1", -1e-6, "greater than or equal to 0"),
    ("simulation.discard", 1.3, "must be < simulation.duration = 1.3 s"),
    ("simulation.discard", 3.0, "must be < simulation.duration = 1.3 s"),
])
def test_invalid_value_refused_with_path_and_bound(path, value, fragment):
    errors = errors_of({path: value})
    assert len(errors) == 1
    assert errors[0][0] == path
    assert fragment in errors[0][1]


@pytest.mark.parametrize(("overrides", "minimum"), [
    ({"simulation.sample_rate": 60.0}, 714),            # ball-pass of bearing 2: 8 x 224 rad/s = 285 Hz
    ({"simulation.sample_rate": 20.0}, 714),            # 20 Hz used to reach the beat filter and fail there
    ({"simulation.sample_rate": 150.0, "operating.omega_L": 50.0, "operating.omega_H": 60.0}, 179),
])
def test_sample_rate_below_the_labelled_lines_refused_with_the_minimum(overrides, minimum):
    """2.5 x the highest labelled line: max(2X, X_L+X_H, n_balls x cage) = 8 (0.6 omega_H +
    0.4 omega_L) for the paper's bearings (R_b = 30 mm, r_b = 20 mm)."""
    errors = errors_of(overrides)
    assert [path for path, _ in errors] == ["simulation.sample_rate"]
    assert f"minimum {minimum} Hz" in errors[0][1]
    build_scenario("paper", overrides={**overrides, "simulation.sample_rate": float(minimum)})


def test_cli_refuses_a_sample_rate_that_aliases():
    run = run_cli("simulate", "--preset", "paper", "--set", "simulation.sample_rate=60")
    assert run.returncode == 2, run.stderr
    assert "simulation.sample_rate" in run.stderr and "714 Hz" in run.stderr
    assert "Traceback" not in run.stderr


def test_cli_prints_a_line_per_validity_warning_and_json_carries_them():
    flagged = ["--preset", "loose_rub", "--set", "operating.omega_L=275", "--set", "operating.eta=1",
               "--set", "simulation.duration=0.4", "--set", "simulation.discard=0.1",
               "--set", "simulation.initial_state=linear_steady", "--quiet"]   # the dry-whirl attractor
    plain = run_cli("simulate", *flagged)
    assert plain.returncode == 0, plain.stderr
    lines = [line for line in plain.stdout.splitlines() if line.startswith("warning ")]
    as_json = run_cli("simulate", *flagged, "--json")
    assert as_json.returncode == 0, as_json.stderr
    warnings = strict_json(as_json.stdout)["warnings"]      # the summary's keys are the JSON's top level
    assert {"dry_whirl", "contact_law_exceeded"} <= {w["code"] for w in warnings}
    assert len(lines) == len(warnings)
    assert all(line.startswith(f"warning {w['code']}") for line, w in zip(lines, warnings))


def test_kept_window_too_short_for_the_signatures_refused():
    errors = errors_of({"simulation.duration": 0.3005, "simulation.discard": 0.3})
    assert errors[0][0] == "simulation.duration" and "keeps 5 samples" in errors[0][1]


def test_unknown_key_in_a_full_scenario_refused_with_path():
    data = preset_dict("paper")
    data["structure"]["LP"]["shaft"]["lenght"] = 1.0
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert info.value.errors == [("structure.LP.shaft.lenght", "Extra inputs are not permitted")]


@pytest.mark.parametrize("overrides", [
    {"structure.ring.mass": -1.0, "faults.rub.gap_L": -1.0},                   # two field bounds
    {"structure.LP.turbine_disc.node": 99, "simulation.discard": 5.0},         # two cross-checks
    {"operating.omega_M": 1.0, "structure.LP.shaft.lenght": 1.0},              # two unknown keys
])
def test_every_problem_of_a_kind_is_reported_at_once(overrides):
    # (cross-checks run only once every field passed its own bounds: pydantic's model
    # validator order, so a field error hides a cross-check error until it is fixed)
    assert {p for p, _ in errors_of(overrides)} == set(overrides)


def test_message_names_the_duration_actually_set():
    errors = errors_of({"simulation.duration": 0.4, "simulation.discard": 0.5})
    assert errors == [("simulation.discard", "must be < simulation.duration = 0.4 s")]


@pytest.mark.parametrize("text", ["NaN", "Infinity"])
def test_non_finite_values_refused(text):
    errors = errors_of(parse_set_options([f"operating.omega_L={text}"]))
    assert errors[0][0] == "operating.omega_L"


# ----------------------------------------------------------------------------- eta, overrides
@pytest.mark.parametrize(("eta", "omega_H"), [(1.5, 300.0), (-1.2, -240.0), (0.0, 0.0)])
def test_eta_sets_omega_H(eta, omega_H):
    op = build_scenario("paper", overrides={"operating.eta": eta, "operating.omega_H": 999.0}).operating
    assert op.omega_L == 200.0
    assert op.omega_H == pytest.approx(omega_H)       # eta wins over an explicit omega_H


def test_without_eta_omega_H_is_free():
    op = build_scenario("paper", overrides={"operating.omega_H": -240.0}).operating
    assert op.eta is None and op.omega_H == -240.0


@pytest.mark.parametrize(("items", "expected"), [
    (["operating.omega_H=240"], {"operating.omega_H": 240}),
    (["operating.omega_H = -240.5"], {"operating.omega_H": -240.5}),
    (["faults.rub.enabled=true", "faults.looseness.pedestal=bearing1"],
     {"faults.rub.enabled": True, "faults.looseness.pedestal": "bearing1"}),
    (["operating.eta=null"], {"operating.eta": None}),
])
def test_cli_and_api_overrides_agree(items, expected):
    parsed = parse_set_options(items)
    assert parsed == expected
    assert (build_scenario("paper", overrides=parsed).canonical_json()
            == build_scenario("paper", overrides=expected).canonical_json())


def test_overrides_copy_and_leave_the_input_alone():
    base = preset_dict("loose_rub")
    before = json.dumps(base, sort_keys=True)
    first = apply_overrides(base, {"operating.omega_L": 150.0, "operating.omega_H": 180.0})
    second = apply_overrides(base, {"operating.omega_L": 160.0})
    assert json.dumps(base, sort_keys=True) == before
    assert (first["operating"]["omega_L"], first["operating"]["omega_H"]) == (150.0, 180.0)
    assert second["operating"]["omega_L"] == 160.0 and second["operating"]["omega_H"] == base["operating"]["omega_H"]
    with pytest.raises(ScenarioError, match="unknown key 'omega_X'"):
        apply_overrides(base, {"operating.omega_X": 1.0})


def test_set_option_without_equals_refused():
    with pytest.raises(ScenarioError) as info:
        parse_set_options(["operating.omega_H"])
    assert info.value.errors[0][0] == "operating.omega_H"


# ----------------------------------------------------------------------------- presets
def test_preset_names():
    assert list(PRESETS) == ["paper", "loose", "rub", "loose_rub"]


@pytest.mark.parametrize(("preset", "loose", "rub"), [
    ("paper", False, False), ("loose", True, False), ("rub", False, True), ("loose_rub", True, True)])
def test_preset_content(preset, loose, rub):
    sc = build_scenario(preset)
    assert sc.name == preset
    assert sc.faults.looseness.enabled is loose
    assert sc.faults.rub.enabled is rub
    if loose:
        assert sc.faults.looseness.pedestal == "bearing3" and sc.faults.looseness.k_p1 == 0.0
    if rub:
        assert sc.faults.rub.gap_L == 2e-5 and sc.faults.rub.gap_H == 2e-5
    model = build_model(sc)
    assert [lp.pedestal.name for lp in model.looseness] == (["bearing3_pedestal"] if loose else [])
    assert all(lp.k_p1 == 0.0 for lp in model.looseness)
    assert sorted(r.name for r in model.rubs) == (["rub_H", "rub_L"] if rub else [])
    assert all(r.gap == 2e-5 for r in model.rubs)
    # all presets share the paper's structure and operating point
    assert sc.structure == build_scenario("paper").structure
    assert sc.operating == build_scenario("paper").operating


def test_unknown_preset_refused():
    with pytest.raises(ScenarioError) as info:
        build_scenario("nope")
    assert info.value.errors[0][0] == "preset" and "paper" in info.value.errors[0][1]


# ----------------------------------------------------------------------------- hashing
def test_canonical_json_and_hash_stable():
    a, b = build_scenario("paper"), build_scenario("paper")
    assert a.canonical_json() == b.canonical_json()
    assert a.content_hash(CODE_VERSION) == b.content_hash(CODE_VERSION)
    # independent of key order in the input
    data = preset_dict("paper")
    shuffled = json.loads(json.dumps(data, sort_keys=True))
    shuffled = dict(reversed(list(shuffled.items())))
    assert parse_scenario(shuffled).content_hash(CODE_VERSION) == a.content_hash(CODE_VERSION)
    # a round trip through the canonical form changes nothing
    assert parse_scenario(json.loads(a.canonical_json())).canonical_json() == a.canonical_json()


@pytest.mark.parametrize(("path", "value"), [
    ("operating.omega_H", 240.000001), ("faults.rub.enabled", True), ("name", "other"),
    ("structure.bearings.balls.clearance", 5e-6)])
def test_hash_sensitive_to_any_change(path, value):
    base = build_scenario("paper")
    changed = build_scenario("paper", overrides={path: value})
    assert changed.canonical_json() != base.canonical_json()
    assert changed.content_hash(CODE_VERSION) != base.content_hash(CODE_VERSION)


def test_hash_sensitive_to_code_version():
    sc = build_scenario("paper")
    assert sc.content_hash("1") != sc.content_hash("2")
    assert len(sc.content_hash("1")) == 64          # sha256 hex


# ----------------------------------------------------------------------------- CLI
def test_console_script_declared():
    (ep,) = [e for e in entry_points(group="console_scripts") if e.name == "dualrotor"]
    assert ep.value == "dualrotor.cli:main"


def test_cli_presets_lists_all_with_descriptions():
    proc = run_cli("presets")
    assert proc.returncode == 0, proc.stderr
    lines = [ln.split(None, 1) for ln in proc.stdout.strip().splitlines()]
    assert [ln[0] for ln in lines] == ["paper", "loose", "rub", "loose_rub"]
    assert {ln[0]: ln[1].strip() for ln in lines} == {k: v[0] for k, v in PRESETS.items()}


def test_cli_presets_name_prints_full_scenario():
    proc = run_cli("presets", "loose_rub")
    assert proc.returncode == 0, proc.stderr
    assert strict_json(proc.stdout) == preset_dict("loose_rub")


MODE_KEYS = {"frequency_hz", "frequency_rad_s", "damping_ratio", "log_decrement", "whirl",
             "forward_share", "energy_share", "dominant"}


def test_cli_modes_json():
    proc = run_cli("modes", "--preset", "paper", "--json")
    assert proc.returncode == 0, proc.stderr
    out = strict_json(proc.stdout)
    assert set(out) == {"speeds", "modes", "highest_frequency_hz"}
    assert out["speeds"] == {"LP": 200.0, "HP": 240.0}
    assert len(out["modes"]) == 12
    assert all(set(m) == MODE_KEYS for m in out["modes"])
    f = [m["frequency_hz"] for m in out["modes"]]
    assert f == sorted(f) and f[0] > 0
    assert all(m["whirl"] in ("forward", "backward", "planar") for m in out["modes"])
    assert out["highest_frequency_hz"] > f[-1]


def test_cli_set_reaches_the_model():
    proc = run_cli("modes", "--preset", "paper", "--set", "operating.omega_H=-240", "--n-modes", "2",
                   "--json")
    assert proc.returncode == 0, proc.stderr
    out = strict_json(proc.stdout)
    assert out["speeds"] == {"LP": 200.0, "HP": -240.0} and len(out["modes"]) == 2


def test_cli_campbell_json():
    # --n-speeds 8 instead of the default 100 keeps the test short (the 100-point diagram
    # is timed by bench/assembly.py); the output format does not depend on it
    proc = run_cli("campbell", "--preset", "paper", "--eta", "1.2", "--max-speed", "600",
                   "--n-speeds", "8", "--json")
    assert proc.returncode == 0, proc.stderr
    out = strict_json(proc.stdout)
    assert set(out) == {"eta", "omega_L", "frequencies_hz", "whirl", "excitation_hz",
                        "critical_speeds", "reduction_cutoff_hz"}
    assert out["eta"] == 1.2 and out["reduction_cutoff_hz"] == 20000.0
    assert len(out["omega_L"]) == 8 and out["omega_L"][0] == 0.0 and out["omega_L"][-1] == 600.0
    assert len(out["frequencies_hz"]) == 8 and all(len(row) == 10 for row in out["frequencies_hz"])
    assert set(out["excitation_hz"]) == {"1X_L", "1X_H"}
    assert out["excitation_hz"]["1X_H"][-1] == pytest.approx(1.2 * 600 / (2 * 3.141592653589793))
    assert out["critical_speeds"], "the 1X lines cross the lowest modes below 600 rad/s"
    for c in out["critical_speeds"]:
        assert set(c) == {"omega_L", "omega_H", "frequency_hz", "excitation", "mode_index", "whirl"}
        assert c["omega_H"] == pytest.approx(1.2 * c["omega_L"])
        assert c["excitation"] in ("1X_L", "1X_H")


def test_cli_runs_blas_on_one_thread_unless_told_otherwise():
    # the default Campbell diagram took 38 s with a BLAS thread per core, 3 s with one
    probe = ("import dualrotor.cli, numpy, scipy.linalg, threadpoolctl; "
             "print(sorted({i['num_threads'] for i in threadpoolctl.threadpool_info() if i['user_api'] == 'blas'}))")
    bare = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    threads = [subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, check=True,
                              env={**bare, **extra}).stdout.strip() for extra in ({}, {"OPENBLAS_NUM_THREADS": "2"})]
    assert threads == ["[1]", "[2]"], threads


def test_cli_output_into_a_closed_pipe_ends_quietly():
    """`dualrotor campbell --json | head -1`: the reader leaves; no traceback, SIGPIPE's status."""
    proc = subprocess.Popen([*CLI, "campbell", "--n-speeds", "8", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=CLI_ENV)
    proc.stdout.close()                 # before the child has written anything
    stderr = proc.stderr.read()
    assert proc.wait(timeout=120) == 141, stderr
    assert stderr == ""


@pytest.mark.parametrize(("args", "expected"), [
    (["modes", "--set", "structure.LP.shaft.lenght=1"],
     "error: structure.LP.shaft.lenght: unknown key 'lenght'"),
    (["modes", "--set", "simulation.discard=5"],
     "error: simulation.discard: must be < simulation.duration = 1.3 s"),
    (["modes", "--set", "structure.ring.mass=-1"], "error: structure.ring.mass: Input should be greater than 0"),
    (["modes", "--set", "structure.LP.turbine_disc.node=30"], "error: structure.LP.turbine_disc.node: must be <= 20"),
    (["modes", "--set", "operating.omega_H"], "error: operating.omega_H: expected path=value"),
    (["modes", "--preset", "nope"], "error: preset: unknown preset 'nope'"),
    (["modes", "--scenario", "/nonexistent/scenario.json"], "error: --scenario: cannot read"),
    (["campbell", "--max-speed", "-1"], "error: --max-speed: must be > 0"),
    (["presets", "nope"], "error: preset: unknown preset 'nope'"),
])
def test_cli_errors_exit_2_without_traceback(args, expected):
    proc = run_cli(*args)
    assert proc.returncode == 2
    assert proc.stderr.startswith(expected), proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""
