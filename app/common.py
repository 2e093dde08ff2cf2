"""What the routes share: the store and settings, scenario building from a request, lookups
that answer 404/409, and the conversion of store rows to response dicts."""

from __future__ import annotations

import datetime as dt
import threading
from collections.abc import Iterator
from typing import Annotated, Any, Callable

import numpy as np
from fastapi import Depends, Query, Request, Response
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError

from services.artifacts import get_artifacts
from services.results import ArraysNotStored, read_result, storage_errors
from services.retention import InUse
from services.settings import Settings
from services.store import SUCCEEDED, Job, Result, Store, get_store
from sim_core.presets import preset_dict
from sim_core.result import SimulationResult
from sim_core.scenario import Scenario, ScenarioError, Simulation, apply_overrides, parse_scenario
from sim_core.json_safe import jsonable
from services.submission import limit_errors, sweep_scenarios, sweep_size

from .errors import ApiError, Loc, not_found, scenario_error, validation_error
from .schemas import Axis, ScenarioSource, Status, storage_policy

API = "/api/v1"


def settings_of(request: Request) -> Settings:
    return request.app.state.settings


def store() -> Store:
    return get_store()


#: route parameters: the store, and the paging and status filter of the listings
StoreDep = Annotated[Store, Depends(store)]
StatusFilter = Annotated[Status | None, Query(description="only items with this status", examples=["succeeded"])]
Limit = Annotated[int, Query(ge=1, le=200, description="page size")]
Offset = Annotated[int, Query(ge=0, le=10**9, description="items skipped (newest first)")]


_array_slots: dict[int, threading.BoundedSemaphore] = {}
_array_slots_lock = threading.Lock()


def array_slot(request: Request) -> Iterator[None]:
    """Hold one of DUALROTOR_MAX_ARRAY_ANSWERS slots while an answer is computed from stored
    arrays: one answer's memory is bounded by the limits (one channel of at most
    DUALROTOR_MAX_SAMPLES samples and its FFT), and this bounds how many run at once."""
    limit = settings_of(request).max_array_answers
    with _array_slots_lock:
        slots = _array_slots.setdefault(limit, threading.BoundedSemaphore(limit))
    with slots:
        yield


#: a route that computes from stored arrays waits for a slot (see array_slot)
ArraySlot = Depends(array_slot)


# ------------------------------------------------------------------ scenarios
def _limits(scenario: Scenario, settings: Settings) -> list[tuple[str, str]]:
    return [(path.removeprefix("scenario."), msg) for path, msg in limit_errors(scenario, settings)]


def _limits_of_invalid(data: dict[str, Any] | None, settings: Settings) -> list[tuple[str, str]]:
    """The service limits of a scenario that failed validation, so that one 422 names every
    problem: the limits read only the simulation settings, checked when each of those is
    valid on its own (a broken cross-field rule, type "bound", leaves every value valid)."""
    raw = (data or {}).get("simulation")
    try:
        simulation = Simulation.model_validate(raw, strict=True)
    except ValidationError as exc:
        if any(e["type"] != "bound" for e in exc.errors()):
            return []
        simulation = Simulation.model_construct(**raw)
    return _limits(Scenario.model_construct(simulation=simulation), settings)


def scenario_from(source: ScenarioSource, settings: Settings, base: Loc = ("body",)) -> Scenario:
    """The validated scenario of a request (preset or scenario, then overrides), within the
    service limits; errors are 422 at the request's paths (under ``base``), all in one answer."""
    overrides = source.scenario_overrides
    data = None
    try:
        if source.preset is None and not overrides:
            scenario = source.scenario
        else:
            data = preset_dict(source.preset) if source.preset is not None else source.scenario.model_dump(mode="json")
            data = apply_overrides(data, overrides)
            scenario = parse_scenario(data)
    except ScenarioError as exc:
        invalid = scenario_error(exc, base, source.source, list(overrides)).errors()
        limits = _limits_of_invalid(data, settings)
        if limits:
            invalid = [*invalid, *scenario_error(ScenarioError(limits), base, source.source, list(overrides),
                                                 typ="limit_exceeded").errors()]
        raise RequestValidationError(invalid) from None

    limits = _limits(scenario, settings)
    if limits:
        raise scenario_error(ScenarioError(limits), base, source.source, list(overrides), typ="limit_exceeded")
    return scenario


