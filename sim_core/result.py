"""The result of a time simulation: a time vector, named channels, the scenario and run facts.

Channel names are ``{station}.{x|y}`` in metres for every station (``LP_turbine_disc.x``,
``inner_casing.y``, ``bearing3_pedestal.x``, ...) and, per turbine rotor ``L``/``H``,
``rub_L.force`` (magnitude of the resultant normal blade force on the disc, N) and
``rub_L.contacts`` (blades in contact, -).  Channels are sampled at
``simulation.sample_rate`` after ``simulation.discard``.  ``warnings`` lists what makes the
result doubtful though it succeeded: ``{"code", "message", "time_s", "channel"}`` dicts
(``time_s`` [s] and ``channel`` may be None; codes in docs/model.md, "Validity warnings").
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: unit of each channel suffix
CHANNEL_UNITS = {"x": "m", "y": "m", "force": "N", "contacts": "-"}


def channel_unit(name: str) -> str:
    return CHANNEL_UNITS.get(name.rsplit(".", 1)[-1], "-")


@dataclass
class SimulationResult:
    t: np.ndarray                                   # [s]
    channels: dict[str, np.ndarray]
    scenario: dict[str, Any]                        # the validated scenario (JSON form)
    info: dict[str, Any] = field(default_factory=dict)
    warnings: list[dict[str, Any]] = field(default_factory=list)

    @property
    def omega_L(self) -> float:
        return float(self.scenario["operating"]["omega_L"])

    @property
    def omega_H(self) -> float:
        return float(self.scenario["operating"]["omega_H"])

    @property
    def sample_rate(self) -> float:
        return float(self.scenario["simulation"]["sample_rate"])

    def stations(self) -> list[str]:
        return sorted({n.rsplit(".", 1)[0] for n in self.channels if n.endswith((".x", ".y"))
                       and not n.startswith("rub_")})

    def summary(self) -> dict[str, Any]:
        """Peak and RMS per channel (with unit), rub facts per rotor, the run facts and the warnings."""
        channels = {}
        for name, values in self.channels.items():
            channels[name] = {"peak": float(np.max(np.abs(values))) if values.size else 0.0,
                              "rms": float(np.sqrt(np.mean(values**2))) if values.size else 0.0,
                              "unit": channel_unit(name)}
        rub = {}
        for rotor in ("rub_L", "rub_H"):
            contacts = self.channels[f"{rotor}.contacts"]
            rub[rotor] = {"rms_force_N": channels[f"{rotor}.force"]["rms"],
                          "contact_fraction": float(np.mean(contacts > 0)) if contacts.size else 0.0,
                          "peak_force_N": channels[f"{rotor}.force"]["peak"]}
        info = self.info
        return {"scenario": self.scenario.get("name"), "channels": channels, "rub": rub,
                "wall_time_s": info.get("wall_time_s"), "steps": info.get("steps"), "step_s": info.get("step"),
                "method": info.get("method"), "transient": info.get("transient"),
                "reduction": info.get("reduction"), "warnings": list(self.warnings)}

    def to_npz_bytes(self, compressed: bool = True) -> bytes:
        """The NPZ file: ``t``, every channel, ``scenario``, ``info`` and ``warnings`` (JSON strings).

        ``compressed=False`` is for the store, which compresses the file itself (Blosc on
        shuffled bytes, ~1 ms): zlib shrinks float64 vibration samples by only 10-25 % and
        costs ~50-80 ms per 1 s result.
        """
        buf = io.BytesIO()
        save = np.savez_compressed if compressed else np.savez
        save(buf, t=self.t, **self.channels, scenario=np.array(json.dumps(self.scenario)),
             info=np.array(json.dumps(self.info)), warnings=np.array(json.dumps(self.warnings)))
        return buf.getvalue()

    def save_npz(self, path: str) -> None:
        with open(path, "wb") as fh:
            fh.write(self.to_npz_bytes())

    @classmethod
    def from_npz(cls, source: str | bytes | io.BytesIO, channels: list[str] | None = None) -> "SimulationResult":
        """A saved result with the listed ``channels`` read (all when None; KeyError for one
        the file lacks)."""
        t, arrays, meta = read_npz(source, ("scenario", "info", "warnings"), channels)
        return cls(t=t, channels=arrays, scenario=meta["scenario"], info=meta.get("info", {}),
                   warnings=meta.get("warnings", []))


def read_npz(source: str | bytes | io.BytesIO, json_entries: tuple[str, ...], channels: list[str] | None = None
             ) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, Any]]:
    """The one NPZ decoder of results and measurements: ``t``, the listed ``channels`` (all
    arrays but ``t`` and the JSON entries when None) and the ``json_entries`` present, parsed
    (0-d string arrays holding JSON).  No pickles."""
    if isinstance(source, bytes):
        source = io.BytesIO(source)
    with np.load(source, allow_pickle=False) as data:
        meta = {k: json.loads(str(data[k])) for k in json_entries if k in data.files}
        names = [k for k in data.files if k != "t" and k not in json_entries] if channels is None else channels
        missing = [n for n in names if n not in data.files]
        if missing:
            raise KeyError(", ".join(missing))
        return data["t"], {n: data[n] for n in names}, meta
