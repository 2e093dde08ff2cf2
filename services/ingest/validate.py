"""The checks every reader's columns pass through, as a chain of named steps.

A reader hands over its columns (name -> float array, NaN for an empty cell), the units its
header gave, how to name row ``i`` in a message, and the facts of the file.  :func:`validate`
runs :data:`STEPS` in order on one :class:`Draft`; a step adds its errors and the step that
closes a group of checks raises them together (:class:`~.records.MeasurementError`), so one
upload gets every error of its first failing group.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from sim_core.signatures import DISPLACEMENT_CHANNELS, STATIONS

from sim_core.signatures.order_tracking import keyphasor_from_pulses

from .records import (DISPLACEMENT_UNITS, GAP_MODES, KEYPHASOR_CHANNELS, MAX_LISTED, OFFSET_MODES, SPEED_CHANNEL_OF,
                      SPEED_CHANNELS, SPEED_MODES, SPEED_UNITS, TIME_NAMES, TIME_UNITS, MeasuredRecord,
                      MeasurementError, Options, unit_factor, unit_key)
from .segment import constant_speed_segment


def rows_text(rows: list[str], total: int) -> str:
    more = f" and {total - len(rows)} more" if total > len(rows) else ""
    return ", ".join(rows) + more


@dataclass
class Draft:
    """A measurement being validated: the reader's input, then what each step established."""

    columns: dict[str, np.ndarray]
    header_units: dict[str, str]
    options: Options
    row_label: Callable[[int], str]
    source: dict[str, Any]
    errors: list[tuple[str, str]] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    channel_map: dict[str, str | None] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    time_key: str | None = None
    mapped: dict[str, tuple[str, np.ndarray]] = field(default_factory=dict)   # model name -> (column, values)
    t: np.ndarray | None = None
    t_unit: str = "s"
    displacement: dict[str, np.ndarray] = field(default_factory=dict)        # [m]
    speed_series: dict[str, np.ndarray] = field(default_factory=dict)        # [rad/s]
    pulses: dict[str, np.ndarray] = field(default_factory=dict)              # keyphasor columns [-]
    top_speeds: dict[str, float] = field(default_factory=dict)               # largest |speed| [rad/s]
    channel_units: dict[str, str] = field(default_factory=dict)
    sample_rate: float = 0.0
    speeds: dict[str, float] = field(default_factory=dict)
    start: int = 0
    stop: int = 0
    segment: dict[str, Any] | None = None

    def raise_errors(self) -> None:
        if self.errors:
            raise MeasurementError(self.errors)

    def unit_of(self, col: str, target: str) -> str | None:
        """The unit of a column: the header's, else the ``units`` option's (by column or
        model name); an error when both are given and differ."""
        given = [u for u in (self.units.get(col), self.units.get(target) if target != col else None) if u is not None]
        head = self.header_units.get(col)
        if head is not None and given and any(unit_key(g) != unit_key(head) for g in given):
            self.errors.append((f"units.{col}", f"'{given[0]}' contradicts the header's [{head}]"))
            return None
        return head if head is not None else (given[0] if given else None)


def validate_options(d: Draft) -> None:
    """``gaps`` and ``offsets`` are known modes; ``channel_map`` names columns of the data."""
    o = d.options
    if o.gaps not in GAP_MODES:
        d.errors.append(("gaps", f"must be one of {', '.join(GAP_MODES)}, not {o.gaps!r}"))
    if o.offsets not in OFFSET_MODES:
        d.errors.append(("offsets", f"must be one of {', '.join(OFFSET_MODES)}, not {o.offsets!r}"))
    if o.speed not in SPEED_MODES:
        d.errors.append(("speed", f"must be one of {', '.join(SPEED_MODES)}, not {o.speed!r}"))
    d.channel_map = dict(o.channel_map or {})
    d.units = dict(o.units or {})
    for key in d.channel_map:
        if key not in d.columns:
            d.errors.append((f"channel_map.{key}", f"no column '{key}' in the data (columns: {', '.join(d.columns)})"))


def validate_columns(d: Draft) -> None:
    """A time column; every other column maps (``channel_map``) to one model channel or is
    ignored (mapped to None); ``units`` names columns of the data."""
    d.time_key = next((k for k in d.columns if str(d.channel_map.get(k, k) or "").lower() in TIME_NAMES), None)
    if d.time_key is None:
        d.errors.append(("csv.header" if d.source.get("format") == "csv" else "t",
                         "no time column: name it 't' (in s, or 't [ms]')"))
    valid_names = set(DISPLACEMENT_CHANNELS) | set(SPEED_CHANNELS) | set(KEYPHASOR_CHANNELS)
    for col, values in d.columns.items():
        if col == d.time_key:
            continue
        target = d.channel_map.get(col, col)
        if target is None:
            continue
        target = str(target)
        if target not in valid_names:
            d.errors.append((f"channels.{col}",
                             f"'{target}' is not a model channel: expected '{{station}}.x' or '.y' with station one "
                             f"of {', '.join(STATIONS)}, omega_L / omega_H or keyphasor_L / keyphasor_H; rename it "
                             "with channel_map, or map it to null to ignore it"))
            continue
        if target in d.mapped:
            d.errors.append((f"channels.{col}", f"maps to '{target}', which column '{d.mapped[target][0]}' already is"))
            continue
        d.mapped[target] = (col, values)
    for key in d.units:
        if key not in d.columns and key not in d.mapped:
            d.errors.append((f"units.{key}", "names no column of the data"))
    d.raise_errors()


