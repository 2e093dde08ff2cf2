"""Submitting work: the one path from a validated scenario, sweep or study to store rows and
queued tasks, shared by the API and the tasks themselves, and the service limits a scenario
must keep.

Every function here records the job in the store *before* its message is sent, so a lost
message is recovered from the store (:func:`services.recovery.recover`), and sends a message
only for a job that is not already computed or being computed (the scenario hash decides).
"""

from __future__ import annotations

import itertools
from typing import Any

from sim_core import code_version
from sim_core.scenario import Scenario, ScenarioError, apply_overrides, parse_scenario
from sim_core.stations import OUTPUT_STATIONS, PROFILE_CHANNELS
from sim_core.simulate import planned_steps

from . import dispatch
from .dispatch import BATCH, INTERACTIVE
from .settings import Settings
from .store import QUEUED, Job, Store, Study, Sweep

#: arrays of one result: ``t``, x and y of every output station, force and contacts per rotor,
#: speed and keyphasor per rotor
RESULT_ARRAYS = 1 + 2 * len(OUTPUT_STATIONS) + 4 + len(PROFILE_CHANNELS)


def limit_errors(scenario: Scenario, settings: Settings, prefix: str = "scenario") -> list[tuple[str, str]]:
    """Service limits on one scenario, each error naming the limit's setting."""
    sim = scenario.simulation
    errors = []
    if sim.duration > settings.max_duration:
        errors.append((f"{prefix}.simulation.duration",
                       f"must be <= {settings.max_duration} s (limit DUALROTOR_MAX_DURATION)"))
    samples = (sim.duration - sim.discard) * sim.sample_rate
    if samples > settings.max_samples:
        errors.append((f"{prefix}.simulation.sample_rate",
                       f"keeps {samples:.0f} samples per channel; must be <= {settings.max_samples} "
                       f"(limit DUALROTOR_MAX_SAMPLES; lower sample_rate or duration - discard)"))
    elif samples * RESULT_ARRAYS > settings.max_result_values:
        # the worker holds every array of the run at once, whatever the storage policy keeps
        errors.append((f"{prefix}.simulation.sample_rate",
                       f"keeps {samples:.0f} samples x {RESULT_ARRAYS} arrays = {samples * RESULT_ARRAYS:.0f} "
                       f"values; must be <= {settings.max_result_values} (limit DUALROTOR_MAX_RESULT_VALUES; "
                       "lower sample_rate or duration - discard)"))
    if sim.step is not None:
        errors += step_errors(sim.step, scenario, settings, prefix)
    return errors


def step_errors(step: float, scenario: Scenario, settings: Settings,
                prefix: str = "scenario") -> list[tuple[str, str]]:
    """The work bound: integration steps of the run at ``step`` [s] (an explicit ``simulation.step`` is
    known at once; the automatic one once the worker has the model)."""
    sim = scenario.simulation
    steps = planned_steps(sim.duration, sim.sample_rate, step)
    if steps <= settings.max_steps:
        return []
    return [(f"{prefix}.simulation.step".lstrip("."),
             f"needs {steps:.3g} integration steps (duration / step of {step:.3g} s); "
             f"must be <= {settings.max_steps} (limit DUALROTOR_MAX_STEPS; a larger step or a shorter "
             "duration)")]


def check_steps(step: float, scenario: Scenario, settings: Settings, prefix: str = "scenario") -> None:
    errors = step_errors(step, scenario, settings, prefix)
    if errors:
        raise ScenarioError(errors)


def check_limits(scenario: Scenario, settings: Settings, prefix: str = "scenario") -> None:
    errors = limit_errors(scenario, settings, prefix)
    if errors:
        raise ScenarioError(errors)


def submit_simulation(store: Store, scenario: Scenario, queue: str = INTERACTIVE,
                      storage: dict[str, Any] | None = None) -> tuple[Job, bool]:
    """The job computing ``scenario``: an existing one (any status, keeping its storage
    policy) or a new queued one keeping its result under ``storage`` (services.results).

    A job still waiting on the batch queue is sent again on the interactive queue when
    someone asks for it interactively (the first delivery to arrive runs it).
    """
    return submit_simulations(store, [scenario], queue, storage)[0]


