"""Measured vibration in: parse and validate probe data (CSV, NPZ or plain arrays) into a
:class:`~sim_core.result.SimulationResult` that :func:`sim_core.signatures.fingerprint` reads
exactly like a simulation (shared code, not a copy).

Input
-----
* **CSV**: UTF-8 text, one header line, then one row per sample.  Lines starting with ``#``
  and empty lines are skipped; the delimiter is ``,`` (or ``;`` / tab when the header has no
  comma).  Columns: a time column ``t`` (or ``time``) in s (``t [ms]`` is accepted), named
  channels, and optionally the speed channels ``omega_L`` / ``omega_H``.  Units go in the
  header (``LP_turbine_disc.x [um]``, ``omega_H [rpm]``) or in the ``units`` mapping of the
  caller (column name -> unit; a header unit and a different mapping unit is an error).
  Rows in error messages are **lines of the file** (1 = first line), as an editor or a
  spreadsheet numbers them: ``csv.row 1203``.
* **NPZ**: arrays ``t`` and one per channel (1-D, as long as ``t``), in SI units (m, s, rad/s)
  unless ``units`` says otherwise (argument, or a 0-d ``units`` entry holding a JSON object).
  0-d ``omega_L`` / ``omega_H`` entries are constant speeds.  No pickles.
* **arrays** (:func:`from_arrays`, the JSON upload): the same as NPZ, from Python or JSON lists.

Units: displacements ``m``, ``mm``, ``um`` (also ``µm``, ``micron``) - a displacement
channel **must** state its unit (a wrong guess would be a silent factor of 1000);
speeds ``rad/s`` (default), ``rpm``, ``Hz``; time ``s`` (default), ``ms``.

Channel names must be model channels ``{station}.{x|y}`` with ``station`` in
:data:`sim_core.signatures.STATIONS`, or ``omega_L`` / ``omega_H``.  ``channel_map`` renames
user columns (``{"probe_3X": "LP_turbine_disc.x"}``); mapping a column to ``None`` ignores it.
Any other column is refused.  At least one station needs both x and y.

Rules (every failure raises :class:`~sim_core.scenario.ScenarioError` with (path, reason)
pairs, or :class:`MeasurementTooLarge` for size limits; paths: ``file``, ``csv.header``,
``csv.row N``, ``npz.NAME``, ``channels.NAME``, ``channel_map.NAME``, ``units.NAME``,
``t``, ``operating.omega_L``, ``sample_rate``, ``segment``):

* time strictly increasing; sampling uniform: every interval within ``uniform_tolerance``
  (1 %) of the median interval (resample irregular data first);
* gaps (empty, ``nan`` or infinite cells): ``gaps="refuse"`` (default) refuses the upload and
  lists the first rows; ``gaps="drop"`` drops each displacement channel that has any gap and
  reports it in ``warnings``.  Gaps are never interpolated (that would invent signal).  The
  time and speed columns may have no gap in either mode;
* speeds: constants (``omega_L``, ``omega_H`` arguments) or speed channels, one source per
  shaft.  From speed channels (smoothed by a moving mean over one revolution of the slower
  shaft), the **longest segment** in which each shaft's peak-to-peak speed stays within
  ``speed_tolerance`` (1 %) of its smallest magnitude is kept; every channel is cut to it and
  its mean speeds are the operating point.  Speeds must lie in ``min_speed`` .. ``max_speed``
  rad/s in magnitude (10 .. 5000);
* sampling rate: above ``sample_rate_factor`` (5) x the highest line of interest, the 2X of
  the faster shaft (``2 max|omega| / 2 pi``), and at most ``max_sample_rate`` (1 MHz);
* length (of the kept segment): at least ``min_samples`` (1024) samples and
  ``min_revolutions`` (20) revolutions of the slower shaft; at most ``max_samples`` rows
  and ``max_bytes`` of file (:class:`MeasurementTooLarge`);
* values: no displacement beyond ``max_displacement`` (10 mm: a unit mistake), no constant
  channel (a dead probe).

Means are read as static offsets from the at-rest position, as in the model (a proximity
probe's gap voltage must be removed first); ``offsets="ac"`` declares them unknown (AC-coupled
probes): the fingerprint's ``.mean`` and ``.max_abs`` keys of every channel are then None.
"""

