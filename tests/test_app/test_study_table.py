"""A study's and a sweep's points as a table (``GET /studies/{id}/table``, ``/sweeps/{id}/table``):
rows, columns and units in JSON, CSV and Parquet (read back with pyarrow), paging, the errors,
and memory that does not grow with the number of rows.  The rows are written to the store
directly (no simulation is needed to read a table), on SQLite and on PostgreSQL."""

from __future__ import annotations

import csv
import io
import math
import tracemalloc
import uuid

import pyarrow.parquet as pq
import pytest
from deployments import create_postgres_database, drop_postgres_database
from fastapi.testclient import TestClient
from sqlalchemy import insert, update
from table_helpers import GAPS, make_study, synthetic_fingerprint, synthetic_spread

from app import common
from app.main import create_app
from services import dataset
from services.settings import Settings
from services.store import SUCCEEDED, Job, Result, Store, Sweep, SweepPoint
from sim_core.presets import preset_dict
from sim_core.signatures.fingerprint import FINGERPRINT_KEYS


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def store(request, tmp_path_factory):
    if request.param == "sqlite":
        st = Store(f"sqlite:///{tmp_path_factory.mktemp('table')}/store.db")
        st.create_schema()
        yield st
        return
    url, name = create_postgres_database()
    st = Store(url)
    st.create_schema()
    yield st
    st.engine.dispose()
    drop_postgres_database(name)


@pytest.fixture(scope="module")
def client(store, tmp_path_factory):
    app = create_app(Settings(data_dir=tmp_path_factory.mktemp("data")))
    app.dependency_overrides[common.store] = lambda: store
    with TestClient(app) as c:
        yield c


@pytest.fixture(scope="module")
def study(store):
    return make_study(store)


def test_json_rows_columns_and_units(client, study):
    r = client.get(f"/api/v1/studies/{study['id']}/table")
    assert r.status_code == 200, r.text
    table = r.json()
    assert table["total"] == 5 and table["kind"] == "study"
    columns = {c["name"]: c for c in table["columns"]}
    # the parameters: the sweep's axis and the values the simulations differ in
    params = [c["name"] for c in table["columns"][8:11]]
    assert params == ["faults.rub.gap_H", "faults.rub.enabled", "operating.omega_H"]
    assert columns["faults.rub.gap_H"]["unit"] == "m" and columns["operating.omega_H"]["unit"] == "rad/s"
    assert columns["faults.rub.enabled"]["type"] == "boolean"
    assert {k: columns[k]["unit"] for k in FINGERPRINT_KEYS} == {k: u for k, (u, _) in FINGERPRINT_KEYS.items()}
    rows = table["rows"]
    assert [r["job_id"] for r in rows] == study["jobs"]
    assert [r["item"] for r in rows] == [0, 1, 2, 2, 2] and [r["point"] for r in rows] == [None, None, 0, 1, 2]
    assert [r["fault_family"] for r in rows] == ["healthy", "rub", "rub", "rub", "rub"]
    assert [r["faults.rub.gap_H"] for r in rows] == [2e-5, 2e-5, *GAPS]
    assert [r["operating.omega_H"] for r in rows] == [240.0, 250.0, 250.0, 250.0, 250.0]
    assert [w["code"] for w in rows[0]["warnings"]] == ["short_window"] and rows[1]["status"] == "queued"
    assert rows[1]["rub_H.peak_force"] is None
    assert rows[3]["rub_H.peak_force"] == synthetic_fingerprint(11.0)["rub_H.peak_force"]


def test_json_pages(client, study):
    r = client.get(f"/api/v1/studies/{study['id']}/table", params={"offset": 1, "limit": 2})
    page = r.json()
    assert (page["total"], page["offset"], page["limit"]) == (5, 1, 2)
    assert [row["job_id"] for row in page["rows"]] == study["jobs"][1:3]
    last = client.get(f"/api/v1/studies/{study['id']}/table", params={"offset": 4, "limit": 10}).json()
    assert [row["job_id"] for row in last["rows"]] == study["jobs"][4:]


