"""A result's arrays: what the storage policy keeps, written to the artifact store channel by
channel, and read back one channel (or a time window of one) at a time.

Storage policies (a request's top-level ``storage`` field, outside the scenario, so it does not
change the result's hash; a job keeps the policy of the request that created it):

- ``full``: ``t`` and every channel at the scenario's sample rate (default of single runs and
  sweeps);
- ``decimated``: every channel at ``sample_rate`` (the scenario's rate divided by the whole
  number ``q = floor(scenario rate / sample_rate)``, anti-aliased by a polyphase FIR; blade
  contact counts are taken every q-th sample, as they are counts), optionally only in the
  ``window`` [t_start, t_end] of simulated time [s];
- ``fingerprint``: no arrays, only the fingerprint and summary (the default of studies: an
  analyst reads a study as a table of features, and any point's arrays are recomputed on
  demand from its stored scenario, since runs are reproducible).

The fingerprint and summary are always computed from the full-rate run, whatever is kept.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
from scipy.signal import resample_poly

from sim_core.result import SimulationResult

from .artifacts import ArtifactStore, decode_array, encode_array
from .store import Job, Result, Store

FULL, DECIMATED, FINGERPRINT = "full", "decimated", "fingerprint"
POLICIES = (FULL, DECIMATED, FINGERPRINT)
#: the policy of single runs and sweeps, and of studies (see the module docstring)
DEFAULT_STORAGE = {"policy": FULL}
STUDY_DEFAULT_STORAGE = {"policy": FINGERPRINT}
TIME = "t"
#: the once-per-turn pulse channels (keyphasor_L, keyphasor_H), decimated by block maximum
KEYPHASOR_PREFIX = "keyphasor_"


class ArraysNotStored(LookupError):
    """The result keeps no arrays (or not these): recompute them (POST .../arrays)."""


def storage_errors(storage: dict[str, Any], simulation: dict[str, Any], prefix: str = "storage"
                   ) -> list[tuple[str, str]]:
    """What a decimated policy asks that this scenario's run cannot give (rate, window)."""
    if storage["policy"] != DECIMATED:
        return []
    errors = []
    rate, start, end = float(simulation["sample_rate"]), float(simulation["discard"]), float(simulation["duration"])
    if storage["sample_rate"] > rate:
        errors.append((f"{prefix}.sample_rate", f"{storage['sample_rate']} Hz is above the scenario's "
                                                f"simulation.sample_rate ({rate} Hz)"))
    window = storage.get("window")
    if window is not None and (window[0] < start or window[1] > end):
        errors.append((f"{prefix}.window", f"must lie within [simulation.discard, simulation.duration] = "
                                           f"[{start}, {end}] s"))
    return errors