def validate_units_and_gaps(d: Draft) -> None:
    """Time in s or ms without gaps; displacements with a stated unit (m, mm, um), speeds
    in rad/s, rpm or Hz, all converted to SI; gaps refused, or (``gaps="drop"``) the
    displacement channel dropped with a warning.  Gaps are never interpolated."""
    d.t_unit = d.unit_of(d.time_key, d.time_key) or "s"
    t_factor = unit_factor(TIME_UNITS, d.t_unit)
    if t_factor is None:
        d.errors.append((f"units.{d.time_key}", f"time unit '{d.t_unit}' is not one of {', '.join(TIME_UNITS)}"))
    d.t = d.columns[d.time_key] * (t_factor or 1.0)
    bad_t = np.flatnonzero(~np.isfinite(d.t))
    if bad_t.size:
        where = rows_text([d.row_label(i) for i in bad_t[:MAX_LISTED]], bad_t.size)
        d.errors.append(("t", f"empty or non-numeric time at {where} (the time column may have no gaps)"))
    for target, (col, values) in d.mapped.items():
        unit = d.unit_of(col, target)
        if target in KEYPHASOR_CHANNELS:      # a pulse train: its unit (V, -) does not matter
            if not np.all(np.isfinite(values)):
                d.errors.append((f"channels.{col}", "empty or non-finite cells; a keyphasor channel may have no gaps"))
            elif not values.max() > values.min():
                d.errors.append((f"channels.{col}", "is constant: a keyphasor channel needs its once-per-turn pulses"))
            else:
                d.pulses[target] = values
            continue
        if target in SPEED_CHANNELS:
            unit = unit or "rad/s"
            factor = unit_factor(SPEED_UNITS, unit)
            if factor is None:
                d.errors.append((f"units.{col}", f"speed unit '{unit}' is not one of rad/s, rpm, Hz"))
                continue
        else:
            if unit is None:
                d.errors.append((f"channels.{col}", "no unit: give it in the header ('" + col + " [um]') or in "
                                                    "units (m, mm or um)"))
                continue
            factor = unit_factor(DISPLACEMENT_UNITS, unit)
            if factor is None:
                d.errors.append((f"units.{col}", f"displacement unit '{unit}' is not one of m, mm, um"))
                continue
        d.channel_units[target] = unit
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            where = rows_text([d.row_label(i) for i in bad[:MAX_LISTED]], bad.size)
            if target in SPEED_CHANNELS:
                d.errors.append((f"channels.{col}", f"{bad.size} empty or non-finite cells at {where}; a speed "
                                                    "channel may have no gaps"))
                continue
            if d.options.gaps == "refuse":
                d.errors.append((f"channels.{col}", f"{bad.size} empty or non-finite cells at {where}; fill them, "
                                                    "cut the record, or upload with gaps=drop to drop the channel"))
                continue
            d.warnings.append(f"channel {col} ({target}) dropped: {bad.size} empty or non-finite cells, first at "
                              f"{d.row_label(bad[0])}")
            continue
        if target in SPEED_CHANNELS:
            d.speed_series[target] = values * factor
        else:
            d.displacement[target] = values * factor
    d.raise_errors()


def validate_time(d: Draft) -> None:
    """Time strictly increasing, sampling uniform within ``uniform_tolerance`` of the median
    interval, and the rate at most ``max_sample_rate``."""
    limits, t = d.options.limits, d.t
    n = t.size
    if n < 2:
        raise MeasurementError([("t", f"{n} samples; at least {limits.min_samples} are needed")])
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise MeasurementError([(d.row_label(i), f"time {t[i]:.9g} s is not after the previous sample's "
                                                 f"{t[i - 1]:.9g} s (time must increase strictly; {back.size} such rows)")])
    step = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - step) > limits.uniform_tolerance * step)
    if off.size:
        i = int(off[0]) + 1
        raise MeasurementError([(d.row_label(i), f"sampling interval {dt[i - 1]:.6g} s differs from the median "
                                                 f"{step:.6g} s by more than {100 * limits.uniform_tolerance:g} % "
                                                 f"(uniform sampling required; {off.size} such intervals; resample "
                                                 "first, or give t with more decimals)")])
    d.sample_rate = (n - 1) / float(t[-1] - t[0])
    if d.sample_rate > limits.max_sample_rate:
        raise MeasurementError([("sample_rate", f"{d.sample_rate:.6g} Hz exceeds the limit "
                                                f"{limits.max_sample_rate:g} Hz (is t in ms? write 't [ms]')")])