from __future__ import annotations

import io
import json
import math
import re
import zipfile
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .result import SimulationResult
from .scenario import ScenarioError
from .signatures import DISPLACEMENT_CHANNELS, STATIONS, fingerprint

DISPLACEMENT_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
SPEED_UNITS = {"rad/s": 1.0, "rpm": 2.0 * math.pi / 60.0, "hz": 2.0 * math.pi}
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
SPEED_CHANNELS = ("omega_L", "omega_H")
TIME_NAMES = ("t", "time")
GAP_MODES = ("refuse", "drop")
OFFSET_MODES = ("absolute", "ac")
#: at most this many rows are listed in one error message
MAX_LISTED = 5


@dataclass(frozen=True)
class Limits:
    """Bounds of an accepted measurement (see the module docstring)."""

    max_bytes: int = 64 * 2 ** 20
    max_samples: int = 2_000_000
    max_channels: int = 2 * len(STATIONS) + 2 + 1
    min_samples: int = 1024
    min_revolutions: float = 20.0
    sample_rate_factor: float = 5.0
    max_sample_rate: float = 1e6
    min_speed: float = 10.0
    max_speed: float = 5000.0
    uniform_tolerance: float = 0.01
    speed_tolerance: float = 0.01
    max_displacement: float = 1e-2


class MeasurementTooLarge(ScenarioError):
    """A size limit (bytes, rows, channels) is exceeded: HTTP 413 rather than 422."""


@dataclass
class Measurement:
    """A validated measurement: ``result`` is what :func:`fingerprint` reads."""

    result: SimulationResult
    name: str
    source: dict[str, Any]
    warnings: list[str] = field(default_factory=list)

    @property
    def channels(self) -> list[str]:
        return sorted(self.result.channels)

    @property
    def sample_rate(self) -> float:
        return self.result.sample_rate

    @property
    def omega_L(self) -> float:
        return self.result.omega_L

    @property
    def omega_H(self) -> float:
        return self.result.omega_H

    def fingerprint(self) -> dict[str, Any]:
        return measurement_fingerprint(self.result)

    def to_npz_bytes(self) -> bytes:
        return self.result.to_npz_bytes()


def measurement_fingerprint(result: SimulationResult) -> dict[str, Any]:
    """:func:`fingerprint` of a measurement; offsets blanked for AC-coupled data."""
    fp = fingerprint(result)
    if (result.scenario.get("measurement") or {}).get("offsets") == "ac":
        for name in DISPLACEMENT_CHANNELS:
            fp[f"{name}.mean"] = None
            fp[f"{name}.max_abs"] = None
    return fp


def is_measurement(result: SimulationResult) -> bool:
    return bool(result.scenario.get("measurement"))


# --------------------------------------------------------------------------- helpers
def _unit_key(unit: str) -> str:
    key = unit.strip().replace(" ", "").lower()
    return {"µm": "um", "μm": "um", "micron": "um", "microns": "um", "rad/sec": "rad/s"}.get(key, key)


def _factor(table: Mapping[str, float], unit: str) -> float | None:
    return table.get(_unit_key(unit))


def _rows_text(rows: list[str], total: int) -> str:
    more = f" and {total - len(rows)} more" if total > len(rows) else ""
    return ", ".join(rows) + more


_HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*$")


def _split_header(cell: str) -> tuple[str, str | None]:
    m = _HEADER.match(cell.strip().strip('"'))
    if m is None:
        return cell.strip(), None
    unit = m.group("unit")
    return m.group("name").strip(), (unit.strip() if unit is not None else None)


def _check_size(data: bytes | str, limits: Limits) -> None:
    if len(data) > limits.max_bytes:
        raise MeasurementTooLarge([("file", f"{len(data)} bytes; the limit is {limits.max_bytes} bytes")])


