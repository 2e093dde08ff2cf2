"""The readers of named arrays: NPZ files, and arrays from Python or a JSON body (``t`` plus
channels, SI units unless ``units`` says otherwise; ``null``/NaN is a gap)."""

from __future__ import annotations

import io
import json
import math
import zipfile
from typing import Any, Mapping

import numpy as np

from .read_csv import check_size
from .records import (SPEED_CHANNELS, SPEED_UNITS, TIME_NAMES, MeasuredRecord, MeasurementError, MeasurementTooLarge,
                      Options, unit_factor)
from .validate import validate


def read_npz(data: bytes, **options) -> MeasuredRecord:
    """A measurement from an NPZ file: arrays ``t`` and one per channel (1-D, as long as
    ``t``), a 0-d ``units`` entry holding a JSON object, 0-d ``omega_L``/``omega_H`` entries
    for constant speeds.  No pickles."""
    o = Options(**options)
    limits = o.limits
    check_size(data, o)
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            unpacked = sum(info.file_size for info in zf.infolist())
            n_entries = len(zf.infolist())
    except zipfile.BadZipFile:
        raise MeasurementError([("file", "not a valid NPZ (zip) file")]) from None
    budget = limits.max_samples * 8 * (limits.max_channels + 1) + 2 ** 20
    if unpacked > budget:
        raise MeasurementTooLarge([("file", f"unpacks to {unpacked} bytes; the limit is {budget} bytes")])
    if n_entries > limits.max_channels + 3:
        raise MeasurementTooLarge([("file", f"{n_entries} arrays; the limit is {limits.max_channels + 3}")])
    arrays: dict[str, np.ndarray] = {}
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as npz:
            for key in npz.files:
                arrays[key] = npz[key]
    except ValueError as exc:
        raise MeasurementError([("file", f"not a plain NPZ file ({exc}); object arrays are refused")]) from None
    except Exception as exc:  # noqa: BLE001 - a corrupt member: say so, whatever numpy raised
        raise MeasurementError([("file", f"cannot read the NPZ file: {type(exc).__name__}: {exc}")]) from None
    file_units: dict[str, str] = {}
    if "units" in arrays:
        raw = arrays.pop("units")
        try:
            file_units = json.loads(str(raw))
            if not isinstance(file_units, dict) or not all(isinstance(v, str) for v in file_units.values()):
                raise ValueError
        except ValueError:
            raise MeasurementError([("npz.units", "must be a JSON object of column -> unit strings")]) from None
    constants = {}
    for key in SPEED_CHANNELS:
        if key in arrays and arrays[key].ndim == 0:
            constants[key] = arrays.pop(key)
    speeds = {"omega_L": o.omega_L, "omega_H": o.omega_H}
    errors = []
    for key, value in constants.items():
        if speeds[key] is not None:
            errors.append((f"npz.{key}", "given both in the file and as an argument; give it once"))
            continue
        try:
            speeds[key] = float(value) * (unit_factor(SPEED_UNITS, file_units.get(key, "rad/s")) or math.nan)
        except (TypeError, ValueError):
            errors.append((f"npz.{key}", "must be a number"))
    if errors:
        raise MeasurementError(errors)
    options = dict(options, units={**file_units, **(o.units or {})}, omega_L=speeds["omega_L"],
                   omega_H=speeds["omega_H"])
    return read_arrays(arrays, source={"format": "npz", "bytes": len(data)}, path="npz", **options)


def read_arrays(arrays: Mapping[str, Any], *, source: dict[str, Any] | None = None, path: str = "arrays",
                **options) -> MeasuredRecord:
    """A measurement from named 1-D arrays (``t`` plus channels); ``path`` names them in
    messages (``channels`` for a JSON body)."""
    o = Options(**options)
    limits = o.limits
    if len(arrays) > limits.max_channels + 1:
        raise MeasurementTooLarge([(path, f"{len(arrays)} arrays; the limit is {limits.max_channels + 1}")])
    columns: dict[str, np.ndarray] = {}
    errors: list[tuple[str, str]] = []
    for key, value in arrays.items():
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            errors.append((f"{path}.{key}", "must be an array of numbers (null for a gap)")
                          if value is not None else (f"{path}.{key}", "is null"))
            continue
        if a.ndim != 1:
            errors.append((f"{path}.{key}", f"must be 1-D, not of shape {a.shape}"))
            continue
        if a.size > limits.max_samples:
            raise MeasurementTooLarge([(f"{path}.{key}", f"{a.size} samples; the limit is {limits.max_samples}")])
        columns[str(key)] = a
    if errors:
        raise MeasurementError(errors)
    lengths = {k: v.size for k, v in columns.items()}
    time_key = next((k for k in columns if k.lower() in TIME_NAMES), None)
    if time_key is not None:
        bad = [(f"{path}.{k}", f"{n} samples; '{time_key}' has {lengths[time_key]}")
               for k, n in lengths.items() if n != lengths[time_key]]
        if bad:
            raise MeasurementError(bad)
    # arrays carry SI values: a displacement without a stated unit is in m
    units = {k: "m" for k in columns if k.lower() not in TIME_NAMES and k not in SPEED_CHANNELS}
    units.update(o.units or {})
    return validate(columns, {}, Options(**dict(options, units=units)), row_label=lambda i: f"{time_key or 't'}[{i}]",
                    source=dict(source or {"format": "arrays"}, columns=list(columns)))
