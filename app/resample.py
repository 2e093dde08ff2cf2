"""Shrinking long arrays for an answer without losing what an analyst looks for.

* Time series: min/max per bucket, so every peak survives (the envelope is exact).
* Spectra: peak hold (max per bucket, at the frequency of that max), so lines keep their
  height and position.
"""

from __future__ import annotations

import math

import numpy as np


def _buckets(n: int, max_buckets: int) -> tuple[int, int]:
    """(bucket size, number of buckets) covering n samples with at most max_buckets buckets."""
    size = math.ceil(n / max_buckets)
    return size, math.ceil(n / size)


def _padded(values: np.ndarray, size: int, count: int, fill: float | None = None) -> np.ndarray:
    pad = size * count - values.size
    if pad:
        values = np.concatenate([values, np.full(pad, values[-1] if fill is None else fill)])
    return values.reshape(count, size)


def minmax(t: np.ndarray, channels: dict[str, np.ndarray], max_points: int
           ) -> tuple[np.ndarray, dict[str, np.ndarray], int]:
    """(t, channels, bucket size) with at most ``max_points`` points per channel.

    Each bucket of consecutive samples gives two points: at its first and its last time, the
    channel's min and max in the order they occur.  Short series come back as they are
    (bucket size 1).
    """
    n = t.size
    if n <= max_points:
        return t, channels, 1
    size, count = _buckets(n, max_points // 2)
    starts = np.arange(count) * size
    ends = np.minimum(starts + size - 1, n - 1)
    t_out = np.column_stack([t[starts], t[ends]]).ravel()
    rows = np.arange(count)
    out = {}
    for name, values in channels.items():
        block = _padded(np.asarray(values), size, count)
        i_min, i_max = block.argmin(axis=1), block.argmax(axis=1)
        low, high = block[rows, i_min], block[rows, i_max]
        min_first = i_min <= i_max
        out[name] = np.column_stack([np.where(min_first, low, high), np.where(min_first, high, low)]).ravel()
    return t_out, out, size


def peak_hold(frequency: np.ndarray, amplitude: np.ndarray, max_points: int
              ) -> tuple[np.ndarray, np.ndarray, bool]:
    """(frequency, amplitude, downsampled): at most ``max_points`` bins, each the largest of
    its bucket at that bin's frequency."""
    n = amplitude.size
    if n <= max_points:
        return frequency, amplitude, False
    size, count = _buckets(n, max_points)
    amp = _padded(amplitude, size, count, fill=-np.inf)
    freq = _padded(frequency, size, count)
    k = amp.argmax(axis=1)
    rows = np.arange(count)
    return freq[rows, k], amp[rows, k], True