# --------------------------------------------------------------------------- CSV
def parse_csv(data: bytes | str, *, name: str = "measurement", units: Mapping[str, str] | None = None,
              channel_map: Mapping[str, str | None] | None = None, omega_L: float | None = None,
              omega_H: float | None = None, gaps: str = "refuse", offsets: str = "absolute",
              limits: Limits = Limits()) -> Measurement:
    """A measurement from CSV text (see the module docstring for the format and rules)."""
    _check_size(data, limits)
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise ScenarioError([("file", f"not UTF-8 text (byte {exc.start}); save the CSV as UTF-8")]) from None
    else:
        text = data.lstrip("\ufeff")
    lines = text.splitlines()
    header_line = next((i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")),
                       None)
    if header_line is None:
        raise ScenarioError([("file", "empty: no header line")])
    header = lines[header_line]
    delimiter = "," if "," in header else (";" if ";" in header else ("\t" if "\t" in header else None))
    cells = header.split(delimiter) if delimiter else header.split()
    names, header_units = [], {}
    errors: list[tuple[str, str]] = []
    for k, cell in enumerate(cells):
        col, unit = _split_header(cell)
        if not col:
            errors.append(("csv.header", f"column {k + 1} has no name"))
            continue
        if col in names:
            errors.append(("csv.header", f"column '{col}' appears twice"))
        names.append(col)
        if unit is not None:
            header_units[col] = unit
    if errors:
        raise ScenarioError(errors)
    if len(names) > limits.max_channels:
        raise MeasurementTooLarge([("csv.header", f"{len(names)} columns; the limit is {limits.max_channels}")])
    n_cols = len(names)
    data_lines = [(i + 1, line) for i, line in enumerate(lines[header_line + 1:], start=header_line + 1)
                  if line.strip() and not line.lstrip().startswith("#")]
    if len(data_lines) > limits.max_samples:
        raise MeasurementTooLarge([("file", f"{len(data_lines)} data rows; the limit is {limits.max_samples}")])
    if not data_lines:
        raise ScenarioError([("file", "no data rows after the header")])
    row_numbers = np.array([r for r, _ in data_lines])
    table = _fast_table(data_lines, delimiter, n_cols)
    if table is None:
        table = _slow_table(data_lines, delimiter, n_cols, names)
    columns = {col: table[:, k] for k, col in enumerate(names)}
    return _build(columns, header_units, name=name, units=units, channel_map=channel_map, omega_L=omega_L,
                  omega_H=omega_H, gaps=gaps, offsets=offsets, limits=limits,
                  row_label=lambda i: f"csv.row {row_numbers[i]}",
                  source={"format": "csv", "rows": len(data_lines), "columns": names, "bytes": len(data)})


def _fast_table(data_lines: list[tuple[int, str]], delimiter: str | None, n_cols: int) -> np.ndarray | None:
    """numpy's C parser for the common, clean file; None sends the file to the slow parser."""
    try:
        table = np.loadtxt(io.StringIO("\n".join(line for _, line in data_lines)), delimiter=delimiter,
                           ndmin=2, dtype=float, comments=None)
    except (ValueError, IndexError):
        return None
    return table if table.shape == (len(data_lines), n_cols) else None


def _slow_table(data_lines: list[tuple[int, str]], delimiter: str | None, n_cols: int,
                names: list[str]) -> np.ndarray:
    """Row by row, naming the first bad rows; empty cells become NaN (gaps)."""
    table = np.empty((len(data_lines), n_cols))
    errors: list[tuple[str, str]] = []
    for i, (row, line) in enumerate(data_lines):
        cells = line.split(delimiter) if delimiter else line.split()
        if len(cells) != n_cols:
            errors.append((f"csv.row {row}", f"{len(cells)} fields; the header has {n_cols}"))
        else:
            for k, cell in enumerate(cells):
                cell = cell.strip().strip('"')
                if cell == "":
                    table[i, k] = math.nan
                    continue
                try:
                    table[i, k] = float(cell)
                except ValueError:
                    errors.append((f"csv.row {row}", f"column '{names[k]}': '{cell[:40]}' is not a number"))
                    break
        if len(errors) >= MAX_LISTED:
            break
    if errors:
        raise ScenarioError(errors)
    return table


# --------------------------------------------------------------------------- NPZ and arrays
def parse_npz(data: bytes, *, name: str = "measurement", units: Mapping[str, str] | None = None,
              channel_map: Mapping[str, str | None] | None = None, omega_L: float | None = None,
              omega_H: float | None = None, gaps: str = "refuse", offsets: str = "absolute",
              limits: Limits = Limits()) -> Measurement:
    """A measurement from an NPZ file (arrays in SI units unless ``units`` says otherwise)."""
    _check_size(data, limits)
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            unpacked = sum(info.file_size for info in zf.infolist())
            n_entries = len(zf.infolist())
    except zipfile.BadZipFile:
        raise ScenarioError([("file", "not a valid NPZ (zip) file")]) from None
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
        raise ScenarioError([("file", f"not a plain NPZ file ({exc}); object arrays are refused")]) from None
    except Exception as exc:  # noqa: BLE001 - a corrupt member: say so, whatever numpy raised
        raise ScenarioError([("file", f"cannot read the NPZ file: {type(exc).__name__}: {exc}")]) from None
    file_units: dict[str, str] = {}
    if "units" in arrays:
        raw = arrays.pop("units")
        try:
            file_units = json.loads(str(raw))
            if not isinstance(file_units, dict) or not all(isinstance(v, str) for v in file_units.values()):
                raise ValueError
        except ValueError:
            raise ScenarioError([("npz.units", "must be a JSON object of column -> unit strings")]) from None
    constants = {}
    for key in SPEED_CHANNELS:
        if key in arrays and arrays[key].ndim == 0:
            constants[key] = arrays.pop(key)
    speeds = {"omega_L": omega_L, "omega_H": omega_H}
    errors = []
    for key, value in constants.items():
        if speeds[key] is not None:
            errors.append((f"npz.{key}", "given both in the file and as an argument; give it once"))
            continue
        try:
            speeds[key] = float(value) * (_factor(SPEED_UNITS, file_units.get(key, "rad/s")) or math.nan)
        except (TypeError, ValueError):
            errors.append((f"npz.{key}", "must be a number"))
    if errors:
        raise ScenarioError(errors)
    return from_arrays(arrays, name=name, units={**file_units, **(units or {})}, channel_map=channel_map,
                       omega_L=speeds["omega_L"], omega_H=speeds["omega_H"], gaps=gaps, offsets=offsets,
                       limits=limits, source={"format": "npz", "bytes": len(data)}, path="npz")


def from_arrays(arrays: Mapping[str, Any], *, name: str = "measurement", units: Mapping[str, str] | None = None,
                channel_map: Mapping[str, str | None] | None = None, omega_L: float | None = None,
                omega_H: float | None = None, gaps: str = "refuse", offsets: str = "absolute",
                limits: Limits = Limits(), source: dict[str, Any] | None = None,
                path: str = "arrays") -> Measurement:
    """A measurement from named 1-D arrays (``t`` plus channels), SI units unless ``units``."""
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
        raise ScenarioError(errors)
    lengths = {k: v.size for k, v in columns.items()}
    time_key = next((k for k in columns if k.lower() in TIME_NAMES), None)
    if time_key is not None:
        bad = [(f"{path}.{k}", f"{n} samples; '{time_key}' has {lengths[time_key]}")
               for k, n in lengths.items() if n != lengths[time_key]]
        if bad:
            raise ScenarioError(bad)
    default_units = {k: ("m" if k.lower() not in TIME_NAMES and k not in SPEED_CHANNELS else None)
                     for k in columns}
    merged_units = {k: u for k, u in default_units.items() if u is not None}
    merged_units.update(units or {})
    return _build(columns, {}, name=name, units=merged_units, channel_map=channel_map, omega_L=omega_L,
                  omega_H=omega_H, gaps=gaps, offsets=offsets, limits=limits,
                  row_label=lambda i: f"{time_key or 't'}[{i}]",
                  source=dict(source or {"format": "arrays"}, columns=list(columns)))


def parse(data: bytes, filename: str | None = None, **kwargs: Any) -> Measurement:
    """CSV or NPZ by content (an NPZ is a zip file: ``PK`` magic), whatever the file name."""
    if data[:2] == b"PK":
        measurement = parse_npz(data, **kwargs)
    else:
        measurement = parse_csv(data, **kwargs)
    if filename:
        measurement.source["filename"] = filename
    return measurement


# --------------------------------------------------------------------------- validation
def _build(columns: dict[str, np.ndarray], header_units: dict[str, str], *, name: str,
           units: Mapping[str, str] | None, channel_map: Mapping[str, str | None] | None, omega_L: float | None,
           omega_H: float | None, gaps: str, offsets: str, limits: Limits, row_label,
           source: dict[str, Any]) -> Measurement:
    errors: list[tuple[str, str]] = []
    warnings: list[str] = []
    if gaps not in GAP_MODES:
        errors.append(("gaps", f"must be one of {', '.join(GAP_MODES)}, not {gaps!r}"))
    if offsets not in OFFSET_MODES:
        errors.append(("offsets", f"must be one of {', '.join(OFFSET_MODES)}, not {offsets!r}"))
    channel_map = dict(channel_map or {})
    units = dict(units or {})
    for key in channel_map:
        if key not in columns:
            errors.append((f"channel_map.{key}", f"no column '{key}' in the data (columns: {', '.join(columns)})"))
    time_key = next((k for k in columns if str(channel_map.get(k, k) or "").lower() in TIME_NAMES), None)
    if time_key is None:
        errors.append(("csv.header" if source.get("format") == "csv" else "t",
                       "no time column: name it 't' (in s, or 't [ms]')"))
    valid_names = set(DISPLACEMENT_CHANNELS) | set(SPEED_CHANNELS)
    mapped: dict[str, tuple[str, np.ndarray]] = {}       # model name -> (user column, values)
    for col, values in columns.items():
        if col == time_key:
            continue
        target = channel_map.get(col, col)
        if target is None:
            continue
        target = str(target)
        if target not in valid_names:
            errors.append((f"channels.{col}",
                           f"'{target}' is not a model channel: expected '{{station}}.x' or '.y' with station one "
                           f"of {', '.join(STATIONS)}, or omega_L / omega_H; rename it with channel_map, or map "
                           "it to null to ignore it"))
            continue
        if target in mapped:
            errors.append((f"channels.{col}", f"maps to '{target}', which column '{mapped[target][0]}' already is"))
            continue
        mapped[target] = (col, values)
    for key in units:
        if key not in columns and key not in mapped:
            errors.append((f"units.{key}", "names no column of the data"))
    if errors:
        raise ScenarioError(errors)

    def unit_of(col: str, target: str) -> str | None:
        given = [u for u in (units.get(col), units.get(target) if target != col else None) if u is not None]
        head = header_units.get(col)
        if head is not None and given and any(_unit_key(g) != _unit_key(head) for g in given):
            errors.append((f"units.{col}", f"'{given[0]}' contradicts the header's [{head}]"))
            return None
        return head if head is not None else (given[0] if given else None)

    # time
    t_unit = unit_of(time_key, time_key) or "s"
    t_factor = _factor(TIME_UNITS, t_unit)
    if t_factor is None:
        errors.append((f"units.{time_key}", f"time unit '{t_unit}' is not one of {', '.join(TIME_UNITS)}"))
    t = columns[time_key] * (t_factor or 1.0)
    bad_t = np.flatnonzero(~np.isfinite(t))
    if bad_t.size:
        where = _rows_text([row_label(i) for i in bad_t[:MAX_LISTED]], bad_t.size)
        errors.append(("t", f"empty or non-numeric time at {where} (the time column may have no gaps)"))

    # channels: units, gaps
    displacement: dict[str, np.ndarray] = {}
    speed_series: dict[str, np.ndarray] = {}
    channel_units: dict[str, str] = {}
    for target, (col, values) in mapped.items():
        unit = unit_of(col, target)
        if target in SPEED_CHANNELS:
            unit = unit or "rad/s"
            factor = _factor(SPEED_UNITS, unit)
            if factor is None:
                errors.append((f"units.{col}", f"speed unit '{unit}' is not one of rad/s, rpm, Hz"))
                continue
        else:
            if unit is None:
                errors.append((f"channels.{col}", "no unit: give it in the header ('" + col + " [um]') or in "
                                                  "units (m, mm or um)"))
                continue
            factor = _factor(DISPLACEMENT_UNITS, unit)
            if factor is None:
                errors.append((f"units.{col}", f"displacement unit '{unit}' is not one of m, mm, um"))
                continue
        channel_units[target] = unit
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            where = _rows_text([row_label(i) for i in bad[:MAX_LISTED]], bad.size)
            if target in SPEED_CHANNELS:
                errors.append((f"channels.{col}", f"{bad.size} empty or non-finite cells at {where}; a speed channel "
                                                  "may have no gaps"))
                continue
            if gaps == "refuse":
                errors.append((f"channels.{col}", f"{bad.size} empty or non-finite cells at {where}; fill them, cut "
                                                  "the record, or upload with gaps=drop to drop the channel"))
                continue
            warnings.append(f"channel {col} ({target}) dropped: {bad.size} empty or non-finite cells, first at "
                            f"{row_label(bad[0])}")
            continue
        if target in SPEED_CHANNELS:
            speed_series[target] = values * factor
        else:
            displacement[target] = values * factor
    if errors:
        raise ScenarioError(errors)

    # time: monotonic and uniform
    n = t.size
    if n < 2:
        raise ScenarioError([("t", f"{n} samples; at least {limits.min_samples} are needed")])
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise ScenarioError([(row_label(i), f"time {t[i]:.9g} s is not after the previous sample's {t[i - 1]:.9g} s "
                                            f"(time must increase strictly; {back.size} such rows)")])
    step = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - step) > limits.uniform_tolerance * step)
    if off.size:
        i = int(off[0]) + 1
        raise ScenarioError([(row_label(i), f"sampling interval {dt[i - 1]:.6g} s differs from the median "
                                            f"{step:.6g} s by more than {100 * limits.uniform_tolerance:g} % "
                                            f"(uniform sampling required; {off.size} such intervals; resample "
                                            "first, or give t with more decimals)")])
    sample_rate = (n - 1) / float(t[-1] - t[0])
    if sample_rate > limits.max_sample_rate:
        raise ScenarioError([("sample_rate", f"{sample_rate:.6g} Hz exceeds the limit {limits.max_sample_rate:g} Hz "
                                             "(is t in ms? write 't [ms]')")])

    # speeds and the constant-speed segment
    given = {"omega_L": omega_L, "omega_H": omega_H}
    for key in SPEED_CHANNELS:
        if given[key] is not None and key in speed_series:
            errors.append((f"operating.{key}", f"given both as a value and as column "
                                               f"'{mapped[key][0]}'; give it once"))
        elif given[key] is None and key not in speed_series:
            errors.append((f"operating.{key}", "missing: give the constant speed (rad/s) or a speed column "
                                               f"'{key}' (rad/s or rpm)"))
        elif given[key] is not None:
            try:
                given[key] = float(given[key])
            except (TypeError, ValueError):
                errors.append((f"operating.{key}", "must be a number (rad/s)"))
                continue
            if not math.isfinite(given[key]):
                errors.append((f"operating.{key}", "must be finite"))
    if errors:
        raise ScenarioError(errors)
    start, stop = 0, n
    segment_info: dict[str, Any] | None = None
    if speed_series:
        start, stop = _constant_segment(speed_series, sample_rate, limits.speed_tolerance)
        segment_info = {"first_row": row_label(start), "last_row": row_label(stop - 1), "samples": stop - start,
                        "duration_s": (stop - start) / sample_rate, "tolerance": limits.speed_tolerance,
                        "of_samples": n}
        for key, series in speed_series.items():
            given[key] = float(series[start:stop].mean())
        if stop - start < n:
            warnings.append(f"kept the longest constant-speed segment, {row_label(start)} to {row_label(stop - 1)} "
                            f"({stop - start} of {n} samples)")
    speeds = {k: float(v) for k, v in given.items()}
    for key, value in speeds.items():
        if not limits.min_speed <= abs(value) <= limits.max_speed:
            errors.append((f"operating.{key}", f"|{value:.6g}| rad/s is outside {limits.min_speed:g} .. "
                                               f"{limits.max_speed:g} rad/s (the model needs both shafts turning; "
                                               "rpm given as rad/s?)"))
    if errors:
        raise ScenarioError(errors)
    highest_hz = 2.0 * max(abs(v) for v in speeds.values()) / (2.0 * math.pi)
    if sample_rate <= limits.sample_rate_factor * highest_hz:
        raise ScenarioError([("sample_rate", f"{sample_rate:.6g} Hz is too low: the highest line used (2X of the "
                                             f"faster shaft) is at {highest_hz:.4g} Hz and the rate must exceed "
                                             f"{limits.sample_rate_factor:g} x that, "
                                             f"{limits.sample_rate_factor * highest_hz:.4g} Hz")])
    kept = stop - start
    revolutions = min(abs(v) for v in speeds.values()) * kept / sample_rate / (2.0 * math.pi)
    where = "segment" if segment_info else "t"
    if kept < limits.min_samples:
        raise ScenarioError([(where, f"{kept} samples{' at constant speed' if segment_info else ''}; at least "
                                     f"{limits.min_samples} are needed")])
    if revolutions < limits.min_revolutions:
        raise ScenarioError([(where, f"{kept / sample_rate:.4g} s{' at constant speed' if segment_info else ''} is "
                                     f"{revolutions:.3g} revolutions of the slower shaft; at least "
                                     f"{limits.min_revolutions:g} are needed")])

    # values
    for target in list(displacement):
        values = displacement[target][start:stop]
        col = mapped[target][0]
        peak = float(np.abs(values).max())
        if peak > limits.max_displacement:
            errors.append((f"channels.{col}", f"values up to {peak:.4g} m after conversion from "
                                              f"{channel_units[target]}; above {limits.max_displacement:g} m - "
                                              "check the unit"))
        elif float(values.max() - values.min()) <= 1e-12 * max(peak, 1e-30) or peak == 0.0:
            errors.append((f"channels.{col}", "is constant over the record (a dead or disconnected probe?)"))
        displacement[target] = np.ascontiguousarray(values)
    if errors:
        raise ScenarioError(errors)
    stations = sorted({c.rsplit(".", 1)[0] for c in displacement})
    pairs = [s for s in stations if f"{s}.x" in displacement and f"{s}.y" in displacement]
    if not pairs:
        raise ScenarioError([("channels", "needs at least one station with both x and y (an orbit); got "
                                          + (", ".join(sorted(displacement)) or "no displacement channel"))])

    t_kept = np.ascontiguousarray(t[start:stop])
    info_source = dict(source, name=name, channel_map={k: v for k, v in channel_map.items()},
                       units=channel_units, time_unit=t_unit, segment=segment_info, gaps=gaps, offsets=offsets,
                       speed_source={k: ("column " + mapped[k][0]) if k in speed_series else "constant"
                                     for k in SPEED_CHANNELS},
                       column_of={target: col for target, (col, _) in mapped.items()})
    scenario = {"name": name, "operating": {"omega_L": speeds["omega_L"], "omega_H": speeds["omega_H"]},
                "simulation": {"sample_rate": sample_rate, "duration": float(t_kept[-1] - t_kept[0] + 1 / sample_rate)},
                "measurement": {"offsets": offsets, "stations": stations, "orbits": pairs}}
    result = SimulationResult(t=t_kept, channels=dict(sorted(displacement.items())), scenario=scenario,
                              info={"measurement": info_source, "warnings": warnings})
    return Measurement(result=result, name=name, source=info_source, warnings=warnings)