def kept_arrays(result: SimulationResult, storage: dict[str, Any]) -> tuple[float, dict[str, np.ndarray]]:
    """(kept sample rate [Hz], arrays ``t`` and channels) of a result under a policy."""
    if storage["policy"] == FINGERPRINT:
        return result.sample_rate, {}
    arrays = {TIME: result.t, **result.channels}
    if storage["policy"] == FULL:
        return result.sample_rate, arrays
    q = max(1, math.floor(result.sample_rate / storage["sample_rate"]))
    kept = {}
    for name, values in arrays.items():
        if q == 1 or name == TIME or name.endswith(".contacts"):
            kept[name] = values[::q]
        elif name.startswith(KEYPHASOR_PREFIX):
            kept[name] = _kept_pulses(values, q)
        else:
            kept[name] = resample_poly(values, 1, q)[: (values.size + q - 1) // q]
    window = storage.get("window")
    if window is not None:
        inside = (kept[TIME] >= window[0]) & (kept[TIME] <= window[1])
        kept = {name: values[inside] for name, values in kept.items()}
    return result.sample_rate / q, kept


def _kept_pulses(pulse: np.ndarray, q: int) -> np.ndarray:
    """A keyphasor pulse channel kept every q-th sample: kept sample j holds the largest
    pulse of the original samples after kept sample j - 1 up to it, so each event still
    marks the first kept sample at or after it (a filter would smear the pulse away)."""
    last = (pulse.size - 1) // q
    if last == 0:
        return pulse[:1].copy()
    starts = np.concatenate([[0], np.arange(1, last * q, q)])
    return np.maximum.reduceat(pulse[: last * q + 1], starts)


def save_result(store: Store, artifacts: ArtifactStore, job: Job, task_id: str, result: SimulationResult,
                fingerprint: dict[str, Any], summary: dict[str, Any], duration_s: float) -> bool:
    """Write the kept arrays (one object per array, before the row, so that a stored row's
    arrays are always there) and store the result; False if it was already stored."""
    manifest = _write_arrays(artifacts, job, result)
    return store.finish(job.id, task_id, b"", fingerprint, summary, duration_s, manifest)


def replace_arrays(store: Store, artifacts: ArtifactStore, job: Job, result: SimulationResult) -> None:
    """Recomputed arrays of a stored result (its policy is the job's, now)."""
    manifest = _write_arrays(artifacts, job, result)
    store.set_result_arrays(job.id, manifest)


def _write_arrays(artifacts: ArtifactStore, job: Job, result: SimulationResult) -> dict[str, Any]:
    """Put the arrays the job's policy keeps; their manifest (what the row records)."""
    storage = job.storage or DEFAULT_STORAGE
    rate, arrays = kept_arrays(result, storage)
    sizes = {}
    for name, values in arrays.items():
        data = encode_array(values)
        artifacts.put(job.id, name, data)
        sizes[name] = len(data)
    n = int(arrays[TIME].size) if arrays else 0
    t0 = float(arrays[TIME][0]) if n else None
    return {"store": artifacts.kind, "storage": storage, "sample_rate": rate, "n_samples": n, "t0": t0,
                  "bytes": sizes, "info": result.info}


def stored_names(row: Result) -> list[str]:
    """Names of the channels a result keeps in the artifact store (none for a result stored
    before it: those predate the speed and keyphasor channels, the only optional ones)."""
    return [] if row.artifacts is None else [n for n in row.artifacts.get("bytes", {}) if n != TIME]


def arrays_stored(row: Result) -> bool:
    """Whether the result keeps arrays (a result of before the artifact store keeps its NPZ)."""
    return row.artifacts is None or bool(row.artifacts.get("bytes"))


def read_result(store: Store, artifacts: ArtifactStore, job: Job, row: Result, channels: list[str] | None = None,
                window: tuple[float, float] | None = None) -> SimulationResult:
    """The result with ``t`` and only the listed channels decoded (all when None), within the
    time ``window`` [s] if given; ArraysNotStored when the policy kept none of them, KeyError
    for a channel the result lacks."""
    if row.artifacts is None:           # stored before schema version 3: an NPZ in the row
        legacy = store.get_result(job.id, with_arrays=True)
        result = SimulationResult.from_npz(legacy.npz, channels)
        return _in_window(result, window)
    manifest = row.artifacts
    stored = manifest.get("bytes", {})
    if not stored:
        raise ArraysNotStored(f"simulation {job.id} was stored with storage={manifest['storage']['policy']}: "
                              "it keeps its fingerprint and summary only")
    names = [n for n in stored if n != TIME] if channels is None else channels
    missing = [n for n in names if n not in stored]
    if missing:
        raise KeyError(", ".join(missing))
    t = decode_array(artifacts.get(job.id, TIME))
    lo, hi = _window_slice(t, window)
    scenario = dict(job.scenario)
    # answers read the rate of the arrays from the scenario: a decimated result's is lower
    scenario["simulation"] = {**scenario["simulation"], "sample_rate": manifest["sample_rate"]}
    return SimulationResult(t=t[lo:hi], channels=StoredChannels(artifacts, job.id, names, lo, hi),
                            scenario=scenario, info={**manifest.get("info", {}), "storage": manifest["storage"]})


class StoredChannels(Mapping):
    """A result's channels, each read and decoded when it is looked up and not kept: an answer
    that goes through the channels one at a time holds one channel at a time."""

    def __init__(self, artifacts: ArtifactStore, result_id: str, names: list[str], lo: int, hi: int):
        self.artifacts, self.result_id, self.names, self.lo, self.hi = artifacts, result_id, names, lo, hi

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise KeyError(name)
        return decode_array(self.artifacts.get(self.result_id, name))[self.lo:self.hi]

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.names)


def _window_slice(t: np.ndarray, window: tuple[float, float] | None) -> tuple[int, int]:
    if window is None:
        return 0, t.size
    return int(np.searchsorted(t, window[0], "left")), int(np.searchsorted(t, window[1], "right"))


def _in_window(result: SimulationResult, window: tuple[float, float] | None) -> SimulationResult:
    lo, hi = _window_slice(result.t, window)
    if (lo, hi) == (0, result.t.size):
        return result
    return SimulationResult(t=result.t[lo:hi], channels={n: v[lo:hi] for n, v in result.channels.items()},
                            scenario=result.scenario, info=result.info)


def delete_arrays(artifacts: ArtifactStore, job_id: str, row: Result | None) -> None:
    """Remove a result's objects (those its manifest lists)."""
    if row is not None and row.artifacts:
        for name in row.artifacts.get("bytes", {}):
            artifacts.delete(job_id, name)
