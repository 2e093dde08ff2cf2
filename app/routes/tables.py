"""``/studies/{id}/table`` and ``/sweeps/{id}/table``: the points of a study or sweep as one
dataset (ids, status, warnings, swept parameters, fingerprint), in JSON pages or streamed as
CSV or Parquet."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from fastapi import APIRouter, Query
from fastapi.responses import StreamingResponse

from services import dataset
from services.dataset import Table
from sim_core.signatures.fingerprint import FINGERPRINT_KEYS, FINGERPRINT_TEXT_KEYS

from ..common import Offset, StoreDep
from ..errors import not_found, validation_error
from ..schemas import StudyId, SweepId, TableOut
from .responses import NOT_FOUND

router = APIRouter(tags=["tables"])

Format = Annotated[Literal["json", "csv", "parquet"], Query(
    description="json: one page of rows with the columns' units; csv: every row, headers `name [unit]`; "
                "parquet: every row, units in each field's metadata")]
TableLimit = Annotated[int, Query(ge=1, le=1000, description="rows per page (format=json only)")]
SpreadKeys = Annotated[str, Query(max_length=4000, description=(
    "comma-separated numeric fingerprint keys (format=json only): each row then carries `spread`, per key "
    "the ensemble's mean, std, min and max over its members (null for a one-member or unfinished point)"))]

_MEDIA = {"csv": "text/csv; charset=utf-8", "parquet": "application/vnd.apache.parquet"}

_ANSWERS: dict[int | str, dict[str, Any]] = {
    200: {"description": "The table: a JSON page, or the whole table as a CSV or Parquet file (streamed)",
          "content": {"text/csv": {"schema": {"type": "string"}},
                      "application/vnd.apache.parquet": {"schema": {"type": "string", "format": "binary"}}}},
    **NOT_FOUND,
}


def _spread_keys(text: str) -> tuple[str, ...]:
    """The ``spread`` query's keys; 422 at ``query.spread`` naming any that is not a numeric
    fingerprint key."""
    keys = tuple(k.strip() for k in text.split(",") if k.strip())
    unknown = [k for k in keys if k not in FINGERPRINT_KEYS or k in FINGERPRINT_TEXT_KEYS]
    if unknown:
        raise validation_error([(("query", "spread"), f"not a numeric fingerprint key: {', '.join(unknown)}",
                                 "value_error")])
    return keys


def _answer(table: Table, format: str, offset: int, limit: int, spread: str = "") -> Any:
    if format == "json":
        rows = [row for rows in table.batches(offset, limit, _spread_keys(spread)) for row in rows]
        return {"id": table.id, "kind": table.kind, "columns": [c.to_dict() for c in table.columns],
                "total": table.total, "limit": limit, "offset": offset, "rows": rows}
    chunks = dataset.csv_chunks(table) if format == "csv" else dataset.parquet_chunks(table)
    return StreamingResponse(chunks, media_type=_MEDIA[format], headers={
        "Content-Disposition": f'attachment; filename="{table.kind}-{table.id}.{format}"',
        "X-Total-Count": str(table.total)})


@router.get("/studies/{study_id}/table", response_model=TableOut, summary="A study's points as a table",
            responses=_ANSWERS)
def study_table(st: StoreDep, study_id: StudyId, format: Format = "json", offset: Offset = 0,
                limit: TableLimit = 100, spread: SpreadKeys = "") -> Any:
    """One row per point of the study (its simulations in item order, then each sweep's
    points): `item`, `sweep_id`, `point`, `job_id`, `status`, `error`, `warnings`,
    `fault_family`, the swept parameters (dotted scenario paths: the sweeps' axes and every
    value that differs between the study's scenarios) and every fingerprint key.  Points not
    finished have empty fingerprint values; an ensemble point's are its first member's, and
    `spread` asks for the members' statistics of some keys.  CSV and Parquet stream the whole
    table in batches, in bounded memory; `X-Total-Count` gives the number of rows."""
    study = st.get_study(study_id)
    if study is None:
        raise not_found("study", study_id)
    return _answer(dataset.study_table(st, study), format, offset, limit, spread)


@router.get("/sweeps/{sweep_id}/table", response_model=TableOut, summary="A sweep's points as a table",
            responses=_ANSWERS)
def sweep_table(st: StoreDep, sweep_id: SweepId, format: Format = "json", offset: Offset = 0,
                limit: TableLimit = 100, spread: SpreadKeys = "") -> Any:
    """One row per point of the sweep, in point order: `point`, `job_id`, `status`, `error`,
    `warnings`, `fault_family`, the axes (dotted scenario paths) and every fingerprint key;
    as for a study's table."""
    sweep = st.get_sweep(sweep_id)
    if sweep is None:
        raise not_found("sweep", sweep_id)
    return _answer(dataset.sweep_table(st, sweep), format, offset, limit, spread)
