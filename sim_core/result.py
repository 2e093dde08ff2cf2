"""The result of a time simulation: a time vector, named channels, the scenario and run facts.

Channel names are ``{station}.{x|y}`` in metres for every station (``LP_turbine_disc.x``,
``inner_casing.y``, ``bearing3_pedestal.x``, ...) and, per turbine rotor ``L``/``H``,
``rub_L.force`` (magnitude of the resultant normal blade force on the disc, N) and
``rub_L.contacts`` (blades in contact, -), and per rotor ``speed_L`` (its speed, rad/s) and
``keyphasor_L`` (once-per-turn pulse, -: 1.0 on the first sample at or after each turn of
the rotor's angle, :mod:`sim_core.speed_profile`).  Channels are sampled at
``simulation.sample_rate`` after ``simulation.discard``.

An ensemble run (``simulation.ensemble.size`` > 1) keeps member 1 in ``channels`` (so every
reader of a single run reads it unchanged) and members 2.. in ``members``, the same
channel names each.  ``warnings`` lists the validity flags of the run as
``{"code", "message", "time_s", "channel"}`` (time [s] and channel may be None; the codes
in docs/model.md, "Validity warnings").

NPZ layout: ``t``, every channel of member 1 under its name, member k's under
``member{k}/{name}``, and ``scenario`` and ``info`` as JSON strings, the warnings inside
``info`` (key ``warnings``), so a single run's file has the keys it always had.  Files
written before ensembles and warnings existed read as one member without warnings.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: NPZ key prefix of the channels of ensemble member k (k >= 2)
MEMBER_PREFIX = "member"

#: unit of each channel suffix (or name, for the speed and keyphasor channels)
CHANNEL_UNITS = {"x": "m", "y": "m", "force": "N", "contacts": "-", "speed_L": "rad/s", "speed_H": "rad/s",
                 "keyphasor_L": "-", "keyphasor_H": "-"}


def channel_unit(name: str) -> str:
    return CHANNEL_UNITS.get(name.rsplit(".", 1)[-1], "-")


@dataclass
class SimulationResult:
    t: np.ndarray                                   # [s]
    channels: dict[str, np.ndarray]
    scenario: dict[str, Any]                        # the validated scenario (JSON form)
    info: dict[str, Any] = field(default_factory=dict)
    members: list[dict[str, np.ndarray]] = field(default_factory=list)   # ensemble members 2..
    warnings: list[dict[str, Any]] = field(default_factory=list)

    @property
    def ensemble_size(self) -> int:
        return 1 + len(self.members)

    def member_channels(self) -> list[dict[str, np.ndarray]]:
        """The channels of every member, member 1 first."""
        return [self.channels] + self.members

    def add_warning(self, code: str, message: str, time_s: float | None = None,
                    channel: str | None = None) -> None:
        self.warnings.append({"code": code, "message": message, "time_s": time_s, "channel": channel})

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
                "reduction": info.get("reduction"), "ensemble_size": self.ensemble_size,
                "ensemble_fingerprint": info.get("ensemble_fingerprint"),
                "member_fingerprints": info.get("member_fingerprints"), "step_check": info.get("step_check"),
                "warnings": self.warnings}

    def to_npz_bytes(self, compressed: bool = True) -> bytes:
        """The NPZ file: ``t``, every channel, ``scenario``, ``info`` and ``warnings`` (JSON strings).

        ``compressed=False`` is for the store, which compresses the file itself (Blosc on
        shuffled bytes, ~1 ms): zlib shrinks float64 vibration samples by only 10-25 % and
        costs ~50-80 ms per 1 s result.
        """
        buf = io.BytesIO()
        save = np.savez_compressed if compressed else np.savez
        members = {f"{MEMBER_PREFIX}{k}/{name}": values for k, channels in enumerate(self.members, start=2)
                   for name, values in channels.items()}
        save(buf, t=self.t, **self.channels, **members, scenario=np.array(json.dumps(self.scenario)),
             info=np.array(json.dumps(dict(self.info, warnings=self.warnings))))
        return buf.getvalue()

    def save_npz(self, path: str) -> None:
        with open(path, "wb") as fh:
            fh.write(self.to_npz_bytes())

    @classmethod
    def from_npz(cls, source: str | bytes | io.BytesIO, channels: list[str] | None = None) -> "SimulationResult":
        """A saved result with the listed ``channels`` read (all when None, with every ensemble
        member's; only member 1's when listed; KeyError for one the file lacks)."""
        t, arrays, meta = read_npz(source, ("scenario", "info"), channels)
        info = dict(meta.get("info", {}))
        warnings = info.pop("warnings", [])
        own: dict[str, np.ndarray] = {}
        members: dict[int, dict[str, np.ndarray]] = {}
        for key, values in arrays.items():
            if key.startswith(MEMBER_PREFIX) and "/" in key:
                member, name = key.split("/", 1)
                members.setdefault(int(member[len(MEMBER_PREFIX):]), {})[name] = values
            else:
                own[key] = values
        return cls(t=t, channels=own, scenario=meta["scenario"], info=info,
                   members=[members[k] for k in sorted(members)], warnings=warnings)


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
