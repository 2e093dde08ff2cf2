"""Request and response models of the API.

Requests embed the scenario format itself (:class:`sim_core.scenario.Scenario`, bounds and
units in every field's description), refuse unknown fields and NaN/Infinity.  A scenario is
given in full (``scenario``) or as a preset plus dotted-path ``overrides`` (the paths of the
CLI's ``--set``).  Units are SI; every numeric response field names its unit.
"""

from __future__ import annotations

import datetime as dt
import re
from typing import Annotated, Any, Literal

from fastapi import Path as FastApiPath
from pydantic import BaseModel, ConfigDict, Field, StringConstraints, field_validator, model_validator
from pydantic_core import PydanticCustomError

from sim_core.presets import preset_names
from sim_core.scenario import Scenario
from sim_core.signatures import STATIONS

from .schemas_runup import KeyphasorMarks
from .schemas_storage import RequestModel, StorageField, StorageSpec, storage_policy

Status = Literal["queued", "running", "succeeded", "failed"]
Queue = Literal["interactive", "batch"]
PresetName = Literal[tuple(preset_names())]  # type: ignore[valid-type]
Station = Literal[STATIONS]  # type: ignore[valid-type]
#: every channel of a result: ``{station}.{x|y}`` [m], ``rub_{L|H}.force`` [N] and ``.contacts`` [-]
CHANNELS = tuple(f"{s}.{d}" for s in STATIONS for d in ("x", "y")) + tuple(
    f"rub_{r}.{q}" for r in ("L", "H") for q in ("force", "contacts"))
Channel = Literal[CHANNELS]  # type: ignore[valid-type]
_ONE_CHANNEL = "(?:" + "|".join(re.escape(c) for c in CHANNELS) + ")"
#: a comma-separated list of channel names
CHANNEL_LIST_PATTERN = f"^{_ONE_CHANNEL}(?:,{_ONE_CHANNEL})*$"
Number = float | None
JobId = Annotated[str, FastApiPath(description="simulation (job) id", examples=["3f2a9c0d5b6e4f718293a4b5c6d7e8f9"])]
SweepId = Annotated[str, FastApiPath(description="sweep id", examples=["8d1e2f3a4b5c6d7e8f9a0b1c2d3e4f50"])]
StudyId = Annotated[str, FastApiPath(description="study id", examples=["c0ffee00c0ffee00c0ffee00c0ffee00"])]
DottedPath = Annotated[str, StringConstraints(min_length=1, max_length=200,
                                              pattern=r"^[A-Za-z0-9_]+(\.[A-Za-z0-9_]+)*$")]
AxisValue = bool | int | float | str | None


# ====================================================================== requests
class ScenarioSource(RequestModel):
    """At most one of ``scenario`` or ``preset`` (neither: the preset ``paper``, as the
    command line), plus optional ``overrides``."""

    model_config = ConfigDict(json_schema_extra={"not": {"required": ["scenario", "preset"]}})

    scenario: Scenario | None = Field(None, description="a full scenario (GET /api/v1/presets/{name} gives one)")
    preset: PresetName | None = Field(None, description="start from this preset (GET /api/v1/presets); "
                                      "'paper' when neither this nor scenario is given")
    overrides: dict[DottedPath, Any] = Field(
        default_factory=dict, max_length=500,
        description="dotted scenario paths and their values, e.g. {\"operating.omega_L\": 250}; "
                    "applied to the preset or scenario, then the whole scenario is validated")

    @field_validator("scenario", mode="wrap")
    @classmethod
    def _strict_types(cls, value: Any, handler: Any) -> Any:
        """JSON types as the schema states them: no 0 for false, no "1.5" for 1.5."""
        return Scenario.model_validate(value, strict=True) if isinstance(value, dict) else handler(value)

    @model_validator(mode="before")
    @classmethod
    def _one_source(cls, data: Any) -> Any:
        """Before the fields, so that a scenario given with a preset is named as such at the
        body, not as the scenario's own missing fields; as the schema's "not": both keys are
        refused even as null, and neither means the preset ``paper``, as the command line."""
        if isinstance(data, dict):
            if {"scenario", "preset"} <= data.keys():
                raise PydanticCustomError("one_source", "give exactly one of preset and scenario, not both")
            if data.get("scenario") is None and data.get("preset") is None:
                data = {**data, "preset": "paper"}
        return data

    @property
    def source(self) -> Literal["preset", "scenario"]:
        return "preset" if self.preset is not None else "scenario"

    @property
    def scenario_overrides(self) -> dict[str, Any]:
        """Every dotted-path change the request makes to its preset or scenario."""
        return dict(self.overrides)


