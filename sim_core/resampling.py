"""A lower sampling rate for uniformly sampled channels, with an anti-alias filter, computed in
blocks so that a long record never has to be held at once.

The rate changes by ``up / down`` (integers, ``up <= down``).  The anti-alias filter is a
linear-phase FIR low-pass (Kaiser window, :func:`scipy.signal.kaiserord`) applied by
:func:`scipy.signal.resample_poly`: flat within :data:`STOPBAND_DB` (ripple 1e-4) up to
:data:`PASSBAND_EDGE` x the new Nyquist frequency, and at least :data:`STOPBAND_DB` down from
the new Nyquist frequency on, so nothing aliases by more than that.  Output sample ``k`` sits
at input position ``k down / up`` (zero phase: no delay).  At the ends of the record the
input is continued by odd reflection (as :func:`scipy.signal.filtfilt` pads), which keeps
the value and the slope and so adds no step; inside the record the filter reads real
samples, also across the blocks' edges, so the blocks join exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Callable

import numpy as np
from scipy.signal import firwin, kaiserord, resample_poly

#: attenuation from the new Nyquist frequency on, and the passband ripple (1e-4) [dB]
STOPBAND_DB = 80.0
#: end of the flat passband, as a share of the new Nyquist frequency [-]
PASSBAND_EDGE = 0.8
#: the largest ``down`` of a rate change (its filter has ~50 x down taps) [-]
MAX_FACTOR = 1000


@dataclass(frozen=True)
class RateChange:
    """From ``rate_in`` to ``rate_in * up / down`` [Hz]; ``up == down`` keeps every sample."""

    up: int
    down: int
    taps: np.ndarray = field(repr=False, compare=False)

    @classmethod
    def between(cls, rate_in: float, rate_out: float) -> "RateChange":
        """The rate change from ``rate_in`` to ``rate_out`` [Hz]; ValueError (with the reason)
        for a higher rate or one that is not ``up/down x rate_in`` with ``down <= MAX_FACTOR``."""
        if not 0.0 < rate_out <= rate_in * (1.0 + 1e-12):
            raise ValueError(f"must be > 0 and at most the stored rate, {rate_in:g} Hz (no upsampling)")
        ratio = Fraction(rate_out / rate_in).limit_denominator(MAX_FACTOR)
        if ratio == 0 or abs(float(ratio) * rate_in - rate_out) > 1e-9 * rate_out:
            raise ValueError(f"must be p/q x the stored rate {rate_in:g} Hz with integers p <= q <= {MAX_FACTOR} "
                             f"(e.g. {rate_in / math.ceil(rate_in / rate_out):.10g} Hz)")
        up, down = ratio.numerator, ratio.denominator
        if up == down:
            return cls(1, 1, np.ones(1))
        width = (1.0 - PASSBAND_EDGE) / down      # transition band, as a share of the Nyquist at up x rate_in
        numtaps, beta = kaiserord(STOPBAND_DB, width)
        numtaps |= 1                               # odd: a whole-sample delay, compensated exactly
        taps = firwin(numtaps, (1.0 + PASSBAND_EDGE) / 2.0 / down, window=("kaiser", beta))
        return cls(up, down, taps)

    @property
    def identity(self) -> bool:
        return self.up == self.down

    @property
    def margin(self) -> int:
        """Input samples the filter reads on each side of an output, rounded up to a whole
        number of ``down`` (so that a block's first output falls on an input sample)."""
        if self.identity:
            return 0
        half = math.ceil((self.taps.size - 1) / 2 / self.up) + 1
        return math.ceil(half / self.down) * self.down

    def output_count(self, n_in: int) -> int:
        """Outputs of ``n_in`` input samples: those at input positions below ``n_in``."""
        return -(-n_in * self.up // self.down)

    def block(self, read: Callable[[int, int], np.ndarray], n: int, first: int, k0: int, k1: int) -> np.ndarray:
        """Outputs ``k0 .. k1 - 1`` of the record whose output 0 is at input sample ``first``;
        ``read(a, b)`` gives input samples ``a .. b - 1`` of the ``n`` there are.  ``k0`` must
        be a multiple of ``up``."""
        if k0 % self.up:
            raise ValueError(f"a block starts at a multiple of up = {self.up}")
        a = first + k0 * self.down // self.up
        if self.identity:
            return np.asarray(read(a, first + k1), dtype=float)
        b = first + -(-k1 * self.down // self.up)
        m = self.margin
        lo, hi = max(a - m, 0), min(b + m, n)
        x = np.asarray(read(lo, hi), dtype=float)
        if a - m < 0:           # odd reflection about the record's first sample
            pad = m - a
            x = np.concatenate([2.0 * x[0] - _reflected(x[1:], pad)[::-1], x])
        if b + m > n:           # and about its last
            pad = b + m - n
            x = np.concatenate([x, 2.0 * x[-1] - _reflected(x[-2::-1], pad)])
        y = resample_poly(x, self.up, self.down, window=self.taps)
        skip = m * self.up // self.down
        return y[skip:skip + (k1 - k0)]


def _reflected(x: np.ndarray, count: int) -> np.ndarray:
    """``count`` samples of ``x`` (nearest first), repeated as a mirror when ``x`` is shorter."""
    if x.size == 0:
        return np.zeros(count)
    period = np.concatenate([x, x[::-1]])
    return np.resize(period, count)
