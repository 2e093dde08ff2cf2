"""Answers of a sweep's aggregates (impact map, waterfall, max displacement): the finished points
with their warnings and ensemble size, the plotted values, and for ensemble runs their spread."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field

from .schemas import AxisOut, AxisValue, Number, Spread, ValidityWarning


class PointRef(BaseModel):
    index: int
    values: list[AxisValue]
    job_id: str
    warnings: list[ValidityWarning] = Field([], description="validity warnings of the point's result")
    ensemble_size: int = Field(1, description="members of the point's run (simulation.ensemble.size)")


#: per plotted series, one entry per finished point: the spread over the point's ensemble
#: members, None where the point ran one member (or the value is undefined for a member)
SpreadSeries = list[Spread | None]


class _SweepAggregate(BaseModel):
    id: str
    axes: list[AxisOut]
    n_points: int
    n_finished: int
    points: list[PointRef] = Field(..., description="the finished points, in sweep order")


class ImpactMapOut(_SweepAggregate):
    units: dict[str, str]
    rms_force_N: dict[str, list[Number]] = Field(..., description="rotor L/H -> RMS force per finished point [N]")
    contact_fraction: dict[str, list[Number]]
    peak_force_N: dict[str, list[Number]] = Field(..., description="rotor L/H -> peak force per finished point [N]")
    rub_class: dict[str, list[str]]
    spread: dict[str, dict[str, SpreadSeries]] = Field(
        ..., description="quantity (rms_force_N, contact_fraction, peak_force_N) -> rotor L/H -> per finished "
                         "point the mean, std, min and max over its ensemble members (None: one member); the "
                         "plotted value is the point's fingerprint (member 1)")
    grid: dict[str, dict[str, list[list[float | str | None]]]] | None = Field(
        None, description="2-axis sweeps: quantity -> rotor -> [axis-1 index][axis-2 index], None if not done")


class WaterfallOut(_SweepAggregate):
    channel: str
    unit: str
    window: str | None
    frequency_hz: list[float]
    amplitude: list[list[float]] = Field(..., description="[point][frequency]")


class MaxDisplacementOut(_SweepAggregate):
    direction: Literal["x", "y"]
    unit: str
    values: dict[str, list[Number]] = Field(..., description="station -> max |displacement| per point [m]")
    spread: dict[str, SpreadSeries] = Field(
        ..., description="station -> per finished point the mean, std, min and max of max |displacement| over "
                         "its ensemble members [m] (None: one member)")
