"""A diagnosis run in this process (the benchmarks and tests): calibration, library and
ranking of :mod:`sim_core.diagnosis`, each scenario simulated here by a *runner* (the service
runs the same steps as cached jobs instead: ``services.diagnosis``)."""

from __future__ import annotations

import json
from functools import lru_cache
from typing import Any, Callable, Mapping

from .diagnosis import (CALIBRATION_RUNS, base_scenario, calibration_keys, hypotheses, hypothesis_scenario,
                        imbalance_step, members_of, parse_grid, rank, with_imbalance)
from .scenario import parse_scenario
from .simulate import simulate_and_fingerprint

#: scenario (JSON form) -> its fingerprint, or an ensemble's member fingerprints
Runner = Callable[[dict[str, Any]], Mapping[str, Any] | list[Mapping[str, Any]]]


def run_fingerprint(scenario: Mapping[str, Any]) -> dict[str, Any] | list[dict[str, Any]]:
    """Simulate a scenario (JSON form) and return its fingerprint, or an ensemble's member
    fingerprints (member 1 first), as the service reads them from a job (no cache)."""
    result, fingerprint = simulate_and_fingerprint(parse_scenario(dict(scenario)))
    return result.info.get("member_fingerprints") or fingerprint


def cached_runner(size: int = 512) -> Runner:
    """A runner memoised on the canonical scenario JSON (as the service's job cache is)."""
    @lru_cache(maxsize=size)
    def run(canonical: str) -> dict[str, Any] | list[dict[str, Any]]:
        return run_fingerprint(json.loads(canonical))

    def runner(scenario: Mapping[str, Any]) -> Mapping[str, Any] | list[Mapping[str, Any]]:
        return run(json.dumps(scenario, sort_keys=True, separators=(",", ":")))

    runner.cache_info = run.cache_info  # type: ignore[attr-defined]
    return runner


def calibrate(measured: Mapping[str, Any], base: Mapping[str, Any], runner: Runner,
              runs: int = CALIBRATION_RUNS) -> tuple[tuple[float, float], list[dict[str, Any]]]:
    """Fit (e_L, e_H) with the healthy model; returns it and the calibration history."""
    calibration_keys(measured)
    history: list[tuple[tuple[float, float], Mapping[str, Any]]] = []
    log = []
    for k in range(runs):
        e = imbalance_step(measured, history)
        fp = members_of(runner(with_imbalance(base, *e, name=f"diagnosis calibration {k}")))[0]
        history.append((e, fp))
        log.append({"e_L": e[0], "e_H": e[1]})
    return imbalance_step(measured, history), log


def diagnose(measured: Mapping[str, Any], grid: Mapping[str, Any] | None = None, runner: Runner | None = None,
             simulation: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The whole diagnosis in this process: calibration, library, ranking."""
    runner = runner or cached_runner()
    grid = parse_grid(grid)
    base = base_scenario(measured["omega_L"], measured["omega_H"], simulation)
    e_fit, log = calibrate(measured, base, runner)
    entries = []
    for h in hypotheses(grid):
        entries.append((h, runner(hypothesis_scenario(base, h, e_fit, grid["pedestal"]))))
    out = rank(measured, entries, grid, e_fit)
    out["calibration"] = log
    out["grid"] = grid
    return out