def _constant_segment(speeds: Mapping[str, np.ndarray], sample_rate: float, tolerance: float) -> tuple[int, int]:
    """[start, stop) of the longest run in which every speed, averaged over blocks of one
    revolution of the slower shaft, keeps its peak-to-peak within ``tolerance`` of its
    smallest magnitude (block resolution; a two-pointer sweep over the blocks)."""
    n = next(iter(speeds.values())).size
    slowest = min(max(abs(float(np.median(s))), 1e-9) for s in speeds.values())
    width = int(min(max(1, round(sample_rate * 2.0 * math.pi / slowest)), n))
    m = n // width
    if m == 0:
        return 0, n
    blocks = [np.asarray(s[: m * width], dtype=float).reshape(m, width).mean(axis=1) for s in speeds.values()]

    def ok(lo: int, hi: int) -> bool:       # blocks lo..hi inclusive
        for b in blocks:
            top, bottom = float(b[lo:hi + 1].max()), float(b[lo:hi + 1].min())
            if top * bottom <= 0.0 or top - bottom > tolerance * min(abs(top), abs(bottom)):
                return False
        return True

    best, lo = (0, 0), 0
    for hi in range(m):
        while lo < hi and not ok(lo, hi):
            lo += 1
        if ok(lo, hi) and hi - lo + 1 > best[1] - best[0]:
            best = (lo, hi + 1)
    if best == (0, 0):
        return 0, min(width, n)
    start, stop = best[0] * width, best[1] * width
    if stop == m * width:
        stop = n        # the incomplete last block belongs to the segment that reaches it
    return start, stop


