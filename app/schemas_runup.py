"""Response models of the run-up answers of simulations and measurements: Bode and polar,
cascade, full cascade and shaft centreline, and the keyphasor marks of the channels and orbit
answers.  Every list is one value per window (or revolution group) unless it says otherwise;
every field names its unit."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, Field


Rotor = Literal["LP", "HP"]
Number = float | None


class KeyphasorSource(BaseModel):
    source: Literal["speed channel", "keyphasor channel", "constant speed"] = Field(
        ..., description="where the events came from: the speed channel integrated, the keyphasor pulses, or the "
                         "record's constant speed")
    phase_reference: str = Field(..., description="what phase 0 means for this record")


class KeyphasorMarks(KeyphasorSource):
    times_s: list[float] = Field(..., description="keyphasor event times inside the answer's span [s]")
    truncated: bool = Field(..., description="more events than the answer's point limit: the first ones are given")
    x: list[float] | None = Field(None, description="orbit answer: x at each event [m] (the keyphasor dots)")
    y: list[float] | None = Field(None, description="orbit answer: y at each event [m]")


class SpeedAxis(BaseModel):
    time_s: list[float] = Field(..., description="centre of each window [s]")
    speed_rad_s: list[float] = Field(..., description="mean speed of the reference rotor over each window [rad/s]")
    speed_rpm: list[float] = Field(..., description="the same speed [rpm]")


class BodeOut(SpeedAxis):
    id: str
    plot: Literal["bode", "polar"] = Field(..., description="the route answered; both carry the same vectors")
    channel: str
    rotor: Rotor = Field(..., description="reference rotor of the keyphasor and of the order")
    order: float = Field(..., description="n of nX [-]")
    unit: str = Field(..., description="unit of the channel (m for displacements)")
    revolutions_per_window: int = Field(..., description="whole revolutions per vector")
    n_points: int
    amplitude: list[float] = Field(..., description="amplitude of the order [channel unit, peak] (m peak)")
    amplitude_um_pk_pk: list[float] | None = Field(..., description="[um pk-pk] (displacement channels only)")
    amplitude_mils_pk_pk: list[float] | None = Field(..., description="[mils pk-pk] (1 mil = 25.4 um)")
    phase_lag_deg: list[float] = Field(..., description="[deg], see phase_convention")
    phase_convention: str
    keyphasor: KeyphasorSource
    units: dict[str, str] = Field(..., description="unit of every list")
    note: str | None = Field(None, description="what limits the answer's reading, when something does")


class CascadeOut(SpeedAxis):
    id: str
    channel: str | None = Field(None, description="cascade: the channel")
    station: str | None = Field(None, description="full cascade: the station of x + i y")
    rotor: Rotor
    axis: Literal["hz", "order"]
    unit: str = Field(..., description="unit of the amplitudes: channel unit, peak (cascade) or whirl radius in "
                                       "m (full cascade)")
    window: str = Field(..., description="FFT window")
    window_s: float = Field(..., description="length of each window [s]")
    n_samples_per_window: int
    n_windows: int
    downsampled: bool = Field(..., description="bins merged by peak hold (max per bucket), the same for every row")
    frequency_hz: list[float] | None = Field(..., description="axis=hz: bin frequencies [Hz] (full cascade: "
                                                              "two-sided, > 0 forward whirl, < 0 backward)")
    order: list[float] | None = Field(..., description="axis=order: bins in orders of the rotor [-] (full "
                                                       "cascade: two-sided)")
    amplitude: list[list[float]] = Field(..., description="one row per window, one value per bin [unit]")
    forward_share: list[Number] | None = Field(None, description="full cascade: share of each window's non-DC "
                                                                "energy whirling forward [-]")
    backward_share: list[Number] | None = Field(None, description="full cascade: backward share [-]")
    keyphasor: KeyphasorSource
    units: dict[str, str]


class CenterlineOut(BaseModel):
    id: str
    station: str
    rotor: Rotor
    revolutions_per_point: int
    n_points: int
    time_s: list[float] = Field(..., description="centre of each group of revolutions [s]")
    speed_rad_s: list[float] = Field(..., description="[rad/s]")
    speed_rpm: list[float] = Field(..., description="[rpm]")
    x_m: list[float] = Field(..., description="mean x over each group [m] (x is vertical)")
    y_m: list[float] = Field(..., description="mean y [m]")
    x_um: list[float] = Field(..., description="mean x [um]")
    y_um: list[float] = Field(..., description="mean y [um]")
    x_mils: list[float] = Field(..., description="mean x [mils]")
    y_mils: list[float] = Field(..., description="mean y [mils]")
    gravity: bool | None = Field(..., description="whether gravity was applied (None: a measurement)")
    note: str | None = Field(None, description="when the centreline does not mean much (no static load, AC probes)")
    keyphasor: KeyphasorSource
    units: dict[str, str]
