"""The CSV reader: UTF-8 text, one header line (units in brackets), one row per sample."""

from __future__ import annotations

import io
import math
import re

import numpy as np

from .records import MAX_LISTED, MeasuredRecord, MeasurementError, MeasurementTooLarge, Options
from .validate import validate

_HEADER = re.compile(r"^\s*(?P<name>[^\[\]]*?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*$")


def split_header(cell: str) -> tuple[str, str | None]:
    """``"LP_turbine_disc.x [um]"`` -> ``("LP_turbine_disc.x", "um")``."""
    m = _HEADER.match(cell.strip().strip('"'))
    if m is None:
        return cell.strip(), None
    unit = m.group("unit")
    return m.group("name").strip(), (unit.strip() if unit is not None else None)


def check_size(data: bytes | str, options: Options) -> None:
    if len(data) > options.limits.max_bytes:
        raise MeasurementTooLarge([("file", f"{len(data)} bytes; the limit is {options.limits.max_bytes} bytes")])


def read_csv(data: bytes | str, **options) -> MeasuredRecord:
    """A measurement from CSV text; ``options`` as :class:`~.records.Options`.  Rows in
    messages are lines of the file (1 = first line): ``csv.row 1203``."""
    o = Options(**options)
    check_size(data, o)
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise MeasurementError([("file", f"not UTF-8 text (byte {exc.start}); save the CSV as UTF-8")]) from None
    else:
        text = data.lstrip("\ufeff")
    lines = text.splitlines()
    header_line = next((i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")),
                       None)
    if header_line is None:
        raise MeasurementError([("file", "empty: no header line")])
    header = lines[header_line]
    delimiter = "," if "," in header else (";" if ";" in header else ("\t" if "\t" in header else None))
    cells = header.split(delimiter) if delimiter else header.split()
    names, header_units = [], {}
    errors: list[tuple[str, str]] = []
    for k, cell in enumerate(cells):
        col, unit = split_header(cell)
        if not col:
            errors.append(("csv.header", f"column {k + 1} has no name"))
            continue
        if col in names:
            errors.append(("csv.header", f"column '{col}' appears twice"))
        names.append(col)
        if unit is not None:
            header_units[col] = unit
    if errors:
        raise MeasurementError(errors)
    if len(names) > o.limits.max_channels:
        raise MeasurementTooLarge([("csv.header", f"{len(names)} columns; the limit is {o.limits.max_channels}")])
    n_cols = len(names)
    data_lines = [(i + 1, line) for i, line in enumerate(lines[header_line + 1:], start=header_line + 1)
                  if line.strip() and not line.lstrip().startswith("#")]
    if len(data_lines) > o.limits.max_samples:
        raise MeasurementTooLarge([("file", f"{len(data_lines)} data rows; the limit is {o.limits.max_samples}")])
    if not data_lines:
        raise MeasurementError([("file", "no data rows after the header")])
    row_numbers = np.array([r for r, _ in data_lines])
    table = _fast_table(data_lines, delimiter, n_cols)
    if table is None:
        table = _slow_table(data_lines, delimiter, n_cols, names)
    columns = {col: table[:, k] for k, col in enumerate(names)}
    return validate(columns, header_units, o, row_label=lambda i: f"csv.row {row_numbers[i]}",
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
        raise MeasurementError(errors)
    return table