def from_npz_bytes(data: bytes) -> SimulationResult:
    """A stored measurement (``Measurement.to_npz_bytes``) back as a result."""
    return SimulationResult.from_npz(data)


# --------------------------------------------------------------------------- writing
def to_csv(t: np.ndarray, channels: Mapping[str, np.ndarray], unit: str = "um",
           speeds: Mapping[str, np.ndarray] | None = None, speed_unit: str = "rad/s") -> str:
    """CSV text in this module's format: ``t [s]``, the channels in ``unit``, then speeds."""
    factor = DISPLACEMENT_UNITS[_unit_key(unit)]
    names = list(channels)
    header = ["t [s]"] + [f"{n} [{unit}]" for n in names]
    columns = [np.asarray(t, dtype=float)] + [np.asarray(channels[n], dtype=float) / factor for n in names]
    formats = ["%.9f"] + ["%.7g"] * len(names)
    for key, values in (speeds or {}).items():
        header.append(f"{key} [{speed_unit}]")
        columns.append(np.asarray(values, dtype=float) / SPEED_UNITS[_unit_key(speed_unit)])
        formats.append("%.7g")
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack(columns), fmt=formats, delimiter=",", header=",".join(header), comments="")
    return buf.getvalue()


def synthetic_recording(result: SimulationResult, channels: Sequence[str], noise: float = 0.02, seed: int = 0,
                        unit: str = "um", speed_columns: bool = False, speed_noise: float = 0.0005,
                        reported_speeds: tuple[float, float] | None = None) -> str:
    """A simulation written as a probe recording would be: the chosen ``channels`` only, white
    sensor noise of ``noise`` x each channel's RMS (about its mean), in ``unit``.

    ``reported_speeds`` are the speeds the recording states (default: the simulated ones);
    with ``speed_columns`` they are written as ``omega_L``/``omega_H`` columns in rpm with
    ``speed_noise`` relative white noise, else the caller passes them as constants.
    """
    rng = np.random.default_rng(seed)
    out = {}
    for name in channels:
        x = np.asarray(result.channels[name], dtype=float)
        rms = float(np.std(x))
        out[name] = x + noise * rms * rng.standard_normal(x.size)
    speeds = None
    if speed_columns:
        wL, wH = reported_speeds or (result.omega_L, result.omega_H)
        n = result.t.size
        speeds = {"omega_L": wL * (1.0 + speed_noise * rng.standard_normal(n)),
                  "omega_H": wH * (1.0 + speed_noise * rng.standard_normal(n))}
    return to_csv(result.t, out, unit=unit, speeds=speeds, speed_unit="rpm")
