"""Measurement files written from a simulation: CSV in the readers' format, and recordings
with sensor noise (the examples, the benchmarks and the tests use them)."""

from __future__ import annotations

import io
from typing import Mapping, Sequence

import numpy as np

from sim_core.result import SimulationResult

from .records import DISPLACEMENT_UNITS, SPEED_UNITS, unit_key


def to_csv(t: np.ndarray, channels: Mapping[str, np.ndarray], unit: str = "um",
           speeds: Mapping[str, np.ndarray] | None = None, speed_unit: str = "rad/s") -> str:
    """CSV text in the CSV reader's format: ``t [s]``, the channels in ``unit``, then speeds."""
    factor = DISPLACEMENT_UNITS[unit_key(unit)]
    names = list(channels)
    header = ["t [s]"] + [f"{n} [{unit}]" for n in names]
    columns = [np.asarray(t, dtype=float)] + [np.asarray(channels[n], dtype=float) / factor for n in names]
    formats = ["%.9f"] + ["%.7g"] * len(names)
    for key, values in (speeds or {}).items():
        header.append(f"{key} [{speed_unit}]")
        columns.append(np.asarray(values, dtype=float) / SPEED_UNITS[unit_key(speed_unit)])
        formats.append("%.7g")
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack(columns), fmt=formats, delimiter=",", header=",".join(header), comments="")
    return buf.getvalue()


def synthetic_recording(result: SimulationResult, channels: Sequence[str], noise: float = 0.02, seed: int = 0,
                        unit: str = "um", speed_columns: bool = False, speed_noise: float = 0.0005,
                        reported_speeds: tuple[float, float] | None = None) -> str:
    """A simulation written as a probe recording would be: the chosen ``channels`` only, white
    sensor noise of ``noise`` x each channel's RMS (about its mean), in ``unit``.

    ``reported_speeds`` are the speeds the recording states (default: the simulated ones);
    with ``speed_columns`` they are written as ``omega_L``/``omega_H`` columns in rpm with
    ``speed_noise`` relative white noise, else the caller passes them as constants.
    """
    rng = np.random.default_rng(seed)
    out = {}
    for name in channels:
        x = np.asarray(result.channels[name], dtype=float)
        rms = float(np.std(x))
        out[name] = x + noise * rms * rng.standard_normal(x.size)
    speeds = None
    if speed_columns:
        wL, wH = reported_speeds or (result.omega_L, result.omega_H)
        n = result.t.size
        speeds = {"omega_L": wL * (1.0 + speed_noise * rng.standard_normal(n)),
                  "omega_H": wH * (1.0 + speed_noise * rng.standard_normal(n))}
    return to_csv(result.t, out, unit=unit, speeds=speeds, speed_unit="rpm")