class NamedSimulation(ScenarioSource):
    """A simulation with an optional top-level ``name``: the scenario's ``name`` (as the
    override ``name`` would set it), stored as the job's name and returned with it."""

    name: Annotated[str, StringConstraints(min_length=1, max_length=200)] | None = Field(
        None, description="free label of the simulation: sets the scenario's `name` (which is part of the "
                          "scenario, so two names are two jobs)")

    @model_validator(mode="after")
    def _name_once(self) -> "NamedSimulation":
        if self.name is not None and "name" in self.overrides:
            raise PydanticCustomError("name_twice", "give the name once: as 'name' or as overrides.name")
        return self

    @property
    def scenario_overrides(self) -> dict[str, Any]:
        return {**self.overrides, "name": self.name} if self.name is not None else dict(self.overrides)


class SimulationRequest(NamedSimulation):
    queue: Queue = Field("interactive", description="'interactive' (people waiting) or 'batch' (overnight)")
    storage: StorageField = "full"


class RecomputeRequest(RequestModel):
    storage: StorageField = "full"


class Axis(RequestModel):
    path: DottedPath = Field(..., description="dotted scenario path swept, e.g. operating.omega_L")
    values: list[AxisValue] = Field(..., min_length=1, description="values of the path, in the path's unit")


class _SweepFields(RequestModel):
    axes: list[Axis] = Field(..., min_length=1, max_length=2,
                             description="one or two axes; points are every combination, the first axis slowest")

    @model_validator(mode="after")
    def _distinct_paths(self) -> "_SweepFields":
        if len({a.path for a in self.axes}) != len(self.axes):
            raise ValueError("the axes must sweep different paths")
        return self


class SweepRequest(ScenarioSource, _SweepFields):
    name: Annotated[str, StringConstraints(max_length=200)] = Field("sweep", description="free label")
    queue: Queue = Field("interactive", description="queue of the sweep's simulations")
    storage: StorageField = "full"


class StudySimulation(NamedSimulation):
    kind: Literal["simulation"]


class StudySweep(ScenarioSource, _SweepFields):
    kind: Literal["sweep"]
    name: Annotated[str, StringConstraints(max_length=200)] | None = Field(None, description="free label")


StudyItem = Annotated[StudySimulation | StudySweep, Field(discriminator="kind")]


class StudyRequest(RequestModel):
    name: Annotated[str, StringConstraints(min_length=1, max_length=200)] = Field(..., description="free label")
    items: list[StudyItem] = Field(..., min_length=1,
                                   description="simulations and sweeps; all run on the batch queue")
    storage: StorageField = Field("fingerprint", description="what its results keep (default 'fingerprint': "
                                  "a study is read as a table of features; any point's arrays are recomputed on "
                                  "demand, POST /api/v1/simulations/{id}/arrays)")


class ModesRequest(ScenarioSource):
    n_modes: int = Field(12, ge=1, le=50, description="modes reported, lowest first [-]")


class CampbellRequest(ScenarioSource):
    eta: float = Field(1.2, ge=-10.0, le=10.0, description="speed ratio omega_H/omega_L along the diagram [-]")
    max_speed: float = Field(600.0, gt=0.0, le=5000.0, description="highest LP speed omega_L [rad/s]")
    n_speeds: int = Field(60, ge=2, le=1000, description="speed points from 0 to max_speed "
                                                         "(at most DUALROTOR_MAX_CAMPBELL_SPEEDS) [-]")
    n_modes: int = Field(10, ge=1, le=30, description="modes tracked [-]")


# ====================================================================== responses
class Page(BaseModel):
    total: int = Field(..., description="items matching the filter")
    limit: int
    offset: int


