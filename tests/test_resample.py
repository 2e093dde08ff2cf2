"""app.resample: min/max buckets of time series and peak hold of spectra, against a plain
loop over the buckets (exact: both only pick existing samples)."""

from __future__ import annotations

import numpy as np
import pytest

from app.resample import minmax, peak_hold


def reference_minmax(t, values, size):
    """Per bucket of ``size`` samples: (first t, last t) and (min, max) in the order they occur."""
    times, points = [], []
    for start in range(0, t.size, size):
        block, tb = values[start:start + size], t[start:start + size]
        i_min, i_max = int(np.argmin(block)), int(np.argmax(block))
        times += [tb[0], tb[-1]]
        points += [block[i_min], block[i_max]] if i_min <= i_max else [block[i_max], block[i_min]]
    return np.array(times), np.array(points)


@pytest.mark.parametrize("n, max_points", [(1000, 100), (1001, 100), (12_345, 999), (7, 4)])
def test_minmax_keeps_every_bucket_extreme(n, max_points):
    rng = np.random.default_rng(n)
    t = np.arange(n) / 1000.0
    channels = {"a": rng.standard_normal(n), "ramp": np.linspace(-1.0, 1.0, n)}
    t_out, out, size = minmax(t, channels, max_points)
    assert t_out.size <= max_points and size > 1
    for name, values in channels.items():
        ref_t, ref_values = reference_minmax(t, values, size)
        assert np.array_equal(t_out, ref_t)             # the padded last bucket ends at the real last t
        assert np.array_equal(out[name], ref_values)
        assert out[name].max() == values.max() and out[name].min() == values.min()
    assert np.all(np.diff(out["ramp"]) >= 0.0)       # a rising ramp: min before max everywhere


def test_minmax_short_series_unchanged():
    t, channels = np.arange(10.0), {"a": np.arange(10.0)}
    t_out, out, size = minmax(t, channels, 10)
    assert size == 1 and t_out is t and out is channels


@pytest.mark.parametrize("n, max_points", [(501, 20), (5001, 1000), (100, 7)])
def test_peak_hold_keeps_line_heights_and_positions(n, max_points):
    rng = np.random.default_rng(n + max_points)
    frequency = np.linspace(0.0, 500.0, n)
    amplitude = 1e-9 * rng.random(n)
    lines = [n // 7, n // 3, n - 1]                      # the last bin sits in the padded bucket
    amplitude[lines] = [3e-6, 1e-6, 2e-6]
    f_out, a_out, downsampled = peak_hold(frequency, amplitude, max_points)
    assert downsampled and f_out.size == a_out.size <= max_points
    size = -(-n // max_points)
    for k, (f, a) in enumerate(zip(f_out, a_out)):
        bucket = slice(k * size, min((k + 1) * size, n))
        assert a == amplitude[bucket].max() and f == frequency[bucket][np.argmax(amplitude[bucket])]
    for i in lines:
        assert amplitude[i] in a_out and frequency[i] == f_out[list(a_out).index(amplitude[i])]


def test_peak_hold_short_spectrum_unchanged():
    f, a = np.arange(5.0), np.ones(5)
    assert peak_hold(f, a, 5) == (f, a, False)
