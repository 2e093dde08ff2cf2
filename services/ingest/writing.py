"""Measurement files written from a simulation: CSV in the readers' format (a stored result
streamed block by block, for the API's download; a result in memory), and recordings with
sensor noise (the examples, the benchmarks and the tests use them)."""

from __future__ import annotations

import io
import math
from typing import Callable, Iterator, Mapping, Sequence

import numpy as np

from sim_core.resampling import RateChange
from sim_core.result import SimulationResult, channel_unit
from sim_core.signatures import ORBIT_DISCS, SPECTRAL_CHANNELS

from .records import DISPLACEMENT_UNITS, SPEED_UNITS, unit_key

#: the channels a CSV download holds by default: those the fingerprint's spectra and orbits
#: read (both axes of the turbine discs, x of the pedestals and casings), all model channels
#: the measurement reader accepts
PROBE_CHANNELS = tuple(dict.fromkeys([*(f"{disc}.{axis}" for disc, _ in ORBIT_DISCS for axis in "xy"),
                                      *SPECTRAL_CHANNELS]))
#: a CSV download's default rate is the stored rate divided by the largest integer that keeps it
#: at least this [Hz] ...
CSV_RATE = 2000.0
#: ... and at least this many times the 2X line of the faster shaft (the reader wants 5) [-]
CSV_RATE_PER_2X = 10.0
#: output rows per block read and resampled (a block of every column is held at a time) [-]
CSV_BLOCK_ROWS = 2 ** 16
#: rows per piece of text sent (Python floats and strings cost ~10 x the array) [-]
CSV_TEXT_ROWS = 2 ** 12


def default_csv_rate(stored_rate: float, omega_L: float, omega_H: float) -> float:
    """The rate of a CSV download without ``sample_rate`` [Hz]: the stored rate divided by the
    largest integer that keeps it at least :data:`CSV_RATE` and :data:`CSV_RATE_PER_2X` x the
    2X line of the faster shaft, so that the default file of a default-length run fits the
    upload limit and is accepted back as a measurement."""
    floor = max(CSV_RATE, CSV_RATE_PER_2X * 2.0 * max(abs(omega_L), abs(omega_H)) / (2.0 * math.pi))
    return stored_rate / max(1, math.floor(stored_rate / floor))


def result_csv(read: Callable[[str, int, int], np.ndarray], n: int, sample_rate: float, channels: Sequence[str],
               speeds: Mapping[str, float], change: RateChange, start: int = 0, stop: int | None = None,
               block_rows: int = CSV_BLOCK_ROWS) -> Iterator[str]:
    """A stored result as CSV in the CSV reader's format, one block of rows at a time.

    ``read(name, a, b)`` gives samples ``a .. b - 1`` of channel ``name`` (``t`` included) of
    the ``n`` stored at ``sample_rate`` [Hz].  The file holds samples ``start .. stop - 1``
    at the rate ``change`` makes: a header ``t [s]``, ``{channel} [{unit}]`` (SI: m, N, -)
    and ``{speed} [rad/s]`` for each of ``speeds`` (constant columns: the reader's speed
    channels), then one row per sample, floats written exactly (shortest repr).
    """
    stop = n if stop is None else stop
    count = change.output_count(stop - start)
    header = ["t [s]", *(f"{name} [{channel_unit(name)}]" for name in channels), *(f"{k} [rad/s]" for k in speeds)]
    yield ",".join(header) + "\n"
    step = max(change.up, block_rows - block_rows % change.up)
    t0 = float(read("t", start, start + 1)[0])
    interval = change.down / (change.up * sample_rate)
    for k0 in range(0, count, step):
        k1 = min(k0 + step, count)
        # computed times to the picosecond: 0.2916, not 0.29159999999999997
        t = read("t", start + k0, start + k1) if change.identity else np.round(t0 + np.arange(k0, k1) * interval, 12)
        columns = [t, *(change.block(lambda a, b, name=name: read(name, a, b), n, start, k0, k1) for name in channels),
                   *(np.full(k1 - k0, float(w)) for w in speeds.values())]
        table = np.column_stack(columns)
        for row0 in range(0, table.shape[0], CSV_TEXT_ROWS):
            yield "".join(",".join(map(repr, row)) + "\n" for row in table[row0:row0 + CSV_TEXT_ROWS].tolist())


def to_csv(t: np.ndarray, channels: Mapping[str, np.ndarray], unit: str = "um",
           speeds: Mapping[str, np.ndarray] | None = None, speed_unit: str = "rad/s",
           pulses: Mapping[str, np.ndarray] | None = None) -> str:
    """CSV text in the CSV reader's format: ``t [s]``, the channels in ``unit``, then speeds,
    then the keyphasor pulse channels (``keyphasor_L [-]``)."""
    factor = DISPLACEMENT_UNITS[unit_key(unit)]
    names = list(channels)
    header = ["t [s]"] + [f"{n} [{unit}]" for n in names]
    columns = [np.asarray(t, dtype=float)] + [np.asarray(channels[n], dtype=float) / factor for n in names]
    formats = ["%.9f"] + ["%.7g"] * len(names)
    for key, values in (speeds or {}).items():
        header.append(f"{key} [{speed_unit}]")
        columns.append(np.asarray(values, dtype=float) / SPEED_UNITS[unit_key(speed_unit)])
        formats.append("%.7g")
    for key, values in (pulses or {}).items():
        header.append(f"{key} [-]")
        columns.append(np.asarray(values, dtype=float))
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
