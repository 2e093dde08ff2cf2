"""The artifact store: result arrays, one object per (result id, channel), outside the database.

The database keeps a result's metadata, fingerprint and summary; its arrays (``t`` and every
channel kept) are objects here, each a float64 vector Blosc-compressed on its own (LZ4 on
byte-shuffled words: 25 % smaller in ~1 ms per million samples), so that an answer about one
channel reads and decodes that channel only.

Two backends behind one small interface (:class:`ArtifactStore`): a directory in the data dir
(the embedded default) and any S3-compatible store through boto3 (the optional extra ``s3``)
when ``DUALROTOR_ARTIFACTS_URL`` is ``s3://bucket/prefix``; endpoint and credentials come from
``DUALROTOR_S3_ENDPOINT_URL`` and boto3's usual variables (``AWS_ACCESS_KEY_ID``,
``AWS_SECRET_ACCESS_KEY``, ``AWS_DEFAULT_REGION``).
"""

from __future__ import annotations

import os
import pathlib
import re
from typing import Protocol

import numcodecs.blosc
import numpy as np
from numcodecs import Blosc

# one core per worker process (see services.tables): no Blosc threads
numcodecs.blosc.use_threads = False
ARRAY_CODEC = Blosc(cname="lz4", clevel=1, shuffle=Blosc.SHUFFLE, typesize=8)
#: result ids are uuid hex; channel names are ``station.x``, ``rub_L.force``, ``t``
_KEY_PART = re.compile(r"^[A-Za-z0-9_.-]{1,100}$")


class ArtifactError(RuntimeError):
    """The artifact store cannot be used (one line for the user)."""


def encode_array(values: np.ndarray) -> bytes:
    return bytes(ARRAY_CODEC.encode(np.ascontiguousarray(values, dtype=np.float64)))


def decode_array(data: bytes) -> np.ndarray:
    return np.frombuffer(ARRAY_CODEC.decode(data), dtype=np.float64)


def _key(result_id: str, channel: str) -> str:
    if not (_KEY_PART.match(result_id) and _KEY_PART.match(channel)) or ".." in channel:
        raise ValueError(f"bad artifact key {result_id!r}/{channel!r}")
    return f"{result_id}/{channel}"


class ArtifactStore(Protocol):
    """Objects keyed by (result id, channel)."""

    def put(self, result_id: str, channel: str, data: bytes) -> None: ...

    def get(self, result_id: str, channel: str) -> bytes:
        """The object; KeyError when there is none."""

    def delete(self, result_id: str, channel: str) -> None:
        """Remove the object (nothing when there is none)."""

    def exists(self, result_id: str, channel: str) -> bool: ...

    def size(self, result_id: str, channel: str) -> int:
        """Its size [bytes]; KeyError when there is none."""

    def usage(self) -> tuple[int, int]:
        """(objects, bytes) held, for ``dualrotor store stats``."""


class DirectoryArtifacts:
    """Objects as files ``<root>/<result id>/<channel>.blosc``; written to a temporary name
    and renamed, so a reader never sees half an object."""

    kind = "directory"

    def __init__(self, root: pathlib.Path):
        self.root = pathlib.Path(root)

    def _path(self, result_id: str, channel: str) -> pathlib.Path:
        return self.root / (_key(result_id, channel) + ".blosc")

    def put(self, result_id: str, channel: str, data: bytes) -> None:
        path = self._path(result_id, channel)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)

    def get(self, result_id: str, channel: str) -> bytes:
        try:
            return self._path(result_id, channel).read_bytes()
        except FileNotFoundError:
            raise KeyError(_key(result_id, channel)) from None

    def delete(self, result_id: str, channel: str) -> None:
        path = self._path(result_id, channel)
        path.unlink(missing_ok=True)
        try:
            path.parent.rmdir()         # the result's folder, once its last object is gone
        except OSError:
            pass

    def exists(self, result_id: str, channel: str) -> bool:
        return self._path(result_id, channel).is_file()

    def size(self, result_id: str, channel: str) -> int:
        try:
            return self._path(result_id, channel).stat().st_size
        except FileNotFoundError:
            raise KeyError(_key(result_id, channel)) from None

    def usage(self) -> tuple[int, int]:
        files = [p for p in self.root.glob("*/*.blosc")] if self.root.is_dir() else []
        return len(files), sum(p.stat().st_size for p in files)


