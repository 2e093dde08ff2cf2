"""What an upload becomes: the options of a reading, its limits, the error classes and the
measured record itself (channels in SI units at one operating point: not a simulation)."""

from __future__ import annotations

import io
import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from sim_core.result import read_npz
from sim_core.signatures import DISPLACEMENT_CHANNELS, STATIONS, fingerprint

DISPLACEMENT_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
SPEED_UNITS = {"rad/s": 1.0, "rpm": 2.0 * math.pi / 60.0, "hz": 2.0 * math.pi}
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
SPEED_CHANNELS = ("omega_L", "omega_H")
#: once-per-turn pulse columns, kept as channels of the same names
KEYPHASOR_CHANNELS = ("keyphasor_L", "keyphasor_H")
#: a varying-speed record keeps its speed column ``omega_L`` as the channel ``speed_L``
SPEED_CHANNEL_OF = {"omega_L": "speed_L", "omega_H": "speed_H"}
SPEED_MODES = ("constant", "varying")
TIME_NAMES = ("t", "time")
GAP_MODES = ("refuse", "drop")
OFFSET_MODES = ("absolute", "ac")
#: at most this many rows are listed in one error message
MAX_LISTED = 5


@dataclass(frozen=True)
class Limits:
    """Bounds of an accepted measurement (see :mod:`services.ingest`)."""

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


@dataclass(frozen=True)
class Options:
    """How to read a file: its name, units and renames, the constant speeds [rad/s] when the
    file has no speed column, what to do with gaps and offsets, and the limits."""

    name: str = "measurement"
    units: Mapping[str, str] | None = None
    channel_map: Mapping[str, str | None] | None = None
    omega_L: float | None = None
    omega_H: float | None = None
    gaps: str = "refuse"
    offsets: str = "absolute"
    speed: str = "constant"
    limits: Limits = Limits()


class MeasurementError(ValueError):
    """An upload that cannot be accepted; ``errors`` lists (path, reason) pairs."""

    def __init__(self, errors: list[tuple[str, str]]):
        self.errors = errors
        super().__init__("; ".join(f"{p}: {m}" for p, m in errors))


class MeasurementTooLarge(MeasurementError):
    """A size limit (bytes, rows, channels) is exceeded: HTTP 413 rather than 422."""


def unit_key(unit: str) -> str:
    key = unit.strip().replace(" ", "").lower()
    return {"µm": "um", "μm": "um", "micron": "um", "microns": "um", "rad/sec": "rad/s"}.get(key, key)


def unit_factor(table: Mapping[str, float], unit: str) -> float | None:
    return table.get(unit_key(unit))


@dataclass
class MeasuredRecord:
    """A validated measurement: displacement channels [m] on a uniform time grid [s] at one
    operating point [rad/s] (a varying-speed record: its mean speeds, with its ``speed_L`` /
    ``speed_H`` [rad/s] and ``keyphasor_L`` / ``keyphasor_H`` [-] channels).  It has what
    :func:`sim_core.signatures.fingerprint` and the API's answers read (``t``, ``channels``, ``sample_rate``, ``omega_L``, ``omega_H``,
    ``info``), so the signatures are the simulations' own code."""

    t: np.ndarray
    channels: dict[str, np.ndarray]
    omega_L: float
    omega_H: float
    sample_rate: float
    name: str
    offsets: str = "absolute"
    source: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def info(self) -> dict[str, Any]:
        """Run facts of a simulation (bearing lines); a measurement has none."""
        return {}

    @property
    def channel_names(self) -> list[str]:
        return sorted(self.channels)

    def fingerprint(self) -> dict[str, Any]:
        """:func:`fingerprint`; offsets blanked for AC-coupled probes (their means are unknown)."""
        fp = fingerprint(self)
        if self.offsets == "ac":
            for name in DISPLACEMENT_CHANNELS:
                fp[f"{name}.mean"] = None
                fp[f"{name}.max_abs"] = None
        return fp

    def facts(self) -> dict[str, Any]:
        return {"name": self.name, "omega_L": self.omega_L, "omega_H": self.omega_H, "sample_rate": self.sample_rate,
                "offsets": self.offsets, "source": self.source, "warnings": self.warnings}

    def to_npz_bytes(self) -> bytes:
        """NPZ file: ``t``, every channel [m] and ``measurement`` (the facts, a JSON string)."""
        buf = io.BytesIO()
        np.savez_compressed(buf, t=self.t, **self.channels, measurement=np.array(json.dumps(self.facts())))
        return buf.getvalue()

    @classmethod
    def from_npz_bytes(cls, data: bytes, channels: list[str] | None = None) -> "MeasuredRecord":
        """A stored measurement with the listed channels (all when None)."""
        t, arrays, meta = read_npz(data, ("measurement",), channels)
        facts = meta["measurement"]
        return cls(t=t, channels=arrays, omega_L=facts["omega_L"], omega_H=facts["omega_H"],
                   sample_rate=facts["sample_rate"], name=facts["name"], offsets=facts["offsets"],
                   source=facts["source"], warnings=facts["warnings"])