class HealthPart(BaseModel):
    status: Literal["ok", "error", "timeout", "unknown"]
    detail: str | None = None
    latency_ms: float | None = Field(None, description="time the check took [ms]")


class WorkerSupervisionOut(BaseModel):
    pid: int | None = Field(None, description="the worker's main process")
    running: bool
    restarts: int = Field(..., description="times the worker was started again after it died")
    last_exit_code: int | None = Field(None, description="exit code of the last death (negative: the signal)")
    last_exit_s_ago: float | None = Field(None, description="time since that death [s]")
    next_start_in_s: float | None = Field(None, description="backoff before the next start [s]")


class WorkersPart(HealthPart):
    count: int | None = Field(None, description="workers found (None when unknown)")
    processes: int | None = Field(None, description="pool processes of those workers, each running one task at "
                                  "a time (None when unknown)")
    names: list[str] = []
    method: str = Field(..., description="how workers were counted")
    supervisor: WorkerSupervisionOut | None = Field(None, description="the worker `dualrotor serve` started and "
                                                    "restarts when it dies (absent with --no-worker)")


class HealthBrief(BaseModel):
    """The health answer to a request without a valid token, when the server sets tokens."""

    status: Literal["ok", "degraded"]
    auth: bool = Field(..., description="whether bearer tokens are required (a valid one shows the details)")


class HealthOut(BaseModel):
    status: Literal["ok", "degraded"]
    checked_s_ago: float | None = Field(None, description="age of the background check answered [s]")
    version: str
    deployment: Literal["embedded", "redis"]
    auth: bool = Field(..., description="whether bearer tokens are required")
    api: HealthPart
    database: HealthPart
    broker: HealthPart
    workers: WorkersPart


class PresetSummary(BaseModel):
    name: str
    description: str
    overrides: dict[str, Any] = Field(..., description="the preset as dotted-path changes of 'paper'")


class PresetList(BaseModel):
    items: list[PresetSummary]


class PresetOut(PresetSummary):
    scenario: Scenario


class StationOut(BaseModel):
    name: Station
    kind: Literal["disc", "bearing_ring", "pedestal", "casing"]
    channels: list[str] = Field(..., description="its displacement channels [m]: x (vertical), y (lateral)")


class StationList(BaseModel):
    items: list[StationOut]


class JobOut(BaseModel):
    id: str
    name: str
    status: Status
    progress: float = Field(..., ge=0.0, le=1.0, description="share of the simulation done [-]")
    queue: str
    attempts: int
    worker: str | None
    error: str | None
    scenario_hash: str
    created_at: dt.datetime
    queued_at: dt.datetime | None
    started_at: dt.datetime | None
    heartbeat_at: dt.datetime | None
    finished_at: dt.datetime | None
    duration_s: float | None = Field(..., description="wall time of the simulation [s]")
    links: dict[str, str] = Field(..., description="URLs of this job's endpoints")


class JobDetail(JobOut):
    scenario: dict[str, Any] = Field(..., description="the validated scenario the job computes")


class SubmittedJob(JobDetail):
    cached: bool = Field(..., description="true: this scenario had been submitted before; its job is returned")


class JobList(Page):
    items: list[JobOut]


class Spread(BaseModel):
    """A number over the members of an ensemble run (simulation.ensemble), in the number's unit."""

    mean: float
    std: float = Field(..., description="population standard deviation over the members")
    min: float
    max: float


class TextSpread(BaseModel):
    """A text value (label, class, whirl) over the members of an ensemble run."""

    mode: str | None = Field(..., description="the most common value")
    values: list[str | None] = Field(..., description="the distinct values the members gave")


class FingerprintValue(BaseModel):
    value: float | str | None = Field(..., description="the value of member 1 (the unperturbed run)")
    unit: str
    description: str
    spread: Spread | TextSpread | None = Field(
        None, description="over the members when simulation.ensemble.size > 1 (None: one member, or a member "
                          "without a value)")


class ChannelSummary(BaseModel):
    peak: float
    rms: float
    unit: str