class S3Artifacts:
    """Objects ``<prefix>/<result id>/<channel>.blosc`` in one bucket of an S3-compatible store."""

    kind = "s3"

    def __init__(self, url: str, endpoint_url: str | None = None):
        try:
            import boto3
            from botocore.config import Config
        except ImportError:
            raise ArtifactError("DUALROTOR_ARTIFACTS_URL is an s3:// URL but boto3 is not installed "
                                "(pip install 'dualrotor[s3]')") from None
        match = re.match(r"^s3://([a-z0-9][a-z0-9.-]{1,61}[a-z0-9])(?:/(.*))?$", url)
        if match is None:
            raise ArtifactError(f"DUALROTOR_ARTIFACTS_URL={url!r}: must be s3://bucket or s3://bucket/prefix")
        self.bucket = match.group(1)
        self.prefix = (match.group(2) or "").strip("/")
        self.client = boto3.client("s3", endpoint_url=endpoint_url,
                                   config=Config(retries={"max_attempts": 5, "mode": "standard"}))

    def _name(self, result_id: str, channel: str) -> str:
        key = _key(result_id, channel) + ".blosc"
        return f"{self.prefix}/{key}" if self.prefix else key

    def put(self, result_id: str, channel: str, data: bytes) -> None:
        self.client.put_object(Bucket=self.bucket, Key=self._name(result_id, channel), Body=data)

    def _missing(self, exc: Exception) -> bool:
        code = getattr(exc, "response", {}).get("Error", {}).get("Code")
        return code in ("NoSuchKey", "404", "NotFound")

    def get(self, result_id: str, channel: str) -> bytes:
        try:
            return self.client.get_object(Bucket=self.bucket, Key=self._name(result_id, channel))["Body"].read()
        except self.client.exceptions.ClientError as exc:
            if self._missing(exc):
                raise KeyError(_key(result_id, channel)) from None
            raise

    def delete(self, result_id: str, channel: str) -> None:
        self.client.delete_object(Bucket=self.bucket, Key=self._name(result_id, channel))

    def size(self, result_id: str, channel: str) -> int:
        try:
            return int(self.client.head_object(Bucket=self.bucket,
                                               Key=self._name(result_id, channel))["ContentLength"])
        except self.client.exceptions.ClientError as exc:
            if self._missing(exc):
                raise KeyError(_key(result_id, channel)) from None
            raise

    def exists(self, result_id: str, channel: str) -> bool:
        try:
            self.size(result_id, channel)
            return True
        except KeyError:
            return False

    def usage(self) -> tuple[int, int]:
        n = total = 0
        prefix = f"{self.prefix}/" if self.prefix else ""
        for page in self.client.get_paginator("list_objects_v2").paginate(Bucket=self.bucket, Prefix=prefix):
            for obj in page.get("Contents", []):
                n += 1
                total += int(obj["Size"])
        return n, total


_stores: dict[tuple[int, str, str | None], ArtifactStore] = {}


def get_artifacts(url: str | None = None, endpoint_url: str | None = None) -> ArtifactStore:
    """This process's artifact store (default: from the settings); one client per process, as
    a forked worker child must not share its parent's connections."""
    if url is None:
        from .settings import get_settings

        settings = get_settings()
        url, endpoint_url = settings.artifacts_location, settings.s3_endpoint_url
    key = (os.getpid(), url, endpoint_url)
    found = _stores.get(key)
    if found is None:
        found = _stores[key] = S3Artifacts(url, endpoint_url) if url.startswith("s3://") \
            else DirectoryArtifacts(pathlib.Path(url.removeprefix("file://")))
    return found
