"""The store's tables (SQLAlchemy 2 declarative rows) and the job status names.

Array columns are NPZ files, Blosc-compressed (:class:`CompressedNpz`); every other column is
JSON or a scalar, so SQLite and PostgreSQL hold the same rows.
"""

from __future__ import annotations

import datetime as dt
import uuid
from typing import Any

import numcodecs.blosc
from numcodecs import Blosc
from sqlalchemy import JSON, Float, ForeignKey, Integer, LargeBinary, String, Text, TypeDecorator
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column


#: 2: array columns Blosc-compressed (version 1 rows, plain NPZ, are still read)
SCHEMA_VERSION = 2

QUEUED, RUNNING, SUCCEEDED, FAILED = "queued", "running", "succeeded", "failed"
FINAL = (SUCCEEDED, FAILED)
STATUSES = (QUEUED, RUNNING, SUCCEEDED, FAILED)
#: a job whose worker was lost this many times is failed instead of re-run (e.g. it kills
#: its worker by running out of memory)
MAX_ATTEMPTS = 4


def now() -> dt.datetime:
    return dt.datetime.now(dt.timezone.utc).replace(tzinfo=None)


def new_id() -> str:
    return uuid.uuid4().hex


# one core per worker process: Blosc's own threads would compete with the other workers, and
# threads started before a prefork pool forks are not fork-safe
numcodecs.blosc.use_threads = False
NPZ_CODEC = Blosc(cname="lz4", clevel=1, shuffle=Blosc.SHUFFLE, typesize=8)
_ZIP_MAGIC = b"PK\x03\x04"


class CompressedNpz(TypeDecorator):
    """An NPZ file stored Blosc-compressed (LZ4 on byte-shuffled 8-byte words).

    float64 samples do not compress as a stream (zlib: 10-15 % in ~50 ms per result), but
    shuffled, their sign/exponent bytes do: 25 % smaller in ~1 ms, which pays for itself in
    the database write.  Python code always sees the plain NPZ bytes; rows written before
    schema version 2 (plain NPZ, recognised by the ZIP signature) are read as they are.
    """

    impl = LargeBinary
    cache_ok = True

    def process_bind_param(self, value: bytes | None, dialect) -> bytes | None:
        return None if value is None else bytes(NPZ_CODEC.encode(value))

    def process_result_value(self, value: bytes | None, dialect) -> bytes | None:
        if value is None or bytes(value[:4]) == _ZIP_MAGIC:
            return value
        return bytes(NPZ_CODEC.decode(value))


class Base(DeclarativeBase):
    type_annotation_map = {dict[str, Any]: JSON, list[Any]: JSON}


class Meta(Base):
    __tablename__ = "dualrotor_meta"
    key: Mapped[str] = mapped_column(String(64), primary_key=True)
    value: Mapped[str] = mapped_column(String(200))


class Study(Base):
    __tablename__ = "studies"
    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    name: Mapped[str] = mapped_column(String(200))
    spec: Mapped[dict[str, Any]]                       # the submitted items, as validated
    n_items: Mapped[int] = mapped_column(Integer)
    expanded: Mapped[bool] = mapped_column(default=False)
    error: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[dt.datetime] = mapped_column(default=now, index=True)


class Sweep(Base):
    __tablename__ = "sweeps"
    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    name: Mapped[str] = mapped_column(String(200))
    study_id: Mapped[str | None] = mapped_column(ForeignKey("studies.id"), index=True)
    study_index: Mapped[int | None] = mapped_column(Integer)     # item number within its study
    base: Mapped[dict[str, Any]]                       # validated base scenario (JSON form)
    axes: Mapped[list[Any]]                            # [{"path": ..., "values": [...]}, ...]
    n_points: Mapped[int] = mapped_column(Integer)
    queue: Mapped[str] = mapped_column(String(32))
    expanded: Mapped[bool] = mapped_column(default=False)
    error: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[dt.datetime] = mapped_column(default=now, index=True)


class Job(Base):
    __tablename__ = "jobs"
    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    scenario_hash: Mapped[str] = mapped_column(String(64), unique=True)
    name: Mapped[str] = mapped_column(String(200))
    scenario: Mapped[dict[str, Any]]
    status: Mapped[str] = mapped_column(String(16), default=QUEUED, index=True)
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    queue: Mapped[str] = mapped_column(String(32))
    task_id: Mapped[str | None] = mapped_column(String(64))
    worker: Mapped[str | None] = mapped_column(String(200))
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    error: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[dt.datetime] = mapped_column(default=now, index=True)
    queued_at: Mapped[dt.datetime] = mapped_column(default=now)
    sent_at: Mapped[dt.datetime | None]            # its task message reached the broker
    started_at: Mapped[dt.datetime | None]
    heartbeat_at: Mapped[dt.datetime | None]
    finished_at: Mapped[dt.datetime | None]
    duration_s: Mapped[float | None] = mapped_column(Float)        # wall time of the simulation


class Result(Base):
    __tablename__ = "results"
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id"), primary_key=True)
    npz: Mapped[bytes] = mapped_column(CompressedNpz)
    fingerprint: Mapped[dict[str, Any]]
    summary: Mapped[dict[str, Any]]
    size_bytes: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[dt.datetime] = mapped_column(default=now)


class SweepPoint(Base):
    __tablename__ = "sweep_points"
    sweep_id: Mapped[str] = mapped_column(ForeignKey("sweeps.id"), primary_key=True)
    index: Mapped[int] = mapped_column(Integer, primary_key=True)
    values: Mapped[list[Any]]                          # the axis values of this point
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id"), index=True)


class StudyJob(Base):
    __tablename__ = "study_jobs"
    study_id: Mapped[str] = mapped_column(ForeignKey("studies.id"), primary_key=True)
    index: Mapped[int] = mapped_column(Integer, primary_key=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id"), index=True)


class Measurement(Base):
    """An uploaded, validated measurement: its channels (NPZ, SI units), fingerprint and facts."""

    __tablename__ = "measurements"
    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    name: Mapped[str] = mapped_column(String(200))
    npz: Mapped[bytes] = mapped_column(CompressedNpz)
    fingerprint: Mapped[dict[str, Any]]
    omega_L: Mapped[float] = mapped_column(Float)
    omega_H: Mapped[float] = mapped_column(Float)
    sample_rate: Mapped[float] = mapped_column(Float)
    n_samples: Mapped[int] = mapped_column(Integer)
    channels: Mapped[list[Any]]
    source: Mapped[dict[str, Any]]                     # format, file name, units, segment, warnings
    size_bytes: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[dt.datetime] = mapped_column(default=now, index=True)


class Diagnosis(Base):
    """A diagnosis of a measurement: its library spec, the imbalance calibration so far
    (``state``) and, once calibrated, the study of library simulations."""

    __tablename__ = "diagnoses"
    id: Mapped[str] = mapped_column(String(32), primary_key=True, default=new_id)
    measurement_id: Mapped[str] = mapped_column(ForeignKey("measurements.id"), index=True)
    study_id: Mapped[str | None] = mapped_column(ForeignKey("studies.id"))
    spec: Mapped[dict[str, Any]]                       # grid and simulation settings, as validated
    state: Mapped[dict[str, Any]]                      # stage, calibration runs, fitted imbalance
    version: Mapped[int] = mapped_column(Integer, default=0)
    error: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[dt.datetime] = mapped_column(default=now, index=True)
    updated_at: Mapped[dt.datetime] = mapped_column(default=now)
