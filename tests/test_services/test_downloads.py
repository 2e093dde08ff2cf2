"""The CSV download's pieces, in process: the rate change with its anti-alias filter
(sim_core.resampling) against pure tones whose resampled values are known, and the streamed
CSV writer (services.ingest.result_csv) against the measurement reader that must take its
file back.  The end-to-end round trip on live servers is in test_api_roundtrip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from services import ingest
from sim_core.resampling import PASSBAND_EDGE, STOPBAND_DB, RateChange

FS = 10_000.0


def tone(n: int, rate: float, f: float, amplitude: float = 1.0, phase: float = 0.3) -> np.ndarray:
    return amplitude * np.sin(2.0 * np.pi * f * np.arange(n) / rate + phase)


def resampled(change: RateChange, x: np.ndarray, block: int | None = None) -> np.ndarray:
    count = change.output_count(x.size)
    step = block or count
    return np.concatenate([change.block(lambda a, b: x[a:b], x.size, 0, k, min(k + step, count))
                           for k in range(0, count, step)])


@pytest.mark.parametrize("rate_out", [2000.0, 3000.0, 8192.0])
def test_passband_kept_and_stopband_removed(rate_out):
    """Away from the record's ends (the filter's half length), a tone at the passband edge
    comes out within the passband ripple 10^(-80/20) = 1e-4 (plus rounding), and a tone just
    above the new Nyquist frequency, which would alias, is at least 80 dB down."""
    change = RateChange.between(FS, rate_out)
    n, nyquist = 7000, rate_out / 2.0
    t_out = np.arange(change.output_count(n)) * change.down / (change.up * FS)
    inner = slice(change.margin, -change.margin)
    f_pass = 0.99 * PASSBAND_EDGE * nyquist
    error = resampled(change, tone(n, FS, f_pass)) - np.sin(2.0 * np.pi * f_pass * t_out + 0.3)
    assert np.abs(error[inner]).max() < 1.5 * 10 ** (-STOPBAND_DB / 20)
    leaked = resampled(change, tone(n, FS, 1.02 * nyquist))
    assert np.abs(leaked[inner]).max() < 1.5 * 10 ** (-STOPBAND_DB / 20)


def test_ends_continued_without_a_step():
    """A static offset and a 1X-like line are kept at the record's ends too (odd reflection
    adds no step): within 0.1 % of the line's amplitude, the edge error measured here being
    ~5e-5 at 38 Hz."""
    change = RateChange.between(FS, 2000.0)
    x = 3e-5 + tone(7000, FS, 38.0, 2e-5)
    t_out = np.arange(change.output_count(x.size)) / 2000.0
    expected = 3e-5 + 2e-5 * np.sin(2.0 * np.pi * 38.0 * t_out + 0.3)
    assert np.abs(resampled(change, x) - expected).max() < 1e-3 * 2e-5


@pytest.mark.parametrize("rate_out, block", [(2000.0, 7), (8192.0, 512 * 3), (FS, 999)])
def test_blocks_join_exactly(rate_out, block):
    """Blocks read real samples across their edges: the same values as one block."""
    change = RateChange.between(FS, rate_out)
    x = np.random.default_rng(1).standard_normal(7001)
    step = max(change.up, block - block % change.up)
    assert np.array_equal(resampled(change, x, step), resampled(change, x))


def test_same_rate_keeps_every_sample():
    change = RateChange.between(FS, FS)
    x = np.random.default_rng(2).standard_normal(100)
    assert change.identity and np.array_equal(resampled(change, x), x)


@pytest.mark.parametrize("rate_out, words", [(20_000.0, "no upsampling"), (FS / math.pi, "p/q x the stored rate"),
                                             (0.0, "must be > 0")])
def test_rates_that_cannot_be_reached_are_refused(rate_out, words):
    with pytest.raises(ValueError, match=words):
        RateChange.between(FS, rate_out)


def test_default_rate_fits_the_reader():
    """2 kHz for the default run (10 kHz stored), a divisor of the stored rate, and always
    above 10 x the 2X line of the faster shaft (the reader needs 5 x)."""
    assert ingest.default_csv_rate(FS, 200.0, 240.0) == 2000.0
    assert ingest.default_csv_rate(1500.0, 200.0, 240.0) == 1500.0
    fast = ingest.default_csv_rate(50_000.0, 300.0, -2000.0)
    assert 50_000.0 / fast == int(50_000.0 / fast) and fast >= 10 * 2 * 2000.0 / (2 * math.pi)


def synthetic_result(n: int = 7000) -> dict[str, np.ndarray]:
    """Probe channels with a static offset, the two 1X lines and a small 2X (m), t from 0.3 s."""
    arrays = {"t": 0.3 + np.arange(n) / FS}
    w_L, w_H = 200.0, 240.0
    for k, name in enumerate(ingest.PROBE_CHANNELS):
        axis_phase = 0.0 if name.endswith(".x") else -np.pi / 2
        arrays[name] = ((1 + k) * 1e-7 + 3e-5 * np.sin(w_H * arrays["t"] + axis_phase + k)
                        + 1e-5 * np.sin(w_L * arrays["t"] + axis_phase) + 2e-6 * np.sin(2 * w_H * arrays["t"]))
    return arrays


def csv_text(arrays, rate_out, start=0, stop=None, block_rows=ingest.writing.CSV_BLOCK_ROWS, spans=None):
    def read(name, a, b):
        if spans is not None:
            spans.append(b - a)
        return arrays[name][a:b]

    change = RateChange.between(FS, rate_out)
    return "".join(ingest.result_csv(read, arrays["t"].size, FS, ingest.PROBE_CHANNELS,
                                     {"omega_L": 200.0, "omega_H": 240.0}, change, start, stop, block_rows))


def test_csv_has_units_and_reads_back_as_a_measurement():
    arrays = synthetic_result()
    text = csv_text(arrays, 2000.0)
    header = text.splitlines()[0].split(",")
    assert header == ["t [s]", *(f"{c} [m]" for c in ingest.PROBE_CHANNELS), "omega_L [rad/s]", "omega_H [rad/s]"]
    record = ingest.read_csv(text)
    assert record.sample_rate == pytest.approx(2000.0, rel=1e-9) and record.t.size == 1400
    assert (record.omega_L, record.omega_H) == (200.0, 240.0) and record.t[0] == 0.3
    stored = arrays["LP_turbine_disc.x"][::5]            # 2 kHz samples of lines far below the passband edge
    np.testing.assert_allclose(record.channels["LP_turbine_disc.x"], stored, rtol=0, atol=1e-3 * 4e-5)


def test_csv_at_the_stored_rate_is_exact_and_windowed():
    arrays = synthetic_result(3000)
    text = csv_text(arrays, FS, start=100, stop=2100)
    table = np.loadtxt(text.splitlines()[1:], delimiter=",")
    assert table.shape == (2000, 1 + len(ingest.PROBE_CHANNELS) + 2)
    assert np.array_equal(table[:, 0], arrays["t"][100:2100])
    assert np.array_equal(table[:, 1], arrays[ingest.PROBE_CHANNELS[0]][100:2100])


def test_csv_streams_in_bounded_blocks():
    """The writer never asks for more than one block of one channel (plus the filter's two
    margins) at a time, and the blocks give the same file as one block."""
    arrays = synthetic_result(20_000)
    spans: list[int] = []
    text = csv_text(arrays, 2000.0, block_rows=500, spans=spans)
    margin = RateChange.between(FS, 2000.0).margin
    assert max(spans) <= 500 * 5 + 2 * margin and len(spans) > 8 * len(ingest.PROBE_CHANNELS)
    assert text == csv_text(arrays, 2000.0)


def test_a_run_ups_csv_carries_its_speed_channels():
    """Speeds given by channel name are written from the stored speed channels (a ramp is
    passed by the anti-alias filter unchanged away from the ends: 1e-6 rad/s at 2 kHz); the
    reader takes them back as speed columns."""
    arrays = synthetic_result()
    arrays["speed_L"] = 200.0 + 50.0 * (arrays["t"] - 0.3)
    arrays["speed_H"] = np.full(arrays["t"].size, 240.0)
    text = "".join(ingest.result_csv(lambda name, a, b: arrays[name][a:b], arrays["t"].size, FS,
                                     ingest.PROBE_CHANNELS, {"omega_L": "speed_L", "omega_H": "speed_H"},
                                     RateChange.between(FS, 2000.0)))
    table = np.loadtxt(text.splitlines()[1:], delimiter=",")
    inner = slice(100, -100)
    np.testing.assert_allclose(table[inner, -2], 200.0 + 50.0 * (table[inner, 0] - 0.3), atol=1e-6)
    np.testing.assert_allclose(table[inner, -1], 240.0, atol=1e-6)
    assert text.splitlines()[0].endswith("omega_L [rad/s],omega_H [rad/s]")