def checked_sweep(base: Scenario, axes: list[Axis], settings: Settings, loc: Loc) -> tuple[list[dict[str, Any]], int]:
    """(axes as the worker takes them, number of points) of a sweep whose every point is a
    valid scenario within the limits; else 422 at the axis path, at ``axes`` (too many
    points) or at the axis value that made a point invalid."""
    data = base.model_dump(mode="json")
    errors = []
    for k, axis in enumerate(axes):
        try:
            apply_overrides(data, {axis.path: axis.values[0]})
        except ScenarioError as exc:
            errors.extend((loc + ("axes", k, "path"), msg, "value_error") for _, msg in exc.errors)
    if errors:
        raise validation_error(errors)
    plain = [{"path": a.path, "values": list(a.values)} for a in axes]
    n = sweep_size(plain)
    if n > settings.max_sweep_points:
        raise validation_error([(loc + ("axes",), f"{n} points; must be <= {settings.max_sweep_points} "
                                                  "(limit DUALROTOR_MAX_SWEEP_POINTS)", "limit_exceeded")])
    try:
        sweep_scenarios(data, plain, settings)
    except ScenarioError as exc:        # its paths name the axis value: axes.0.values.3 (...)
        raise scenario_error(exc, loc, "scenario") from None
    return plain, n


def preset_or_404(name: str) -> dict[str, Any]:
    try:
        return preset_dict(name)
    except ScenarioError:
        raise not_found("preset", name) from None


# ------------------------------------------------------------------ lookups
def job_or_404(st: Store, job_id: str) -> Job:
    job = st.get_job(job_id)
    if job is None:
        raise not_found("simulation", job_id)
    return job


def result_or_409(st: Store, job_id: str) -> tuple[Job, Result]:
    """The result row (no arrays) of a finished job: 404 for an unknown id, 409 (with the
    status) while the job is not done or when it failed."""
    job = job_or_404(st, job_id)
    if job.status != SUCCEEDED:
        raise ApiError(409, f"simulation {job_id} is {job.status}; its result is not available",
                       status=job.status, progress=job.progress, error=job.error)
    row = st.get_result(job_id, with_arrays=False)
    if row is None:             # succeeded but the result row is missing: not the client's fault
        raise ApiError(409, f"simulation {job_id} has no stored result", status=job.status,
                       progress=job.progress, error=job.error)
    return job, row


def load_result(st: Store, job: Job, row: Result, channels: list[str] | None = None) -> SimulationResult:
    """The stored result with only the listed channels read (all when None); 409 naming the
    recomputation when its storage policy kept no arrays."""
    try:
        return read_result(st, get_artifacts(), job, row, channels)
    except ArraysNotStored as exc:
        raise ApiError(409, f"{exc}; POST {API}/simulations/{job.id}/arrays recomputes its arrays from its "
                            "scenario", storage=row.artifacts["storage"],
                       recompute=f"{API}/simulations/{job.id}/arrays") from None


def storage_of(value: Any, scenarios: list[Scenario]) -> dict[str, Any]:
    """The request's storage policy, checked against each scenario it applies to (422 at
    ``storage.sample_rate`` / ``storage.window`` when a run cannot give what it asks)."""
    policy = storage_policy(value)
    errors: dict[str, str] = {}
    for scenario in scenarios:
        errors.update(storage_errors(policy, scenario.simulation.model_dump(mode="json")))
    if errors:
        raise validation_error([(("body", *path.split(".")), msg, "value_error") for path, msg in errors.items()])
    return policy


def deleted(kind: str, key: str, delete: Callable[..., int | None]) -> Response:
    """204 once ``delete(store, artifacts, key)`` removed the row (None: 404; held: 409)."""
    try:
        if delete(get_store(), get_artifacts(), key) is None:
            raise not_found(kind, key)
    except InUse as exc:
        raise ApiError(409, str(exc)) from None
    return Response(status_code=204)


#: the answers of a DELETE
DELETE_RESPONSES = {204: {"description": "Deleted with its results and stored arrays"},
                    404: {"description": "No such id"},
                    409: {"description": "Held by a sweep, study or diagnosis, or running"}}


