"""A study's or a sweep's points as one table: one row per point with its ids, status,
error, warnings, fault family, the swept parameters (dotted scenario paths) and every
fingerprint value, each column with its unit and description.

The swept parameters of a sweep are its axes.  Those of a study are its sweeps' axes and
every scenario value that differs between its simulations and sweep bases (the free label
``name`` aside); each row holds the value of every such parameter at that point.  A study's
rows are its simulations in item order, then each sweep's points in item and point order.

Rows are read in batches of :data:`BATCH` (keyset on the point index, never the whole
table), so 100,000 points stream in bounded memory; :func:`csv_chunks` and
:func:`parquet_chunks` write them batch by batch (a Parquet row group per batch).
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator

from sqlalchemy import func, select

from sim_core.scenario import parameter_unit
from sim_core.signatures.fingerprint import FINGERPRINT_KEYS, FINGERPRINT_TEXT_KEYS

from .store import Job, Result, Store, Study, StudyJob, Sweep, SweepPoint

#: rows read from the database per query (and per Parquet row group)
BATCH = 1000

TEXT, NUMBER, INTEGER, BOOLEAN, TEXT_LIST = "text", "number", "integer", "boolean", "text_list"

FAMILY_DESCRIPTION = "healthy / loose / rub / loose_rub: the faults enabled in the point's scenario"


@dataclass(frozen=True)
class Column:
    name: str
    unit: str
    description: str
    kind: str          # TEXT, NUMBER, INTEGER, BOOLEAN or TEXT_LIST (the warnings)
    group: str = "point"       # point (ids, status), parameter or fingerprint

    @property
    def header(self) -> str:
        """The CSV header: ``name [unit]``."""
        return f"{self.name} [{self.unit}]"

    def to_dict(self) -> dict[str, str]:
        return {"name": self.name, "unit": self.unit, "description": self.description, "type": self.kind,
                "group": self.group}


def _value(scenario: dict[str, Any], path: str) -> Any:
    node: Any = scenario
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _leaves(node: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    if isinstance(node, dict):
        for key, child in node.items():
            yield from _leaves(child, f"{prefix}{key}.")
    else:
        yield prefix[:-1], node


def fault_family(looseness: Any, rub: Any) -> str:
    """The fault family of a scenario from its ``faults.*.enabled`` flags (the diagnosis
    library's families)."""
    return {(False, False): "healthy", (True, False): "loose", (False, True): "rub",
            (True, True): "loose_rub"}[(bool(looseness), bool(rub))]


def _warning_list(stored: Any) -> list[Any]:
    if stored is None:
        return []
    return list(stored) if isinstance(stored, list) else [stored]


def _kind(values: Iterable[Any]) -> str:
    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return BOOLEAN
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return NUMBER
    return TEXT


@dataclass
class _Source:
    """The points of one sweep, or the simulations of a study, with what sets their
    parameters: a base scenario and per-point axis values (a sweep), or one scenario per
    study item (a study's simulations)."""

    sweep: Sweep | None = None
    scenarios: dict[int, dict[str, Any]] = field(default_factory=dict)
    study_id: str = ""

    def query(self, columns: list[Any]):
        if self.sweep is not None:
            return (select(SweepPoint.index.label("at"), SweepPoint.values.label("axis_values"), *columns)
                    .join(Job, Job.id == SweepPoint.job_id).outerjoin(Result, Result.job_id == Job.id)
                    .where(SweepPoint.sweep_id == self.sweep.id).order_by(SweepPoint.index)), SweepPoint.index
        return (select(StudyJob.index.label("at"), *columns).join(Job, Job.id == StudyJob.job_id)
                .outerjoin(Result, Result.job_id == Job.id).where(StudyJob.study_id == self.study_id)
                .order_by(StudyJob.index)), StudyJob.index

    def count(self, store: Store) -> int:
        if self.sweep is not None:
            query = select(func.count()).select_from(SweepPoint).where(SweepPoint.sweep_id == self.sweep.id)
        else:
            query = select(func.count()).select_from(StudyJob).where(StudyJob.study_id == self.study_id)
        with store.session() as s:
            return int(s.scalar(query) or 0)

    def parameters_at(self, index: int, axis_values: list[Any] | None) -> tuple[dict[str, Any], dict[str, Any]]:
        """(base scenario, dotted path -> value set at this point)."""
        if self.sweep is None:
            return self.scenarios.get(index, {}), {}
        return self.sweep.base, {a["path"]: v for a, v in zip(self.sweep.axes, axis_values or [])}


class Table:
    """The table of one study or sweep: its columns, row count and rows in batches."""

    def __init__(self, store: Store, kind: str, table_id: str, sources: list[_Source], parameters: list[Column],
                 batch: int = BATCH):
        self.store, self.kind, self.id, self.sources = store, kind, table_id, sources
        self.parameters, self.batch = parameters, batch
        ids = [Column("item", "-", "item number within the study", INTEGER),
               Column("sweep_id", "-", "the sweep of the point (empty for a simulation item)", TEXT)] \
            if kind == "study" else []
        self.columns: list[Column] = [
            *ids,
            Column("point", "-", "point number within its sweep (empty for a simulation item)", INTEGER),
            Column("job_id", "-", "the simulation: GET /api/v1/simulations/{job_id}", TEXT),
            Column("status", "-", "queued / running / succeeded / failed", TEXT),
            Column("error", "-", "why the simulation failed (empty otherwise)", TEXT),
            Column("warnings", "-", "warnings of the result (a list; joined by '; ' in CSV)", TEXT_LIST),
            Column("fault_family", "-", FAMILY_DESCRIPTION, TEXT),
            *parameters,
            *(Column(key, unit, description, TEXT if key in FINGERPRINT_TEXT_KEYS else NUMBER, "fingerprint")
              for key, (unit, description) in FINGERPRINT_KEYS.items()),
        ]

    @property
    def total(self) -> int:
        return sum(source.count(self.store) for source in self.sources)

    def batches(self, offset: int = 0, limit: int | None = None,
                spread: tuple[str, ...] = ()) -> Iterator[list[dict[str, Any]]]:
        """Rows ``offset`` .. ``offset + limit`` (all when ``limit`` is None), ``self.batch`` at a
        time; with ``spread`` (numeric fingerprint keys) each row also carries ``spread``: per key
        the ensemble's ``{"mean", "std", "min", "max"}`` over its members (None where the point ran
        one member or is not finished; ``info.ensemble_fingerprint``, sim_core.ensemble)."""
        wanted = limit
        for source in self.sources:
            n = source.count(self.store)
            if offset >= n:
                offset -= n
                continue
            after: int | None = None
            while wanted is None or wanted > 0:
                size = self.batch if wanted is None else min(self.batch, wanted)
                rows = self._read(source, after, offset if after is None else 0, size, spread)
                if not rows:
                    break
                after = rows[-1]["_index"]
                for row in rows:
                    del row["_index"]
                if wanted is not None:
                    wanted -= len(rows)
                yield rows
                if len(rows) < size:
                    break
            offset = 0
            if wanted is not None and wanted <= 0:
                return

    def _read(self, source: _Source, after: int | None, skip: int, size: int,
              spread: tuple[str, ...]) -> list[dict[str, Any]]:
        ensemble = [Result.summary["ensemble_fingerprint"].label("ensemble")] if spread else []
        query, index = source.query([Job.id, Job.status, Job.error, Result.fingerprint,
                                     Result.summary["warnings"].label("warnings"), *ensemble])
        if after is not None:
            query = query.where(index > after)
        with self.store.session() as s:
            found = s.execute(query.offset(skip).limit(size)).all()
        out = []
        for r in found:
            base, axes = source.parameters_at(r.at, getattr(r, "axis_values", None))

            def at(path: str) -> Any:
                return axes[path] if path in axes else _value(base, path)

            row: dict[str, Any] = {"_index": r.at}
            if self.kind == "study":
                row.update(item=source.sweep.study_index if source.sweep else r.at,
                           sweep_id=source.sweep.id if source.sweep else None)
            fingerprint = r.fingerprint or {}
            row.update(point=r.at if source.sweep else None, job_id=r.id, status=r.status, error=r.error,
                       warnings=_warning_list(r.warnings),
                       fault_family=fault_family(at("faults.looseness.enabled"), at("faults.rub.enabled")))
            row.update((c.name, at(c.name)) for c in self.parameters)
            row.update((key, fingerprint.get(key)) for key in FINGERPRINT_KEYS)
            if spread:
                members = r.ensemble or {}
                row["spread"] = {key: members.get(key) for key in spread}
            out.append(row)
        return out


def _parameter_columns(paths: list[str], values: dict[str, list[Any]]) -> list[Column]:
    return [Column(path, parameter_unit(path), "swept scenario parameter", _kind(values.get(path, [])), "parameter")
            for path in paths]


def sweep_table(store: Store, sweep: Sweep, batch: int = BATCH) -> Table:
    paths = [a["path"] for a in sweep.axes]
    return Table(store, "sweep", sweep.id, [_Source(sweep=sweep)],
                 _parameter_columns(paths, {a["path"]: a["values"] for a in sweep.axes}), batch)


def study_table(store: Store, study: Study) -> Table:
    items = study.spec.get("items", [])
    simulations = {i: item["scenario"] for i, item in enumerate(items) if item["kind"] == "simulation"}
    sweeps = sorted(store.list_sweeps(limit=len(items) + 1, study_id=study.id)[0], key=lambda s: s.study_index)
    values: dict[str, list[Any]] = {}
    paths: dict[str, None] = {}
    for sweep in sweeps:
        for axis in sweep.axes:
            paths[axis["path"]] = None
            values.setdefault(axis["path"], []).extend(axis["values"])
    # a value that differs between the study's scenarios (simulations and sweep bases) is a
    # parameter of the study too: compared leaf by leaf against the first scenario
    scenarios = [*simulations.values(), *(s.base for s in sweeps)]
    first = dict(_leaves(scenarios[0])) if scenarios else {}
    varying: set[str] = set()
    for scenario in scenarios[1:]:
        leaves = dict(_leaves(scenario))
        varying.update(p for p in first.keys() | leaves.keys() if first.get(p) != leaves.get(p))
    varying.discard("name")
    for path in sorted(varying - paths.keys()):
        paths[path] = None
    for path in varying:
        values.setdefault(path, []).extend(_value(s, path) for s in scenarios)
    sources = [_Source(scenarios=simulations, study_id=study.id), *(_Source(sweep=s) for s in sweeps)]
    return Table(store, "study", study.id, sources, _parameter_columns(list(paths), values))


# ------------------------------------------------------------------ file formats
def _warning_code(warning: Any) -> str:
    return str(warning.get("code", warning)) if isinstance(warning, dict) else str(warning)


def csv_chunks(table: Table) -> Iterator[bytes]:
    """UTF-8 CSV: one header row of ``name [unit]``, then the rows (empty cell = none)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    names = [c.name for c in table.columns]
    writer.writerow([c.header for c in table.columns])
    for rows in table.batches():
        for row in rows:
            row["warnings"] = "; ".join(_warning_code(w) for w in row["warnings"])
            writer.writerow(["" if row[n] is None else row[n] for n in names])
        yield buffer.getvalue().encode()
        buffer.seek(0)
        buffer.truncate()
    if buffer.tell():
        yield buffer.getvalue().encode()


def arrow_schema(table: Table):
    """The Parquet schema: each field's unit and description in its metadata."""
    import pyarrow as pa

    types = {TEXT: pa.string(), NUMBER: pa.float64(), INTEGER: pa.int64(), BOOLEAN: pa.bool_(),
             TEXT_LIST: pa.list_(pa.string())}
    return pa.schema([pa.field(c.name, types[c.kind], metadata={"unit": c.unit, "description": c.description})
                      for c in table.columns], metadata={"kind": table.kind, "id": table.id})


class _Drain(io.RawIOBase):
    """A write-only file whose bytes are taken out after each row group."""

    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.position = 0

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        self.parts.append(bytes(data))
        self.position += len(data)
        return len(data)

    def tell(self) -> int:
        return self.position

    def take(self) -> bytes:
        out, self.parts = b"".join(self.parts), []
        return out


def _cell(column: Column, value: Any) -> Any:
    if value is None or column.kind != TEXT or isinstance(value, str):
        return value
    return str(value)


def parquet_chunks(table: Table) -> Iterator[bytes]:
    """Parquet, one row group per batch of rows (Snappy-compressed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = arrow_schema(table)
    sink = _Drain()
    with pq.ParquetWriter(sink, schema, compression="snappy") as writer:
        for rows in table.batches():
            for row in rows:
                row["warnings"] = [_warning_code(w) for w in row["warnings"]]
            arrays = [pa.array([_cell(c, row[c.name]) for row in rows], type=schema.field(c.name).type)
                      for c in table.columns]
            writer.write_table(pa.Table.from_arrays(arrays, schema=schema))
            yield sink.take()
    yield sink.take()
