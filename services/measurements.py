"""Measurements in the store: a validated record in, a stored row back out as a record."""

from __future__ import annotations

from sim_core.result import read_npz
from sim_core.json_safe import jsonable

from .ingest import MeasuredRecord
from .store import Measurement, Store


def store_measurement(store: Store, record: MeasuredRecord) -> Measurement:
    """Store a record with its fingerprint; its facts (source, warnings) go with the row."""
    source = dict(record.source, warnings=record.warnings)
    return store.add_measurement(record.name, record.to_npz_bytes(), jsonable(record.fingerprint()), record.omega_L,
                                 record.omega_H, record.sample_rate, int(record.t.size), record.channel_names,
                                 jsonable(source))


def record_of(row: Measurement, channels: list[str]) -> MeasuredRecord:
    """The record of a stored measurement with the listed channels read; the facts come from
    the row, so rows stored in any NPZ layout read alike."""
    t, arrays, _ = read_npz(row.npz, ("measurement", "scenario", "info"), channels)
    return MeasuredRecord(t=t, channels=arrays, omega_L=row.omega_L, omega_H=row.omega_H,
                          sample_rate=row.sample_rate, name=row.name,
                          offsets=row.source.get("offsets", "absolute"), source=row.source,
                          warnings=row.source.get("warnings", []))
