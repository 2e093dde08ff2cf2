"""Request and response models of ``/measurements`` and ``/diagnoses`` (the patterns of
:mod:`app.schemas`: requests refuse unknown fields and NaN/Infinity, SI units, every numeric
response field names its unit)."""

from __future__ import annotations

import datetime as dt
from typing import Annotated, Any, Literal

from fastapi import Path as FastApiPath
from pydantic import BaseModel, Field, field_validator

from .schemas import FingerprintValue, Page, RequestModel, ValidityWarning

MeasurementId = Annotated[str, FastApiPath(description="measurement id", examples=["5e1d" * 8])]
DiagnosisId = Annotated[str, FastApiPath(description="diagnosis id", examples=["d1a9" * 8])]
GapMode = Literal["refuse", "drop"]
OffsetMode = Literal["absolute", "ac"]
SpeedMode = Literal["constant", "varying"]
Family = Literal["healthy", "loose", "rub", "loose_rub"]


class MeasurementOptions(RequestModel):
    """How to read an upload (the same fields as the multipart form or the query)."""

    name: str = Field("measurement", min_length=1, max_length=200, description="free label")
    omega_L: float | None = Field(None, description="constant LP speed [rad/s] (or an omega_L column)")
    omega_H: float | None = Field(None, description="constant HP speed [rad/s] (or an omega_H column)")
    units: dict[str, str] = Field(default_factory=dict, max_length=64,
                                  description="column -> unit (m, mm, um; rad/s, rpm, Hz; s, ms) where the "
                                              "header gives none")
    channel_map: dict[str, str | None] = Field(default_factory=dict, max_length=64,
                                               description="user column -> model channel ('{station}.x'), "
                                                           "or null to ignore the column")
    gaps: GapMode = Field("refuse", description="empty/NaN cells: refuse the upload, or drop those channels")
    offsets: OffsetMode = Field("absolute", description="'ac': the probes' means are not offsets")
    speed: SpeedMode = Field("constant", description="'constant': keep the longest constant-speed segment of the "
                                                     "speed columns; 'varying': a run-up or coast-down, kept whole "
                                                     "with its speed (omega_L/omega_H) and keyphasor "
                                                     "(keyphasor_L/keyphasor_H) columns as channels")


class MeasurementJson(MeasurementOptions):
    """A measurement as JSON: arrays (SI units unless ``units``), or the text of a CSV file."""

    t: list[float] | None = Field(None, description="sample times [s] (with channels)")
    channels: dict[str, list[float | None]] | None = Field(
        None, max_length=40, description="channel -> samples (null = a gap), as long as t")
    csv: str | None = Field(None, description="the text of a CSV file instead of t/channels")


class MeasurementSummary(BaseModel):
    id: str
    name: str
    created_at: dt.datetime
    omega_L: float = Field(..., description="LP speed of the analysed segment [rad/s]")
    omega_H: float = Field(..., description="HP speed [rad/s]")
    sample_rate: float = Field(..., description="[Hz]")
    n_samples: int = Field(..., description="samples per channel kept (the constant-speed segment)")
    duration_s: float = Field(..., description="[s]")
    channels: list[str]
    size_bytes: int
    source: dict[str, Any] = Field(..., description="format, file name, units, speed source, segment, warnings")
    links: dict[str, str]


class MeasurementOut(MeasurementSummary):
    warnings: list[str]
    fingerprint: dict[str, FingerprintValue] = Field(
        ..., description="the fingerprint of a simulation result; None where a channel was not measured")


class MeasurementList(Page):
    items: list[MeasurementSummary]


class DiagnosisRequest(RequestModel):
    measurement_id: str = Field(..., min_length=1, max_length=64)
    grid: dict[str, Any] | None = Field(
        None, description="library grid (sim_core.diagnosis.DEFAULT_GRID replaced entry by entry): families, "
                          "pedestal, loose {k_p1_ratio, delta_1 [m]}, rub {gap [m]}, loose_rub {...}",
        examples=[{"rub": {"gap": [1.2e-5, 2e-5, 3e-5]}}])
    simulation: dict[str, float] | None = Field(
        None, description="library simulation settings: duration, discard [s], sample_rate [Hz] "
                          "(default 1.0, 0.3, 10000)", examples=[{"duration": 1.0}])


class RunupSimulationRequest(RequestModel):
    diagnosis_id: str = Field(..., min_length=1, max_length=64, description=(
        "a diagnosis with a finished ranking; of this machine, typically of a constant-speed segment"))
    candidate: int = Field(1, ge=1, description="rank of the candidate to simulate (1 = the best match) [-]")

    @field_validator("candidate", mode="before")
    @classmethod
    def _whole_float(cls, value: Any) -> Any:
        # JSON Schema's "integer" includes 2.0; the strict model would refuse it
        return int(value) if isinstance(value, float) and value.is_integer() else value


class RankedHypothesis(BaseModel):
    rank: int
    family: Family = Field(..., description="the family asked for")
    effective_family: Family = Field(..., description="what the simulation shows (a rub that never touches "
                                                      "counts as healthy/loose)")
    label: str
    params: dict[str, float] = Field(..., description="severity: k_p1_ratio [-], delta_1 [m], gap [m]")
    distance: float = Field(..., description="D, 0 = identical fingerprints: the mean over the hypothesis' "
                                             "ensemble members (sim_core.diagnosis) [-]")
    distance_sd: float = Field(0.0, description="standard deviation of D over the members [-]")
    members: int = Field(1, description="ensemble members of the hypothesis' simulation [-]")
    group_loss: dict[str, float]
    rub_rotor: str | None
    job_id: str | None
    status: str
    warnings: list[ValidityWarning] = Field([], description="validity warnings of this hypothesis' simulation: "
                                                            "a flagged best match is outside the model's validity")
    links: dict[str, str] = Field(default_factory=dict)


class Ranking(BaseModel):
    n_hypotheses: int
    n_finished: int
    families_waiting: list[Family] = Field(default_factory=list, description=(
        "families of the library without a finished simulation yet: until every family has one, the first "
        "family is only the first computed and its confidence means nothing"))
    family: Family | None = None
    confidence: float | None = Field(None, description="probability of the first family [-]")
    distinguishable: bool | None = Field(None, description="false: another family is within the margin")
    indistinguishable_from: list[str]
    margin: float
    temperature: float
    imbalance: dict[str, float] | None = Field(None, description="fitted e_L, e_H and the rub hypotheses' [m]")
    families: dict[str, dict[str, Any]]
    best: RankedHypothesis | None
    runner_up: RankedHypothesis | None = None
    ranking: list[RankedHypothesis]
    deciding_features: list[dict[str, Any]] = Field(..., description="features separating the best from the "
                                                                     "runner-up of another family, largest first")
    severity: dict[str, Any] | None


class DiagnosisOut(BaseModel):
    id: str
    measurement_id: str
    study_id: str | None
    status: Literal["queued", "running", "succeeded", "failed"]
    stage: Literal["calibrating", "library", "failed"]
    progress: float
    error: str | None
    created_at: dt.datetime
    updated_at: dt.datetime
    spec: dict[str, Any]
    calibration: list[dict[str, Any]] = Field(..., description="healthy runs fitting the imbalance: e_L, e_H [m], "
                                                               "job_id, status")
    n_hypotheses: int
    ranking: Ranking | None
    failed_hypotheses: list[dict[str, Any]] = Field(default_factory=list)
    overlay: dict[str, Any] | None = Field(None, description="URLs of the measured and the best-matching "
                                                             "simulated orbit and spectrum")
    links: dict[str, str]


class DiagnosisList(Page):
    items: list[DiagnosisOut]