def validate_speeds(d: Draft) -> None:
    """One speed source per shaft (a constant or a column; with ``speed="varying"`` also a
    keyphasor column alone); at constant speed the longest constant-speed segment of the speed
    columns is kept and its mean speeds are the operating point; a varying-speed record is
    kept whole, at its mean speeds.  Speeds in ``min_speed`` .. ``max_speed`` rad/s (the
    largest of a varying speed at most ``max_speed``)."""
    limits, n, varying = d.options.limits, d.t.size, d.options.speed == "varying"
    given: dict[str, Any] = {"omega_L": d.options.omega_L, "omega_H": d.options.omega_H}
    for key in SPEED_CHANNELS:
        pulsed = varying and f"keyphasor_{key[-1]}" in d.pulses
        if given[key] is not None and key in d.speed_series:
            d.errors.append((f"operating.{key}", f"given both as a value and as column "
                                                 f"'{d.mapped[key][0]}'; give it once"))
        elif given[key] is None and key not in d.speed_series and not pulsed:
            d.errors.append((f"operating.{key}", "missing: give the constant speed (rad/s) or a speed column "
                                                 f"'{key}' (rad/s or rpm)" + (f" or a keyphasor column "
                                                 f"'keyphasor_{key[-1]}'" if varying else "")))
        elif given[key] is not None:
            try:
                given[key] = float(given[key])
            except (TypeError, ValueError):
                d.errors.append((f"operating.{key}", "must be a number (rad/s)"))
                continue
            if not math.isfinite(given[key]):
                d.errors.append((f"operating.{key}", "must be finite"))
    if varying and not d.speed_series and not d.pulses:
        d.errors.append(("speed", "varying: needs a speed column (omega_L / omega_H) or a keyphasor column "
                                  "(keyphasor_L / keyphasor_H)"))
    d.raise_errors()
    d.start, d.stop = 0, n
    if varying:
        for key in SPEED_CHANNELS:
            series = d.speed_series.get(key)
            if series is None and given[key] is None:
                series = _pulse_speed(d, f"keyphasor_{key[-1]}")
            if series is not None:
                given[key] = float(series.mean())
                d.top_speeds[key] = float(np.abs(series).max())
    elif d.speed_series:
        d.start, d.stop = constant_speed_segment(d.speed_series, d.sample_rate, limits.speed_tolerance)
        d.segment = {"first_row": d.row_label(d.start), "last_row": d.row_label(d.stop - 1),
                     "samples": d.stop - d.start, "duration_s": (d.stop - d.start) / d.sample_rate,
                     "tolerance": limits.speed_tolerance, "of_samples": n}
        for key, series in d.speed_series.items():
            given[key] = float(series[d.start:d.stop].mean())
        if d.stop - d.start < n:
            d.warnings.append(f"kept the longest constant-speed segment, {d.row_label(d.start)} to "
                              f"{d.row_label(d.stop - 1)} ({d.stop - d.start} of {n} samples)")
    d.speeds = {k: float(v) for k, v in given.items()}
    for key, value in d.speeds.items():
        if not limits.min_speed <= abs(value) <= limits.max_speed:
            d.errors.append((f"operating.{key}", f"|{value:.6g}| rad/s is outside {limits.min_speed:g} .. "
                                                 f"{limits.max_speed:g} rad/s (the model needs both shafts turning; "
                                                 "rpm given as rad/s?)" + (" (the mean speed)" if varying else "")))
        elif d.top_speeds.get(key, 0.0) > limits.max_speed:
            d.errors.append((f"channels.{d.mapped[key][0] if key in d.mapped else 'keyphasor_' + key[-1]}",
                             f"speed up to {d.top_speeds[key]:.6g} rad/s; above {limits.max_speed:g} rad/s"))
    d.raise_errors()


def _pulse_speed(d: Draft, name: str) -> np.ndarray:
    """Speed magnitude [rad/s] per sample of a shaft known by its keyphasor pulses only:
    2 pi over each revolution's period, held from one event to the next."""
    events = keyphasor_from_pulses(d.t, d.pulses[name])
    if events.size < 3:
        raise MeasurementError([(f"channels.{d.mapped[name][0]}", f"{events.size} keyphasor pulses; at least 3 are "
                                                                    "needed to tell the speed")])
    speed = 2.0 * np.pi / np.diff(events)
    return speed[np.clip(np.searchsorted(events, d.t) - 1, 0, speed.size - 1)]