def test_csv_has_unit_headers_and_the_json_values(client, study):
    r = client.get(f"/api/v1/studies/{study['id']}/table", params={"format": "csv"})
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    assert r.headers["x-total-count"] == "5"
    header, *rows = list(csv.reader(io.StringIO(r.text)))
    assert header[:3] == ["item [-]", "sweep_id [-]", "point [-]"]
    assert "faults.rub.gap_H [m]" in header and "rub_H.peak_force [N]" in header
    assert len(rows) == 5
    cells = dict(zip(header, rows[3]))
    assert cells["warnings [-]"] == "few_revolutions"
    assert float(cells["faults.rub.gap_H [m]"]) == GAPS[1]
    # repr of a float reads back exactly
    assert float(cells["rub_H.peak_force [N]"]) == synthetic_fingerprint(11.0)["rub_H.peak_force"]
    assert dict(zip(header, rows[1]))["rub_H.peak_force [N]"] == ""


def test_parquet_read_back_by_pyarrow(client, study):
    r = client.get(f"/api/v1/studies/{study['id']}/table", params={"format": "parquet"})
    assert r.status_code == 200, r.text
    table = pq.read_table(io.BytesIO(r.content))
    json_columns = client.get(f"/api/v1/studies/{study['id']}/table").json()["columns"]
    assert table.column_names == [c["name"] for c in json_columns]
    units = {f.name: f.metadata[b"unit"].decode() for f in table.schema}
    assert units["faults.rub.gap_H"] == "m" and units["operating.omega_H"] == "rad/s"
    assert all(units[k] == u for k, (u, _) in FINGERPRINT_KEYS.items())
    assert table.schema.metadata[b"kind"] == b"study"
    data = table.to_pydict()
    assert data["job_id"] == study["jobs"] and data["faults.rub.gap_H"] == [2e-5, 2e-5, *GAPS]
    assert data["warnings"] == [["short_window"], [], ["few_revolutions"], ["few_revolutions"], []]
    assert data["rub_H.class"][2] == "label10" and data["rub_H.peak_force"][1] is None
    assert math.isclose(data["rub_H.peak_force"][4], synthetic_fingerprint(12.0)["rub_H.peak_force"], rel_tol=0)


def test_json_rows_with_the_ensemble_spread_of_the_asked_keys(client, study):
    """``spread`` adds, per asked key, the members' mean, std, min and max of the points that ran
    as ensembles (the sweep's first two) and null elsewhere; no ``spread`` without the query, and
    a text or unknown key is 422 at ``query.spread``."""
    keys = ["rub_H.rms_force", "HP_turbine_disc.x.max_abs"]
    r = client.get(f"/api/v1/studies/{study['id']}/table", params={"spread": ",".join(keys)})
    assert r.status_code == 200, r.text
    rows = r.json()["rows"]
    assert [set(row["spread"]) for row in rows] == [set(keys)] * 5
    ensemble = synthetic_spread(synthetic_fingerprint(11.0))
    assert rows[3]["spread"] == {k: ensemble[k] for k in keys}
    assert [row["spread"]["rub_H.rms_force"] is None for row in rows] == [True, True, False, False, True]
    assert "spread" not in client.get(f"/api/v1/studies/{study['id']}/table").json()["rows"][3]
    assert client.get(f"/api/v1/sweeps/{study['sweep']}/table",
                      params={"spread": "rub_H.rms_force"}).json()["rows"][0]["spread"]["rub_H.rms_force"] \
        == synthetic_spread(synthetic_fingerprint(10.0))["rub_H.rms_force"]
    for bad in ("rub_H.class", "rub_H.rms_force,no.such.key"):
        r = client.get(f"/api/v1/studies/{study['id']}/table", params={"spread": bad})
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "spread"], r.text
        assert bad.split(",")[-1] in r.json()["detail"][0]["msg"]