class RubSummary(BaseModel):
    rms_force_N: float | None = Field(None, description="RMS blade-casing force over the kept window [N] "
                                                        "(robust; None in results stored before it was reported)")
    contact_fraction: float = Field(..., description="share of samples with >= 1 blade in contact [-]")
    peak_force_N: float = Field(..., description="peak blade-casing force [N] (moves with the contact onsets)")


class ValidityWarning(BaseModel):
    code: str = Field(..., description="contact_law_exceeded, not_stationary, dry_whirl, speed_varies, multistable, "
                                       "step_not_converged, step_reduced (docs/model.md, 'Validity warnings')")
    message: str
    time_s: float | None = Field(None, description="when it was seen [s]; None if it concerns the whole window")
    channel: str | None = Field(None, description="the channel it was seen in, if one")


class ResultSummary(BaseModel):
    scenario: str | None
    channels: dict[str, ChannelSummary]
    rub: dict[str, RubSummary]
    wall_time_s: float | None
    steps: int | None
    step_s: float | None
    method: str | None
    transient: dict[str, Any] | None
    reduction: dict[str, Any] | None
    ensemble_size: int = Field(1, description="members of the run (simulation.ensemble.size)")
    step_check: dict[str, Any] | None = Field(
        None, description="with simulation.check_step: how every fingerprint value moved at half the step "
                          "(differences, worst key, the values beyond the tolerance); None without")
    warnings: list[ValidityWarning] = Field(
        [], description="why this succeeded result is doubtful (empty: no validity check failed)")


class ResultOut(BaseModel):
    id: str
    status: Status
    size_bytes: int = Field(..., description="size of the stored arrays [bytes]")
    storage: dict[str, Any] = Field(..., description="what the result keeps: its policy ('full', 'decimated' with "
                                    "the kept sample_rate [Hz] and window [s], 'fingerprint') and whether its "
                                    "arrays are stored (`arrays`)")
    summary: ResultSummary
    fingerprint: dict[str, FingerprintValue]


class ChannelData(BaseModel):
    unit: str
    values: list[Number]


class ChannelsOut(BaseModel):
    id: str
    sample_rate: float = Field(..., description="[Hz]")
    n_samples: int = Field(..., description="samples per channel in the result")
    downsampled: bool
    bucket_size: int = Field(..., description="samples per bucket; each bucket gives its min and max, in the "
                                               "order they occur, at its first and last time (1 = raw)")
    t: list[float] = Field(..., description="[s]")
    channels: dict[str, ChannelData]
    keyphasor: dict[str, KeyphasorMarks | None] = Field(..., description="per rotor LP/HP: its keyphasor events")


class PeakOut(BaseModel):
    frequency_hz: float
    omega: float = Field(..., description="[rad/s]")
    amplitude: float
    label: str
    m: int | None
    n: int | None
    line_omega: float | None
    deviation: float | None
    tolerance: float
    floor_margin_db: float | None = Field(..., description="[dB] above the noise floor (running median of the "
                                          "spectrum) at the peak; a line's name needs 15 dB, 6 dB more per order "
                                          "beyond 2, else the peak is named by its frequency")


class SpectrumOut(BaseModel):
    id: str
    channel: str
    unit: str
    window: str
    sample_rate: float
    n_samples: int
    mean: float
    omega_L: float
    omega_H: float
    downsampled: bool = Field(..., description="bins merged by peak hold (max per bucket)")
    frequency_hz: list[float]
    amplitude: list[float]
    peaks: list[PeakOut]
    noise_floor: float
    amplitude_threshold: float


class FullSpectrumOut(BaseModel):
    id: str
    station: str
    unit: str
    window: str
    sample_rate: float
    n_samples: int
    downsampled: bool
    frequency_hz: list[float] = Field(..., description="two-sided [Hz]: > 0 forward whirl, < 0 backward")
    amplitude: list[float]
    mean_x: float
    mean_y: float
    forward_share: float | None
    backward_share: float | None


