"""``dualrotor study table ID`` and ``dualrotor sweep table ID``: download the table of a
study's or a sweep's points from a running service (REST API), with a progress bar.

CSV and Parquet arrive streamed and are written as they come; JSON is read page by page
(1,000 rows each) and written as one document, ``{"id", "kind", "columns", "total", "rows"}``,
row by row, so neither side holds the whole table.
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from typing import IO, Any, Iterator

import httpx

PAGE = 1000
RESOURCES = {"study": "studies", "sweep": "sweeps"}


class DownloadError(Exception):
    """A refused download; ``parameter`` names the option or argument at fault."""

    def __init__(self, parameter: str, message: str):
        self.parameter = parameter
        super().__init__(message)


def _check(response: httpx.Response, kind: str, table_id: str) -> None:
    if response.status_code == 200:
        return
    response.read()
    try:
        detail = response.json().get("detail")
    except ValueError:
        detail = response.text[:300]
    if response.status_code == 404:
        raise DownloadError("ID", f"no {kind} {table_id} on this server")
    if response.status_code == 401:
        raise DownloadError("--token", f"refused by the server: {detail}")
    if response.status_code == 422 and isinstance(detail, list):
        detail = "; ".join(f"{'.'.join(map(str, e.get('loc', [])))}: {e.get('msg')}" for e in detail)
    raise DownloadError("--url", f"the server answered HTTP {response.status_code}: {detail}")


@contextmanager
def _output(path: str | None) -> Iterator[IO[bytes]]:
    if path is None:
        yield sys.stdout.buffer
        sys.stdout.buffer.flush()
        return
    try:
        fh = open(path, "wb")
    except OSError as exc:
        raise DownloadError("--out", f"cannot write {path}: {exc.strerror or exc}") from None
    with fh:
        yield fh


def _progress(total: int | None, unit: str, quiet: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, unit_scale=unit == "B", desc=desc, file=sys.stderr, disable=quiet)


def _stream_file(client: httpx.Client, path: str, fmt: str, kind: str, table_id: str, out: str | None,
                 quiet: bool) -> None:
    with client.stream("GET", path, params={"format": fmt}) as response:
        _check(response, kind, table_id)
        rows = response.headers.get("x-total-count", "?")
        with _output(out) as fh, _progress(None, "B", quiet, f"{kind} {table_id[:8]}: {rows} rows") as bar:
            for chunk in response.iter_bytes():
                fh.write(chunk)
                bar.update(len(chunk))


def _json_pages(client: httpx.Client, path: str, kind: str, table_id: str, out: str | None, quiet: bool) -> None:
    def page(offset: int) -> dict[str, Any]:
        response = client.get(path, params={"format": "json", "offset": offset, "limit": PAGE})
        _check(response, kind, table_id)
        return response.json()

    first = page(0)
    total = first["total"]
    head = {k: first[k] for k in ("id", "kind", "columns", "total")}
    with _output(out) as fh, _progress(total, "rows", quiet, f"{kind} {table_id[:8]}") as bar:
        fh.write(json.dumps(head)[:-1].encode() + b', "rows": [')
        offset, current, sep = 0, first, b"\n"
        while current["rows"]:
            for row in current["rows"]:
                fh.write(sep + json.dumps(row, allow_nan=False).encode())
                sep = b",\n"
            bar.update(len(current["rows"]))
            offset += len(current["rows"])
            if offset >= total:
                break
            current = page(offset)
        fh.write(b"\n]}\n")


def download_table(kind: str, table_id: str, fmt: str, out: str | None, url: str, token: str | None,
                   quiet: bool) -> None:
    """Write the table of study or sweep ``table_id`` to ``out`` (stdout when None)."""
    if not url.startswith(("http://", "https://")):
        raise DownloadError("--url", f"must start with http:// or https:// (got {url!r})")
    if out is None and fmt == "parquet" and sys.stdout.isatty():
        raise DownloadError("--out", "parquet is binary: give --out FILE or redirect stdout")
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    path = f"/api/v1/{RESOURCES[kind]}/{table_id}/table"
    try:
        with httpx.Client(base_url=url.rstrip("/"), headers=headers, timeout=httpx.Timeout(60.0)) as client:
            if fmt == "json":
                _json_pages(client, path, kind, table_id, out, quiet)
            else:
                _stream_file(client, path, fmt, kind, table_id, out, quiet)
    except httpx.HTTPError as exc:
        raise DownloadError("--url", f"cannot download from {url}: {exc}") from None