class ChannelSpans:
    """Spans of a stored result's ``t`` and ``channels`` for one streamed download, which asks
    for a block of one channel at a time: ``t`` is decoded at once, each channel from the
    artifact store at its first block, and both are kept for the rest of the request (decoding
    per block cost O(blocks x channel length)).  The request holds at most the channels it
    writes, so its memory is bounded by the result's size (DUALROTOR_MAX_RESULT_VALUES), and
    the requests at once by DUALROTOR_MAX_ARRAY_ANSWERS."""

    def __init__(self, st: Store, job: Job, row: Result, channels: list[str]):
        self.result = load_result(st, job, row, channels)      # channels looked up lazily
        self.decoded: dict[str, np.ndarray] = {"t": self.result.t}

    def __call__(self, name: str, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Samples ``start .. stop - 1`` of ``name`` (``t`` or one of the channels)."""
        if name not in self.decoded:
            self.decoded[name] = self.result.channels[name]
        return self.decoded[name][start:stop]


# ------------------------------------------------------------------ conversions
def utc(value: dt.datetime | None) -> dt.datetime | None:
    """Store times are naive UTC; answers carry the zone."""
    return None if value is None else value.replace(tzinfo=dt.timezone.utc)


def job_links(job_id: str) -> dict[str, str]:
    base = f"{API}/simulations/{job_id}"
    return {"self": base, "result": f"{base}/result", "channels": f"{base}/channels",
            "spectrum": f"{base}/spectrum", "full_spectrum": f"{base}/full-spectrum", "orbit": f"{base}/orbit",
            "bode": f"{base}/bode", "polar": f"{base}/polar", "cascade": f"{base}/cascade",
            "full_cascade": f"{base}/full-cascade", "centerline": f"{base}/centerline",
            "download_npz": f"{base}/download?format=npz", "download_csv": f"{base}/download?format=csv",
            "arrays": f"{base}/arrays"}


def job_out(job: Job, detail: bool = False) -> dict[str, Any]:
    out = {"id": job.id, "name": job.name, "status": job.status, "progress": float(job.progress or 0.0),
           "queue": job.queue, "attempts": job.attempts or 0, "worker": job.worker, "error": job.error,
           "scenario_hash": job.scenario_hash, "created_at": utc(job.created_at), "queued_at": utc(job.queued_at),
           "started_at": utc(job.started_at), "heartbeat_at": utc(job.heartbeat_at),
           "finished_at": utc(job.finished_at), "duration_s": job.duration_s, "links": job_links(job.id)}
    if detail:
        out["scenario"] = job.scenario
    return out


def sweep_links(sweep_id: str) -> dict[str, str]:
    base = f"{API}/sweeps/{sweep_id}"
    return {"self": base, "impact_map": f"{base}/impact-map", "waterfall": f"{base}/waterfall",
            "max_displacement": f"{base}/max-displacement"}


def sweep_out(state: dict[str, Any], with_points: bool) -> dict[str, Any]:
    out = {k: v for k, v in state.items() if with_points or k != "points"}
    out["created_at"] = utc(out["created_at"])
    out["links"] = sweep_links(state["id"])
    return jsonable(out)


def page_by_status(rows_page: Callable[[int, int], tuple[list[Any], int]], state: Callable[[Any], dict[str, Any]],
                   status_of: Callable[[Any], str], status: str | None, limit: int, offset: int
                   ) -> tuple[list[dict[str, Any]], int]:
    """A page of sweeps or studies, newest first; with a status filter the status of every
    row is computed (from one counts query, see ``status_of``) before paging."""
    if status is None:
        rows, total = rows_page(limit, offset)
    else:
        everything, _ = rows_page(10**9, 0)
        matching = [row for row in everything if status_of(row) == status]
        rows, total = matching[offset:offset + limit], len(matching)
    return [state(row) for row in rows], total


def study_out(state: dict[str, Any], with_jobs: bool) -> dict[str, Any]:
    out = {k: v for k, v in state.items() if with_jobs or k not in ("jobs", "sweeps", "flagged")}
    out["created_at"] = utc(out["created_at"])
    out["links"] = {"self": f"{API}/studies/{state['id']}"}
    return out


def channel_points(max_points: int | None, settings: Settings, default: int = 2000) -> int:
    """Points per channel of one answer: ``max_points``, else ``default``, within the limit."""
    if max_points is None:
        return min(default, settings.max_channel_points)
    if max_points > settings.max_channel_points:
        raise validation_error([(("query", "max_points"), f"must be <= {settings.max_channel_points} "
                                 "(limit DUALROTOR_MAX_CHANNEL_POINTS)", "limit_exceeded")])
    return max_points