class OrbitOut(BaseModel):
    id: str
    station: str
    filter: Literal["raw", "1X_L", "1X_H"]
    unit: str
    n_samples: int = Field(..., description="points returned (the latest samples of the record)")
    t_start: float = Field(..., description="time of the first point returned [s]")
    x: list[float]
    y: list[float]
    major: float
    minor: float
    inclination: float = Field(..., description="[rad]")
    whirl: str
    whirl_vs_rotor: str | None
    forward_radius: float | None
    backward_radius: float | None
    omega: float | None = Field(..., description="signed speed of the filter rotor [rad/s]")
    keyphasor: dict[str, KeyphasorMarks | None] = Field(..., description="per rotor LP/HP: events and dots")


class AxisOut(BaseModel):
    path: str
    values: list[AxisValue]


class SweepPointOut(BaseModel):
    index: int
    values: list[AxisValue]
    job_id: str
    status: Status
    progress: float
    error: str | None


class SweepSummary(BaseModel):
    id: str
    name: str
    status: Status
    error: str | None
    created_at: dt.datetime
    study_id: str | None
    queue: str
    axes: list[AxisOut]
    n_points: int
    counts: dict[str, int]
    progress: float
    links: dict[str, str]


class SweepOut(SweepSummary):
    points: list[SweepPointOut]


class SweepList(Page):
    items: list[SweepSummary]


class StudySummary(BaseModel):
    id: str
    name: str
    status: Status
    error: str | None
    created_at: dt.datetime
    n_items: int = Field(..., description="simulations plus sweep points submitted")
    n_jobs: int = Field(..., description="jobs created so far (equal scenarios share a job)")
    counts: dict[str, int]
    progress: float
    links: dict[str, str]


class StudyOut(StudySummary):
    sweeps: list[str]
    jobs: list[str]
    flagged: dict[str, list[ValidityWarning]] = Field(
        {}, description="job id -> validity warnings, for each finished job that has any")


class StudyList(Page):
    items: list[StudySummary]


class ModeOut(BaseModel):
    frequency_hz: float
    frequency_rad_s: float
    damping_ratio: float
    log_decrement: float
    whirl: str
    forward_share: float
    energy_share: dict[str, float]
    dominant: str


class ModesOut(BaseModel):
    speeds: dict[str, float] = Field(..., description="LP and HP speeds [rad/s]")
    modes: list[ModeOut]
    highest_frequency_hz: float


class CriticalSpeedOut(BaseModel):
    omega_L: float
    omega_H: float
    frequency_hz: float
    excitation: str
    mode_index: int
    whirl: str


class CampbellOut(BaseModel):
    eta: float
    omega_L: list[float] = Field(..., description="[rad/s]")
    frequencies_hz: list[list[Number]] = Field(..., description="[speed][mode]; None where a mode is missing")
    whirl: list[list[str]]
    excitation_hz: dict[str, list[float]]
    critical_speeds: list[CriticalSpeedOut]
    reduction_cutoff_hz: float


class CompareKey(BaseModel):
    key: str
    unit: str
    description: str
    values: list[float | str | None] = Field(..., description="one per id, in the order asked")
    differs: bool


class CompareOut(BaseModel):
    ids: list[str]
    names: list[str]
    kinds: list[Literal["simulation", "measurement"]] = Field(
        ..., description="what each id is: a simulation result or an uploaded measurement")
    rtol: float
    atol: float
    keys: list[CompareKey]
    differing: list[str]


class ErrorOut(BaseModel):
    detail: Any


class TableColumn(BaseModel):
    name: str = Field(..., description="column name: a dotted scenario path for a parameter, a fingerprint key")
    unit: str = Field(..., description="SI unit ('-' when none)")
    description: str
    type: Literal["text", "number", "integer", "boolean", "text_list"]
    group: Literal["point", "parameter", "fingerprint"] = Field(
        ..., description="point: ids, status, warnings, fault family; parameter: a swept scenario value; "
                         "fingerprint: a signature of the result")


class TableOut(BaseModel):
    id: str
    kind: Literal["study", "sweep"]
    columns: list[TableColumn]
    total: int = Field(..., description="rows in the whole table")
    limit: int
    offset: int
    rows: list[dict[str, Any]] = Field(..., description=(
        "column name -> value (null when none); with the `spread` query also `spread`: fingerprint key -> "
        "{mean, std, min, max} over the point's ensemble members (null for one member)"))
