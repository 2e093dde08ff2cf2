"""The longest constant-speed segment of a record with speed channels."""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np


def constant_speed_segment(speeds: Mapping[str, np.ndarray], sample_rate: float, tolerance: float) -> tuple[int, int]:
    """[start, stop) of the longest run in which every speed, averaged over blocks of one
    revolution of the slower shaft, keeps its peak-to-peak within ``tolerance`` of its
    smallest magnitude (block resolution; a two-pointer sweep over the blocks)."""
    n = next(iter(speeds.values())).size
    slowest = min(max(abs(float(np.median(s))), 1e-9) for s in speeds.values())
    width = int(min(max(1, round(sample_rate * 2.0 * math.pi / slowest)), n))
    m = n // width
    if m == 0:
        return 0, n
    blocks = [np.asarray(s[: m * width], dtype=float).reshape(m, width).mean(axis=1) for s in speeds.values()]

    def ok(lo: int, hi: int) -> bool:       # blocks lo..hi inclusive
        for b in blocks:
            top, bottom = float(b[lo:hi + 1].max()), float(b[lo:hi + 1].min())
            if top * bottom <= 0.0 or top - bottom > tolerance * min(abs(top), abs(bottom)):
                return False
        return True

    best, lo = (0, 0), 0
    for hi in range(m):
        while lo < hi and not ok(lo, hi):
            lo += 1
        if ok(lo, hi) and hi - lo + 1 > best[1] - best[0]:
            best = (lo, hi + 1)
    if best == (0, 0):
        return 0, min(width, n)
    start, stop = best[0] * width, best[1] * width
    if stop == m * width:
        stop = n        # the incomplete last block belongs to the segment that reaches it
    return start, stop