def submit_simulations(store: Store, scenarios: list[Scenario], queue: str = INTERACTIVE,
                       storage: dict[str, Any] | None = None) -> list[tuple[Job, bool]]:
    """:func:`submit_simulation` of many scenarios with one store transaction."""
    version = code_version()
    jobs = store.get_or_create_jobs([(sc.model_dump(mode="json"), sc.content_hash(version)) for sc in scenarios],
                                    queue, storage)
    sent: list[str] = []
    try:
        for job, created in jobs:
            if job.id in sent:
                continue
            if created:
                dispatch.send("simulate", job.id, queue, job.task_id)
                sent.append(job.id)
            elif job.status == QUEUED and queue == INTERACTIVE and job.queue == BATCH:
                dispatch.send("simulate", job.id, INTERACTIVE, store.requeue(job.id, INTERACTIVE))
                sent.append(job.id)
    finally:
        # a job whose message did not go out (broker down) stays unsent; recover() sends it
        if sent:
            store.mark_sent(sent)
    return jobs


# ------------------------------------------------------------------------------ sweeps
def sweep_size(axes: list[dict[str, Any]]) -> int:
    n = 1
    for axis in axes:
        n *= len(axis["values"])
    return n


def sweep_scenarios(base: dict[str, Any], axes: list[dict[str, Any]],
                    settings: Settings | None = None) -> list[tuple[list[Any], Scenario]]:
    """(axis values, validated scenario) of every point, first axis slowest.

    Errors name the axis value that made the scenario invalid (``axes.1.values.3``).
    """
    points = []
    errors: list[tuple[str, str]] = []
    ranges = [range(len(a["values"])) for a in axes]
    for idx in itertools.product(*ranges):
        values = [axes[k]["values"][i] for k, i in enumerate(idx)]
        overrides = {axes[k]["path"]: v for k, v in enumerate(values)}
        try:
            scenario = parse_scenario(apply_overrides(base, overrides))
            if settings is not None:
                check_limits(scenario, settings, prefix="base")
        except ScenarioError as exc:
            where = ", ".join(f"axes.{k}.values.{i}" for k, i in enumerate(idx))
            errors.extend((f"{where} ({path})", msg) for path, msg in exc.errors)
            if len(errors) >= 20:
                break
            continue
        points.append((values, scenario))
    if errors:
        raise ScenarioError(errors)
    return points


def submit_sweep(store: Store, name: str, base: Scenario, axes: list[dict[str, Any]],
                 queue: str = INTERACTIVE, storage: dict[str, Any] | None = None) -> Sweep:
    """Record a sweep and queue the ``sweep`` task that creates one job per point."""
    sweep = store.add_sweep(name, base.model_dump(mode="json"), axes, queue, storage=storage)
    dispatch.send("sweep", sweep.id, queue)
    return sweep


def expand_sweep(store: Store, sweep_id: str) -> int:
    """Create (or find) the job of every point and queue the new ones; idempotent."""
    sweep = store.require(Sweep, sweep_id)
    points = sweep_scenarios(sweep.base, sweep.axes)
    jobs = submit_simulations(store, [scenario for _, scenario in points], sweep.queue, sweep.storage)
    store.add_sweep_points(sweep_id, [(index, values, job.id)
                                      for index, ((values, _), (job, _)) in enumerate(zip(points, jobs))])
    return len(points)


# ------------------------------------------------------------------------------ studies
def submit_study(store: Store, name: str, items: list[dict[str, Any]], storage: dict[str, Any] | None = None
                 ) -> Study:
    """Record a study (items already validated: ``{"kind": "simulation", "scenario": {...}}``
    or ``{"kind": "sweep", "name": ..., "base": {...}, "axes": [...]}``), whose results keep
    ``storage`` (None: full), and queue its expansion on the batch queue."""
    n_items = sum(1 if it["kind"] == "simulation" else sweep_size(it["axes"]) for it in items)
    study = store.add_study(name, {"items": items, "storage": storage}, n_items)
    dispatch.send("study", study.id, BATCH)
    return study


def expand_study(store: Store, study_id: str) -> None:
    study = store.require(Study, study_id)
    if study.expanded:
        return
    items = list(enumerate(study.spec["items"]))
    simulations = [(index, parse_scenario(item["scenario"])) for index, item in items
                   if item["kind"] == "simulation"]
    storage = study.spec.get("storage")
    jobs = submit_simulations(store, [sc for _, sc in simulations], BATCH, storage)
    store.add_study_jobs(study_id, [(index, job.id) for (index, _), (job, _) in zip(simulations, jobs)])
    # a redelivered study task finds the sweeps it already made
    made = {sw.study_index: sw for sw in store.list_sweeps(limit=len(items) + 1, study_id=study_id)[0]}
    for index, item in items:
        if item["kind"] == "sweep":
            sweep = made.get(index) or store.add_sweep(
                item.get("name") or f"{study.name} #{index}", parse_scenario(item["base"]).model_dump(mode="json"),
                item["axes"], BATCH, study_id=study_id, study_index=index, storage=storage)
            expand_sweep(store, sweep.id)
    store.mark_study_expanded(study_id)
