"""``dualrotor study table`` and ``dualrotor sweep table`` against a live API server (embedded
deployment, no worker): each format written to a file and read back, and the errors, each
naming its parameter with exit status 2."""

from __future__ import annotations

import csv
import json

import pyarrow.parquet as pq
import pytest
from table_helpers import GAPS, served_study

from dualrotor.cli import main


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    yield from served_study(tmp_path_factory.mktemp("table-cli"))


@pytest.mark.parametrize("fmt", ["csv", "json", "parquet"])
def test_each_format_is_written(served, tmp_path, fmt, capsys):
    url, study = served
    out = tmp_path / f"table.{fmt}"
    assert main(["study", "table", study["id"], "--format", fmt, "--out", str(out), "--url", url]) == 0
    assert "5 rows" in capsys.readouterr().err or fmt == "json"
    if fmt == "csv":
        header, *rows = list(csv.reader(out.open()))
        assert len(rows) == 5 and "faults.rub.gap_H [m]" in header
    elif fmt == "json":
        table = json.loads(out.read_text())
        assert table["total"] == 5 and [r["job_id"] for r in table["rows"]] == study["jobs"]
        assert {c["name"]: c["unit"] for c in table["columns"]}["operating.omega_H"] == "rad/s"
    else:
        table = pq.read_table(out)
        assert table.column("job_id").to_pylist() == study["jobs"]
        assert table.schema.field("faults.rub.gap_H").metadata[b"unit"] == b"m"


def test_sweep_table_to_stdout(served, capsys):
    url, study = served
    assert main(["sweep", "table", study["sweep"], "--url", url, "--quiet"]) == 0
    header, *rows = list(csv.reader(capsys.readouterr().out.splitlines()))
    assert [float(r[header.index("faults.rub.gap_H [m]")]) for r in rows] == GAPS


def test_errors_name_the_parameter(served, tmp_path, capsys):
    url, study = served
    assert main(["study", "table", "feedbeef", "--url", url]) == 2
    assert capsys.readouterr().err.startswith("error: ID: no study feedbeef")
    assert main(["study", "table", study["id"], "--url", "ftp://x"]) == 2
    assert "error: --url: must start with http://" in capsys.readouterr().err
    assert main(["study", "table", study["id"], "--url", url, "--out", str(tmp_path / "no" / "dir.csv")]) == 2
    assert "error: --out: cannot write" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", "table", study["sweep"], "--format", "xlsx"])
    assert exit_info.value.code == 2 and "--format" in capsys.readouterr().err
