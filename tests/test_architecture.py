"""The layers' import rules, read from the source (ast) of every module, so that a wrong
import fails here instead of silently growing a cycle:

    sim_core  <  services  <  worker, app  <  dualrotor

A package imports only from its own layer or lower ones; ``app`` never imports ``worker``
(nor ``worker`` ``app``); ``sim_core`` imports no web, queue or database library; and the
modules import each other without a cycle.  Imports inside functions count too: a lazy
import is still a dependency.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYER = {"sim_core": 0, "services": 1, "worker": 2, "app": 2, "dualrotor": 3}
#: packages of the same layer that must not import each other
APART = {("app", "worker"), ("worker", "app")}
#: libraries the numerics never import (pydantic is allowed: it is the scenario format's schema)
NOT_IN_SIM_CORE = ("fastapi", "starlette", "celery", "kombu", "redis", "sqlalchemy", "uvicorn", "httpx")
MAX_LINES = 600


def modules() -> dict[str, Path]:
    out = {}
    for package in LAYER:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


def imported(name: str, path: Path) -> set[str]:
    """Absolute names of the modules ``name`` imports (relative imports resolved)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            out.add(target)
            # `from package import module` imports the module
            out.update(f"{target}.{alias.name}" for alias in node.names)
    return out


MODULES = modules()
GRAPH = {name: {m for m in imported(name, path) if m in MODULES and m != name} for name, path in MODULES.items()}


def test_every_layer_package_is_found():
    assert {name.split(".")[0] for name in MODULES} == set(LAYER)
    assert len(MODULES) > 40


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_go_down_the_layers(name):
    top = name.split(".")[0]
    wrong = []
    for target in imported(name, MODULES[name]):
        other = target.split(".")[0]
        if other in LAYER and (LAYER[other] > LAYER[top] or (top, other) in APART):
            wrong.append(target)
        if top == "sim_core" and other in NOT_IN_SIM_CORE:
            wrong.append(target)
    assert not wrong, f"{name} imports {sorted(wrong)} (layers: sim_core < services < worker, app < dualrotor)"


def test_no_import_cycles():
    state: dict[str, int] = {}          # 1: on the current path, 2: done
    cycles = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(GRAPH[node]):
            if state.get(nxt) == 1:
                cycles.append(path[path.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for name in sorted(GRAPH):
        if name not in state:
            visit(name, [name])
    # a package's __init__ re-exporting its own modules is not a cycle between modules
    real = [c for c in cycles if not all(m == c[0] or m.startswith(c[0] + ".") or c[0].startswith(m + ".")
                                         for m in c)]
    assert not real, "import cycles: " + "; ".join(" -> ".join(c) for c in real)


def test_the_checker_sees_a_wrong_import(tmp_path):
    """The rule above can fail: a sim_core module importing the services is caught."""
    bad = tmp_path / "bad.py"
    bad.write_text("from services.store import get_store\nfrom . import scenario\n")
    assert imported("sim_core.bad", bad) == {"services.store", "services.store.get_store", "sim_core",
                                              "sim_core.scenario"}


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n.split(".")[0] in ("sim_core", "services", "app", "worker")))
def test_modules_are_short(name):
    n = len(MODULES[name].read_text().splitlines())
    assert n <= MAX_LINES, f"{MODULES[name].relative_to(ROOT)} has {n} lines (at most {MAX_LINES})"


def test_importing_the_services_and_the_api_has_no_side_effects():
    """No Celery app is built, no worker module loaded and no thread variable set by
    importing every services module and the API (a fresh interpreter, so nothing is cached)."""
    import subprocess
    import sys

    names = sorted(n for n in MODULES if n.split(".")[0] == "services") + ["app.main"]
    code = ("import os, sys\n"
            "for var in ('OMP_NUM_THREADS', 'NUMBA_NUM_THREADS'): os.environ.pop(var, None)\n"
            f"for name in {names!r}: __import__(name)\n"
            "from services import dispatch\n"
            "print(dispatch._sending_app is None, any(m.split('.')[0] == 'worker' for m in sys.modules),\n"
            "      'OMP_NUM_THREADS' in os.environ, 'NUMBA_NUM_THREADS' in os.environ)\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                         env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "False", "False", "False"]