def validate_length(d: Draft) -> None:
    """Sampling above ``sample_rate_factor`` x the 2X line of the faster shaft; the kept
    record at least ``min_samples`` samples and ``min_revolutions`` of the slower shaft."""
    limits = d.options.limits
    highest_hz = 2.0 * max(d.top_speeds.get(k, abs(v)) for k, v in d.speeds.items()) / (2.0 * math.pi)
    if d.sample_rate <= limits.sample_rate_factor * highest_hz:
        raise MeasurementError([("sample_rate", f"{d.sample_rate:.6g} Hz is too low: the highest line used (2X of "
                                                f"the faster shaft) is at {highest_hz:.4g} Hz and the rate must "
                                                f"exceed {limits.sample_rate_factor:g} x that, "
                                                f"{limits.sample_rate_factor * highest_hz:.4g} Hz")])
    kept = d.stop - d.start
    revolutions = min(abs(v) for v in d.speeds.values()) * kept / d.sample_rate / (2.0 * math.pi)
    where, at_speed = ("segment", " at constant speed") if d.segment else ("t", "")
    if kept < limits.min_samples:
        raise MeasurementError([(where, f"{kept} samples{at_speed}; at least {limits.min_samples} are needed")])
    if revolutions < limits.min_revolutions:
        raise MeasurementError([(where, f"{kept / d.sample_rate:.4g} s{at_speed} is {revolutions:.3g} revolutions "
                                        f"of the slower shaft; at least {limits.min_revolutions:g} are needed")])


def validate_values(d: Draft) -> None:
    """No displacement beyond ``max_displacement`` (a unit mistake), no constant channel (a
    dead probe); channels cut to the kept segment."""
    limits = d.options.limits
    for target in list(d.displacement):
        values = d.displacement[target][d.start:d.stop]
        col = d.mapped[target][0]
        peak = float(np.abs(values).max())
        if peak > limits.max_displacement:
            d.errors.append((f"channels.{col}", f"values up to {peak:.4g} m after conversion from "
                                                f"{d.channel_units[target]}; above {limits.max_displacement:g} m - "
                                                "check the unit"))
        elif float(values.max() - values.min()) <= 1e-12 * max(peak, 1e-30) or peak == 0.0:
            d.errors.append((f"channels.{col}", "is constant over the record (a dead or disconnected probe?)"))
        d.displacement[target] = np.ascontiguousarray(values)
    d.raise_errors()
    d.pulses = {k: np.ascontiguousarray(v[d.start:d.stop]) for k, v in d.pulses.items()}


def validate_orbits(d: Draft) -> None:
    """At least one station with both x and y (an orbit)."""
    stations = {c.rsplit(".", 1)[0] for c in d.displacement}
    if not any(f"{s}.x" in d.displacement and f"{s}.y" in d.displacement for s in stations):
        raise MeasurementError([("channels", "needs at least one station with both x and y (an orbit); got "
                                             + (", ".join(sorted(d.displacement)) or "no displacement channel"))])


def _speed_source(d: Draft, key: str) -> str:
    if key in d.speed_series:
        return "column " + d.mapped[key][0]
    pulse = f"keyphasor_{key[-1]}"
    return f"keyphasor column {d.mapped[pulse][0]}" if key in d.top_speeds else "constant"


STEPS = (validate_options, validate_columns, validate_units_and_gaps, validate_time, validate_speeds,
         validate_length, validate_values, validate_orbits)


def validate(columns: dict[str, np.ndarray], header_units: Mapping[str, str], options: Options,
             row_label: Callable[[int], str], source: dict[str, Any]) -> MeasuredRecord:
    """The record of a reader's columns once every step of :data:`STEPS` passed."""
    d = Draft(columns, dict(header_units), options, row_label, source)
    for step in STEPS:
        step(d)
    o = options
    facts = dict(source, name=o.name, channel_map=dict(d.channel_map), units=d.channel_units, time_unit=d.t_unit,
                 segment=d.segment, gaps=o.gaps, offsets=o.offsets, speed=o.speed,
                 speed_source={k: _speed_source(d, k) for k in SPEED_CHANNELS},
                 column_of={target: col for target, (col, _) in d.mapped.items()})
    channels = dict(d.displacement, **d.pulses)
    if o.speed == "varying":
        channels.update({SPEED_CHANNEL_OF[k]: np.ascontiguousarray(v) for k, v in d.speed_series.items()})
    return MeasuredRecord(t=np.ascontiguousarray(d.t[d.start:d.stop]), channels=dict(sorted(channels.items())),
                          omega_L=d.speeds["omega_L"], omega_H=d.speeds["omega_H"], sample_rate=d.sample_rate,
                          name=o.name, offsets=o.offsets, source=facts, warnings=d.warnings)