def test_sweep_table(client, study):
    r = client.get(f"/api/v1/sweeps/{study['sweep']}/table", params={"format": "parquet"})
    table = pq.read_table(io.BytesIO(r.content))
    assert table.column_names[:7] == ["point", "job_id", "status", "error", "warnings", "fault_family",
                                      "faults.rub.gap_H"]
    assert table.column("faults.rub.gap_H").to_pylist() == GAPS
    assert table.column("point").to_pylist() == [0, 1, 2]
    page = client.get(f"/api/v1/sweeps/{study['sweep']}/table").json()
    assert page["kind"] == "sweep" and page["total"] == 3


def test_unknown_ids_and_bad_formats(client, study):
    r = client.get("/api/v1/studies/0123/table")
    assert r.status_code == 404 and "0123" in r.json()["detail"]
    assert client.get("/api/v1/sweeps/0123/table", params={"format": "csv"}).status_code == 404
    r = client.get(f"/api/v1/studies/{study['id']}/table", params={"format": "xlsx"})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "format"]
    r = client.get(f"/api/v1/sweeps/{study['sweep']}/table", params={"limit": 0})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["query", "limit"]


# ------------------------------------------------------------------ bounded memory
def big_sweep(store: Store, n1: int, n2: int) -> Sweep:
    """An n1 x n2 sweep whose points all succeeded (rows written in bulk)."""
    axes = [{"path": "operating.omega_L", "values": [100.0 + i for i in range(n1)]},
            {"path": "faults.rub.gap_H", "values": [1e-6 * (1 + j) for j in range(n2)]}]
    sweep = store.add_sweep("big", preset_dict("paper"), axes, "batch")
    fingerprint = synthetic_fingerprint(1.0)
    ids = [uuid.uuid4().hex for _ in range(n1 * n2)]
    with store.session() as s:
        s.execute(insert(Job), [{"id": j, "scenario_hash": j, "name": "p", "scenario": {}, "queue": "batch",
                                 "status": SUCCEEDED} for j in ids])
        s.execute(insert(Result), [{"job_id": j, "npz": b"", "fingerprint": fingerprint, "summary": {},
                                    "size_bytes": 0} for j in ids])
        s.execute(insert(SweepPoint), [{"sweep_id": sweep.id, "index": k, "values": [a, b], "job_id": ids[k]}
                                       for k, (a, b) in enumerate((a, b) for a in axes[0]["values"]
                                                                  for b in axes[1]["values"])])
        s.execute(update(Sweep).where(Sweep.id == sweep.id).values(expanded=True))
    return sweep


def peak_bytes(chunks, path) -> tuple[int, bytes]:
    """(peak traced memory while the chunks are made and written to ``path``, the bytes made)."""
    with open(path, "wb") as fh:
        tracemalloc.start()
        tracemalloc.reset_peak()
        for chunk in chunks:
            fh.write(chunk)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak, path.read_bytes()


@pytest.mark.parametrize("writer", [dataset.csv_chunks, dataset.parquet_chunks])
def test_memory_does_not_grow_with_the_rows(tmp_path, writer):
    """10x the rows (300 -> 3,000 in batches of 50: 6 -> 60 batches) must not raise the
    peak by more than 30 %: what is held is one batch and the writer's state, whatever the
    table's length (a writer that kept the rows would grow ~10x).  Parquet's footer, written
    last, has an entry per row group and column, so its size (held twice: written, then
    taken out) is allowed on top.  Small batches keep the traced run short (the service's are
    20x larger, the bound the same); the batching is the same SQL on both databases, so
    SQLite alone."""
    store = Store(f"sqlite:///{tmp_path}/big.db")
    store.create_schema()
    small, large = big_sweep(store, 10, 30), big_sweep(store, 30, 100)
    peak_small, data_small = peak_bytes(writer(dataset.sweep_table(store, small, batch=50)), tmp_path / "small")
    peak_large, data_large = peak_bytes(writer(dataset.sweep_table(store, large, batch=50)), tmp_path / "large")
    assert len(data_large) > 8 * len(data_small)
    footer = pq.ParquetFile(io.BytesIO(data_large)).metadata.serialized_size if writer is dataset.parquet_chunks else 0
    assert peak_large < 1.3 * peak_small + 2 * footer, (peak_small, peak_large, footer)
