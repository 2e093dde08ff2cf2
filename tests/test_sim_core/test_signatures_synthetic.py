"""sim_core.signatures on synthetic signals with known answers.

Every tolerance is stated with its reason.  Records are 2 s at 10 kHz (bin 0.5 Hz) unless
said otherwise; RNGs are seeded.
"""

from __future__ import annotations

import json
import math
import time
from functools import lru_cache

import numpy as np
import pytest

from sim_core import signatures as sg
from sim_core.result import SimulationResult

FS = 10_000.0          # [Hz]
DURATION = 2.0         # [s]
N = int(FS * DURATION)
T = np.arange(N) / FS
BIN_OMEGA = 2.0 * math.pi * FS / N   # [rad/s]

LP_STATIONS = {"LP_compressor_disc", "LP_turbine_disc", "bearing1_ring", "bearing4_ring",
               "bearing1_pedestal", "bearing4_pedestal", "outer_casing"}


# --------------------------------------------------------------------------- helpers
def pulse_train(omega: float, duty: float, t: np.ndarray = T) -> np.ndarray:
    """Blades in contact: 1 over the first half of each revolution's contact arc, 2 over the
    second half, 0 for the rest; the arc is ``duty`` of a revolution."""
    phase = np.mod(abs(omega) * t, 2.0 * math.pi) / (2.0 * math.pi)
    return np.where(phase < duty / 2, 1.0, 0.0) + np.where((phase >= duty / 2) & (phase < duty), 2.0, 0.0)


def station_amplitudes(station: str) -> tuple[float, float]:
    """(LP, HP) 1X amplitudes [m]: LP-side stations are LP dominated, HP-side ones HP dominated."""
    return (2e-5, 5e-6) if station in LP_STATIONS or station.startswith("LP") else (4e-6, 1.5e-5)


@lru_cache(maxsize=None)
def synthetic_result(omega_L: float, omega_H: float, seed: int, rub_L: str = "none",
                     rub_H: str = "none", duration: float = DURATION) -> SimulationResult:
    """A result with every channel: per station a forward LP whirl and an HP whirl of signed
    speed (backward in counter-rotation), an offset and noise; rub channels as requested."""
    rng = np.random.default_rng(seed)
    t = 0.3 + np.arange(int(FS * duration)) / FS
    channels: dict[str, np.ndarray] = {}
    for i, station in enumerate(sg.STATIONS):
        a_L, a_H = station_amplitudes(station)
        p_L, p_H = rng.uniform(0.0, 2.0 * math.pi, 2)
        z = a_L * np.exp(1j * (omega_L * t + p_L)) + a_H * np.exp(1j * (omega_H * t + p_H))
        noise = 2e-8 * rng.standard_normal((2, t.size))
        channels[f"{station}.x"] = z.real + 1e-6 * (i + 1) + noise[0]
        channels[f"{station}.y"] = z.imag - 5e-7 * i + noise[1]
    for rotor, kind in (("L", rub_L), ("H", rub_H)):
        omega = omega_L if rotor == "L" else omega_H
        contacts = {"none": np.zeros(t.size), "partial": pulse_train(omega, 0.2, t),
                    "full_annular": np.full(t.size, 3.0)}[kind]
        channels[f"rub_{rotor}.contacts"] = contacts
        channels[f"rub_{rotor}.force"] = 40.0 * contacts
    blades = {"blades": {"count": 8}}
    scenario = {"operating": {"omega_L": omega_L, "omega_H": omega_H}, "simulation": {"sample_rate": FS},
                "structure": {"LP": {"turbine_disc": blades}, "HP": {"turbine_disc": blades},
                              "bearings": {"balls": {"n_balls": 8}}}}
    info = {"bearing_frequencies": {"bearing1": {"cage": 80.0, "varying_compliance": 640.0}}}
    return SimulationResult(t=t, channels=channels, scenario=scenario, info=info)


def sine_sum(lines: dict[str, tuple[float, float]], seed: int, noise: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    phases = rng.uniform(0.0, 2.0 * math.pi, len(lines))
    x = sum(a * np.cos(w * T + p) for (w, a), p in zip(lines.values(), phases))
    return x + noise * rng.standard_normal(N)


# --------------------------------------------------------------------------- amplitude spectrum
@pytest.mark.parametrize("window", sg.WINDOWS)
@pytest.mark.parametrize("bin_offset", [0.0, 0.13, 0.37, 0.5])
def test_sine_amplitude_on_and_off_bin(window, bin_offset):
    amplitude, mean = 3e-5, 2e-4
    omega = (61 + bin_offset) * BIN_OMEGA
    spectrum = sg.amplitude_spectrum(mean + amplitude * np.sin(omega * T + 0.4), FS, window)
    # a sine over a non-integer number of periods has a residual mean of ~A/(2 pi cycles)
    assert spectrum.mean == pytest.approx(mean, abs=amplitude / 100)
    line_omega, line_amplitude = spectrum.dominant()
    # the stated accuracy of the interpolated / coherent-gain-corrected amplitude: 1 %
    assert line_amplitude == pytest.approx(amplitude, rel=0.01)
    # Hann's two-bin ratio is exact; the flattop parabola is good to ~0.15 bin
    assert line_omega == pytest.approx(omega, abs=0.2 * BIN_OMEGA)
    assert spectrum.line(omega)[1] == pytest.approx(amplitude, rel=0.01)
    if window == "flattop":
        # flattop's raw bin: scalloping loss <= 0.12 %, so 0.2 %
        assert spectrum.amplitude.max() == pytest.approx(amplitude, rel=2e-3)
    assert spectrum.frequency_hz[1] == pytest.approx(FS / N)
    assert np.allclose(spectrum.omega, 2 * math.pi * spectrum.frequency_hz)


def test_unknown_window_is_refused():
    with pytest.raises(ValueError):
        sg.amplitude_spectrum(np.ones(64), FS, window="boxcar")


# --------------------------------------------------------------------------- peaks and labels
@pytest.mark.parametrize("m, n, name", [(1, 0, "1X_L"), (0, 1, "1X_H"), (0, -1, "1X_H"), (2, 0, "2X_L"),
                                        (1, 1, "X_L+X_H"), (-1, 1, "X_H-X_L"), (1, -1, "X_H-X_L"),
                                        (-1, 2, "2X_H-X_L"), (2, -1, "X_H-2X_L"), (1, 2, "X_L+2X_H")])
def test_line_names(m, n, name):
    assert sg.line_name(m, n) == name


CO_ROTATING_LINES = {  # label -> (omega [rad/s], amplitude [m]) with omega_L = 200, omega_H = 263
    "1X_L": (200.0, 1e-4), "1X_H": (263.0, 6e-5), "2X_H": (526.0, 1.2e-5), "3X_L": (600.0, 8e-6),
    "X_L+X_H": (463.0, 5e-6), "X_H-X_L": (63.0, 4e-6),
    # 1003 rad/s is within tolerance of 5X_L (1000): the named line must win over order 5
    "bearing1.VC": (1003.0, 3e-6),
}
COUNTER_ROTATING_LINES = {  # omega_L = 200, omega_H = -300 (signed-speed combinations, folded)
    "1X_L": (200.0, 1e-4), "1X_H": (300.0, 7e-5), "X_L+X_H": (100.0, 6e-6), "X_H-X_L": (500.0, 5e-6),
    # 600 = 3X_L = 2X_H: the lower total order wins
    "2X_H": (600.0, 1e-5),
}


@pytest.mark.parametrize("omega_L, omega_H, lines, extra", [
    (200.0, 263.0, CO_ROTATING_LINES, {"bearing1.VC": 1003.0}),
    (200.0, -300.0, COUNTER_ROTATING_LINES, {}),
])
@pytest.mark.parametrize("seed", [1, 2])
def test_peaks_found_labelled_and_measured(omega_L, omega_H, lines, extra, seed):
    # noise 0.1 % of the largest line: its spectral floor (~2e-9 m) is far below every line
    signal = sine_sum(lines, seed, noise=1e-7)
    spectrum = sg.amplitude_spectrum(signal, FS)
    table = sg.find_peaks_labelled(spectrum, omega_L, omega_H, extra_lines=extra)
    assert sorted(p.label for p in table.peaks) == sorted(lines)
    for label, (omega, amplitude) in lines.items():
        peak = table.by_label(label)
        # the stated 1 % amplitude accuracy (neighbouring lines are >= 20 bins away)
        assert peak.amplitude == pytest.approx(amplitude, rel=0.01), label
        assert peak.omega == pytest.approx(omega, abs=0.1 * BIN_OMEGA), label
        assert peak.line_omega == pytest.approx(omega)
        assert peak.tolerance == pytest.approx(max(2 * BIN_OMEGA, 0.005 * peak.omega))
        assert abs(peak.deviation) <= peak.tolerance
    assert [p.amplitude for p in table.peaks] == sorted((p.amplitude for p in table.peaks), reverse=True)
    assert table.tolerance_bins == 2.0 and table.tolerance_relative == 0.005
    assert table.amplitude_threshold == pytest.approx(1e-3 * spectrum.amplitude.max(), rel=0.2)
    json.dumps(table.to_dict(), allow_nan=False)


def test_peak_without_a_line_named_by_frequency_and_max_order():
    # 777 rad/s is 6X_H-4X_L (778) at max_order 8 but nothing of order <= 3 lies within 3.9 rad/s
    spectrum = sg.amplitude_spectrum(sine_sum({"1X_L": (200.0, 1e-4), "odd": (777.0, 1e-5)}, 3, 1e-8), FS)
    assert sg.find_peaks_labelled(spectrum, 200.0, 263.0).peaks[1].label == "6X_H-4X_L"
    peak = sg.find_peaks_labelled(spectrum, 200.0, 263.0, max_order=3).peaks[1]
    assert (peak.label, peak.m, peak.line_omega) == (f"{777.0 / (2 * math.pi):.2f} Hz", None, None)


@pytest.mark.parametrize("seed", [0, 1])
def test_labels_only_lines_clear_of_the_noise_floor(seed):
    """A line takes its name only label_margin_db(order) above the floor: 15 dB for orders
    1-2, 6 dB more per further order; the rest are named by frequency.  Each line is placed at
    a margin over the measured floor of the noise alone; 5 dB of slack covers the noise bins
    under the line (its measured margin is checked within 3 dB)."""
    rng = np.random.default_rng(seed)
    noise = 1e-6 * rng.standard_normal(N)      # floor ~1.3e-8: every line clears the -60 dB threshold
    floor = float(np.median(sg.amplitude_spectrum(noise, FS).amplitude[1:]))
    # (omega [rad/s], margin over the floor [dB], total order, name if labelled)
    lines = [(463.0, 25.0, 2, "X_L+X_H"), (526.0, 25.0, 2, "2X_H"), (789.0, 35.0, 3, "3X_H"),
             (863.0, 22.0, 4, None), (1589.0, 35.0, 7, None)]
    signal = noise + 1e-4 * np.sin(200.0 * T) + 1e-4 * np.sin(263.0 * T)
    for omega, db, _, _ in lines:
        signal = signal + floor * 10 ** (db / 20) * np.sin(omega * T + rng.uniform(0, 2 * math.pi))
    table = sg.find_peaks_labelled(sg.amplitude_spectrum(signal, FS), 200.0, 263.0)
    assert table.label_margin_db == sg.LABEL_MARGIN_DB == 15.0 and sg.LABEL_MARGIN_PER_ORDER_DB == 6.0
    for omega, db, order, name in lines:
        peak = min(table.peaks, key=lambda p: abs(p.omega - omega))
        assert abs(peak.omega - omega) < BIN_OMEGA and peak.floor_margin_db == pytest.approx(db, abs=3.0)
        assert (db >= sg.label_margin_db(order) + 5.0) == (name is not None)      # the cases are clear-cut
        assert peak.label == (name or sg.frequency_label(peak.frequency_hz)), (omega, db)
        assert (peak.line_omega is None) == (name is None) and (peak.m is None) == (name is None)
    assert sg.frequency_label(1.0234) == "1.02 Hz"


def test_threshold_drops_small_lines():
    # a line at 1e-4 of the largest is below the -60 dB relative threshold
    spectrum = sg.amplitude_spectrum(sine_sum({"a": (200.0, 1e-4), "b": (500.0, 1e-8)}, 4, 0.0), FS)
    assert [p.label for p in sg.find_peaks_labelled(spectrum, 200.0, 250.0).peaks] == ["1X_L"]


# --------------------------------------------------------------------------- beat
@pytest.mark.parametrize("omega_1, omega_2, depth", [(200.0, 220.0, 0.5), (300.0, 330.0, 0.3), (200.0, 240.0, 0.3)])
@pytest.mark.parametrize("seed", [0, 1])
def test_beat_period_and_depth(omega_1, omega_2, depth, seed):
    rng = np.random.default_rng(seed)
    signal = 5e-5 + 1e-5 * (np.cos(omega_1 * T) + depth * np.cos(omega_2 * T + rng.uniform(0, 6)))
    signal += 2e-8 * rng.standard_normal(N)
    result = sg.beat(signal, FS)
    # 2 %: the stated accuracy (the envelope of |1 + d e^{i dw t}| has a period 2 pi / dw
    # and swings between 1 - d and 1 + d)
    assert result.period == pytest.approx(2 * math.pi / (omega_2 - omega_1), rel=0.02)
    assert result.depth == pytest.approx(depth, rel=0.02)
    assert result.cutoff_hz == pytest.approx(sg.BEAT_CUTOFF_RATIO * omega_1 / (2 * math.pi), rel=1e-3)
    assert result.envelope.size == N - 2 * result.start_index
    json.dumps(result.to_dict(), allow_nan=False)


@pytest.mark.parametrize("order", [2, 4, 8, 10])
@pytest.mark.parametrize("cutoff_hz", [0.5, 12.3, 300.0, 4999.0])
def test_butterworth_sections_equal_scipy(order, cutoff_hz):
    import scipy.signal

    twin = scipy.signal.butter(order, cutoff_hz, fs=FS, output="sos")
    # same sections in the same order: only round-off may differ
    np.testing.assert_allclose(sg.butter_lowpass_sos(order, cutoff_hz, FS), twin, rtol=1e-12, atol=0.0)


def test_butterworth_sections_refuse_odd_order():
    with pytest.raises(ValueError, match="even"):
        sg.butter_lowpass_sos(3, 10.0, FS)


def test_no_beat_on_a_pure_sine():
    result = sg.beat(np.sin(200.0 * T) + 1e-3 * np.random.default_rng(5).standard_normal(N), FS)
    assert result.period is None
    # noise of 0.1 % of the amplitude moves the envelope extremes by well under 1 %
    assert result.depth < 0.01


# --------------------------------------------------------------------------- full spectrum and orbits
@pytest.mark.parametrize("direction, whirl", [(1.0, "forward"), (-1.0, "backward")])
def test_circular_orbit(direction, whirl):
    radius, omega = 2e-5, 213.0
    x, y = radius * np.cos(omega * T), direction * radius * np.sin(omega * T)
    full = sg.full_spectrum(x, y, FS)
    side_share = full.forward_share if direction > 0 else full.backward_share
    # Hann leakage into the opposite half-plane of a line 68 bins from DC is ~1e-7 of the energy
    assert side_share > 0.9999
    line_omega, line_radius = full.line(direction * omega)
    assert line_radius == pytest.approx(radius, rel=0.01)          # stated 1 % amplitude accuracy
    assert line_omega == pytest.approx(direction * omega, abs=0.1 * BIN_OMEGA)
    assert full.frequency_hz[0] == pytest.approx(-FS / 2)
    raw = sg.orbit(x, y, FS)
    assert raw.whirl == whirl
    # covariance over a non-integer number of periods: errors ~1/(2 omega T) = 0.1 %
    assert raw.major == pytest.approx(radius, rel=0.01) and raw.minor == pytest.approx(radius, rel=0.01)
    filtered = sg.orbit(x, y, FS, filter="1X_L", omega_L=omega, omega_H=300.0)
    assert filtered.whirl == whirl
    # least squares at the exact frequency of a noise-free sinusoid: round-off only
    assert filtered.major == pytest.approx(radius, rel=1e-6) and filtered.minor == pytest.approx(radius, rel=1e-6)


@pytest.mark.parametrize("a, b, inclination, whirl", [(3e-5, 1e-5, 0.4, "forward"), (2e-5, -0.5e-5, -1.2, "backward")])
def test_elliptical_orbit(a, b, inclination, whirl):
    omega = 240.0
    z = np.exp(1j * inclination) * (a * np.cos(omega * T) + 1j * b * np.sin(omega * T))
    x, y = z.real + 1e-6, z.imag
    filtered = sg.orbit(x, y, FS, filter="1X_H", omega_L=200.0, omega_H=omega)
    # exact fit of a noise-free ellipse: round-off only
    assert filtered.major == pytest.approx(a, rel=1e-6)
    assert filtered.minor == pytest.approx(abs(b), rel=1e-6)
    assert filtered.inclination == pytest.approx(inclination, abs=1e-6)
    assert filtered.whirl == whirl
    assert filtered.forward_radius == pytest.approx((a + b) / 2, rel=1e-6)
    raw = sg.orbit(x, y, FS)
    # non-integer number of periods in the covariance: ~0.1 % in size, ~1e-3 rad in angle
    assert raw.major == pytest.approx(a, rel=0.01) and raw.minor == pytest.approx(abs(b), rel=0.01)
    assert raw.inclination == pytest.approx(inclination, abs=0.01)
    assert raw.whirl == whirl
    full = sg.full_spectrum(x, y, FS)
    assert full.line(omega)[1] == pytest.approx(abs(a + b) / 2, rel=0.01)    # stated 1 %
    assert full.line(-omega)[1] == pytest.approx(abs(a - b) / 2, rel=0.01)
    expected_backward = (a - b) ** 2 / ((a + b) ** 2 + (a - b) ** 2)
    assert full.backward_share == pytest.approx(expected_backward, abs=1e-3)  # leakage ~1e-7
    assert full.mean_x == pytest.approx(1e-6, abs=a / 100)
    json.dumps(filtered.to_dict(), allow_nan=False)


def test_filtered_orbit_separates_the_rotors_and_whirl_vs_rotor():
    # LP forward circle at 200 rad/s plus an HP counter-rotating circle at -240 rad/s
    omega_L, omega_H, r_L, r_H = 200.0, -240.0, 2e-5, 1.5e-5
    z = r_L * np.exp(1j * omega_L * T) + r_H * np.exp(1j * omega_H * T)
    lp = sg.orbit(z.real, z.imag, FS, filter="1X_L", omega_L=omega_L, omega_H=omega_H)
    hp = sg.orbit(z.real, z.imag, FS, filter="1X_H", omega_L=omega_L, omega_H=omega_H)
    # Hann-weighted fit: leakage of a line 12 bins away ~1e-4 of its amplitude
    assert lp.major == pytest.approx(r_L, rel=1e-3) and lp.whirl == "forward" == lp.whirl_vs_rotor
    assert hp.major == pytest.approx(r_H, rel=1e-3)
    assert (hp.whirl, hp.whirl_vs_rotor) == ("backward", "forward")
    with pytest.raises(ValueError):
        sg.orbit(z.real, z.imag, FS, filter="1X_H")


def test_line_orbit_has_no_whirl():
    shape = sg.orbit(1e-5 * np.cos(200.0 * T), np.zeros(N), FS)
    assert shape.whirl == "none" and shape.minor == pytest.approx(0.0, abs=1e-12)


# --------------------------------------------------------------------------- rub
OMEGA_RUB = 200.0
REVOLUTIONS = OMEGA_RUB * DURATION / (2 * math.pi)     # 63.7
SAMPLES_PER_REV = FS * 2 * math.pi / OMEGA_RUB         # 314


@pytest.mark.parametrize("omega", [OMEGA_RUB, -OMEGA_RUB])
def test_rub_pulse_train_is_partial(omega):
    contacts = pulse_train(omega, duty=0.2)
    rub = sg.rub_indicators(60.0 * contacts, contacts, FS, omega, n_blades=8)
    # each contact arc is whole samples: +-1 sample per revolution
    assert rub.contact_fraction == pytest.approx(0.2, abs=1.0 / SAMPLES_PER_REV)
    # onsets are counted per started revolution after sample 0: +-1 over the record
    assert rub.contacts_per_rev == pytest.approx(1.0, abs=1.0 / REVOLUTIONS)
    assert rub.blade_impacts_per_rev == pytest.approx(2.0, abs=2.0 / REVOLUTIONS)
    assert rub.blade_impact_ratio == pytest.approx(2.0 / 8, abs=0.25 / REVOLUTIONS)
    assert rub.revolutions == pytest.approx(REVOLUTIONS)
    assert rub.peak_force == 120.0
    # 60 N over half the arc and 120 N over the other half; arc edges as above
    assert rub.rms_force == pytest.approx(math.sqrt(0.1 * 60.0 ** 2 + 0.1 * 120.0 ** 2), rel=0.02)
    assert rub.rub_class == "partial"
    json.dumps(rub.to_dict(), allow_nan=False)


@pytest.mark.parametrize("contacts, force, expected", [
    (np.full(N, 3.0), 50.0, "full_annular"),
    (np.zeros(N), 0.0, "none"),
    (np.r_[np.ones(5), np.zeros(N - 5)], 10.0, "none"),          # 2.5e-4 < 1e-3 contact fraction
    (np.r_[np.ones(N // 2), np.zeros(N - N // 2)], 1e-9, "none"),  # force below 1e-6 N
])
def test_rub_classes(contacts, force, expected):
    rub = sg.rub_indicators(force * contacts, contacts, FS, OMEGA_RUB, n_blades=8)
    assert rub.rub_class == expected
    if expected == "full_annular":
        assert (rub.contact_fraction, rub.contacts_per_rev, rub.blade_impacts) == (1.0, 0.0, 0)


def test_rub_at_rest_has_no_per_revolution_numbers():
    rub = sg.rub_indicators(np.zeros(N), np.zeros(N), FS, 0.0, n_blades=8)
    assert rub.contacts_per_rev is None and rub.blade_impacts_per_rev is None
    json.dumps(rub.to_dict(), allow_nan=False)


# --------------------------------------------------------------------------- looseness
def test_looseness_ratios_offsets_and_statistics():
    omega_L, omega_H = 200.0, 263.0
    result = synthetic_result(omega_L, omega_H, 7)
    channels = dict(result.channels)
    harmonics = {"1X": (omega_H, 1e-5), "0.5X": (0.5 * omega_H, 1e-6), "2X": (2 * omega_H, 3e-6),
                 "3X": (3 * omega_H, 5e-7)}
    channels["bearing3_pedestal.x"] = 4e-6 + sine_sum(harmonics, 8, noise=1e-9)
    loose = sg.looseness_indicators(SimulationResult(result.t, channels, result.scenario, result.info))
    b3 = loose["bearing3_pedestal.x"]
    assert b3.omega_ref == omega_H                       # HP-side pedestal: HP speed
    assert loose["bearing1_pedestal.x"].omega_ref == omega_L
    assert loose["inner_casing.x"].omega_ref == omega_H and loose["outer_casing.x"].omega_ref == omega_L
    for order in ("0.5X", "2X", "3X"):
        # ratio of two lines each within the stated 1 %: 2 %
        assert b3.ratios[order] == pytest.approx(harmonics[order][1] / 1e-5, rel=0.02), order
    assert b3.ratios["7X"] < 1e-3                       # no line there: noise only
    assert set(b3.ratios) == {sg.order_name(o) for o in sg.LOOSENESS_ORDERS}
    # a sine over a non-integer number of periods leaves a mean of up to 2A/(omega T) = 4e-8 m
    assert b3.mean_offset == pytest.approx(4e-6, abs=1e-7)
    json.dumps({k: v.to_dict() for k, v in loose.items()}, allow_nan=False)


def test_crest_factor_and_kurtosis():
    sine = sg.channel_looseness(1e-3 + 1e-5 * np.sin(200.0 * T), FS, 200.0)
    # sine: crest sqrt(2), Pearson kurtosis 1.5; non-integer period count moves both < 0.5 %
    assert sine.crest_factor == pytest.approx(math.sqrt(2), rel=0.01)
    assert sine.kurtosis == pytest.approx(1.5, rel=0.01)
    gauss = sg.channel_looseness(np.random.default_rng(9).standard_normal(N), FS, 200.0)
    # sampling std of the kurtosis estimate is sqrt(24/N) = 0.035: 0.15 is > 4 sigma
    assert gauss.kurtosis == pytest.approx(3.0, abs=0.15)
    flat = sg.channel_looseness(np.full(N, 2e-6), FS, 200.0)
    assert (flat.crest_factor, flat.kurtosis, flat.amplitude_1X) == (None, None, 0.0)
    assert all(v is None for v in flat.ratios.values())


# --------------------------------------------------------------------------- fingerprint
FINGERPRINT_CASES = [
    dict(omega_L=200.0, omega_H=240.0, seed=11, rub_L="partial", rub_H="none"),
    dict(omega_L=200.0, omega_H=-300.0, seed=12, rub_L="none", rub_H="full_annular"),
    dict(omega_L=150.0, omega_H=0.0, seed=13, rub_L="none", rub_H="none"),   # HP at rest
]


@pytest.mark.parametrize("case", FINGERPRINT_CASES)
def test_fingerprint_keys_types_and_json(case):
    fp = sg.fingerprint(synthetic_result(**case))
    assert list(fp) == list(sg.FINGERPRINT_KEYS)
    json.dumps(fp, allow_nan=False)
    for key, value in fp.items():
        assert value is None or type(value) in (float, str), key
        if isinstance(value, str):
            assert sg.FINGERPRINT_KEYS[key][0] == "-", key


def test_fingerprint_keys_identical_across_results():
    keys = [list(sg.fingerprint(synthetic_result(**case))) for case in FINGERPRINT_CASES]
    assert keys[0] == keys[1] == keys[2]
    assert all(isinstance(u, str) and isinstance(d, str) and d for u, d in sg.FINGERPRINT_KEYS.values())


def test_fingerprint_values_co_rotating():
    fp = sg.fingerprint(synthetic_result(**FINGERPRINT_CASES[0]))
    a_L, a_H = station_amplitudes("LP_turbine_disc")
    # stated 1 % amplitude accuracy
    assert fp["LP_turbine_disc.x.1X_L_amp"] == pytest.approx(a_L, rel=0.01)
    assert fp["LP_turbine_disc.x.1X_H_amp"] == pytest.approx(a_H, rel=0.01)
    assert fp["LP_turbine_disc.x.X_L+X_H_amp"] < 1e-3 * a_L          # no such line: noise level
    assert fp["LP_turbine_disc.x.dominant_label"] == "1X_L"
    assert fp["HP_turbine_disc.x.dominant_label"] == "1X_H"
    assert fp["rub_L.class"] == "partial" and fp["rub_H.class"] == "none"
    assert fp["rub_L.contact_fraction"] == pytest.approx(0.2, abs=1.0 / SAMPLES_PER_REV)
    assert fp["rub_L.peak_force"] == 80.0
    # 2 %: the stated beat accuracy; the two LP-disc lines beat at 40 rad/s with depth a_H/a_L
    assert fp["LP_turbine_disc.x.beat_period"] == pytest.approx(2 * math.pi / 40.0, rel=0.02)
    assert fp["LP_turbine_disc.x.beat_depth"] == pytest.approx(a_H / a_L, rel=0.02)
    # LS fit; noise 2e-8 m and the other rotor's line 12 bins away: 1e-3
    assert fp["LP_turbine_disc.orbit_1X_L.major"] == pytest.approx(a_L, rel=1e-3)
    assert fp["LP_turbine_disc.orbit_1X_L.whirl"] == "forward"
    assert fp["HP_turbine_disc.full.backward_share"] < 1e-3
    assert fp["bearing3_pedestal.x.ref_omega"] == 240.0 and fp["inner_casing.x.ref_omega"] == 240.0
    assert fp["bearing3_pedestal.x.mean"] == pytest.approx(1e-6 * (sg.STATIONS.index("bearing3_pedestal") + 1),
                                                           abs=1e-7)


def test_fingerprint_counter_rotation_and_rest():
    fp = sg.fingerprint(synthetic_result(**FINGERPRINT_CASES[1]))
    _, a_H = station_amplitudes("HP_turbine_disc")
    assert fp["HP_turbine_disc.orbit_1X_H.whirl"] == "backward"       # clockwise: against +spin
    assert fp["LP_turbine_disc.orbit_1X_L.whirl"] == "forward"
    assert fp["HP_turbine_disc.x.1X_H_amp"] == pytest.approx(a_H, rel=0.01)
    # HP dominates the HP disc and whirls clockwise: most full-spectrum energy is backward
    assert fp["HP_turbine_disc.full.backward_share"] > 0.8
    assert fp["rub_H.class"] == "full_annular" and fp["rub_H.contacts_per_rev"] == 0.0
    rest = sg.fingerprint(synthetic_result(**FINGERPRINT_CASES[2]))
    assert rest["HP_turbine_disc.x.1X_H_amp"] is None and rest["rub_H.contacts_per_rev"] is None
    assert rest["HP_turbine_disc.orbit_1X_H.major"] is None and rest["bearing3_pedestal.x.ratio_2X"] is None


def test_fingerprint_steady_window():
    fp = sg.fingerprint(synthetic_result(**FINGERPRINT_CASES[0]), steady_window=(0.8, 1.8))
    assert fp["window_duration"] == pytest.approx(1.0, abs=2.0 / FS)    # inclusive end: +1 sample
    with pytest.raises(ValueError):
        sg.fingerprint(synthetic_result(**FINGERPRINT_CASES[0]), steady_window=(5.0, 6.0))


def test_fingerprint_time_budget_generous():
    result = synthetic_result(**FINGERPRINT_CASES[0])
    sg.fingerprint(result)
    start = time.perf_counter()
    sg.fingerprint(result)
    # target is well under 50 ms (bench/signatures.py); 1 s only catches gross regressions
    # on a loaded 2-core CI machine
    assert time.perf_counter() - start < 1.0


# --------------------------------------------------------------------------- sweeps
SWEEP_SPEEDS = (150.0, 200.0, 250.0)


def sweep_results() -> list[SimulationResult]:
    return [synthetic_result(w, 1.2 * w, 20 + i, rub_L=("none", "partial", "full_annular")[i])
            for i, w in enumerate(SWEEP_SPEEDS)]


def test_waterfall_common_grid():
    results = sweep_results()
    fall = sg.waterfall(results, SWEEP_SPEEDS, "LP_turbine_disc.x", max_frequency_hz=100.0)
    assert fall.amplitude.shape == (3, fall.frequency_hz.size)
    assert fall.frequency_hz[-1] == pytest.approx(100.0)
    for row, omega in zip(fall.amplitude, SWEEP_SPEEDS):
        assert fall.omega[np.argmax(row)] == pytest.approx(omega, abs=BIN_OMEGA)
    # a shorter record sets a coarser grid; peak-hold keeps the line within Hann scalloping (15 %)
    mixed = [results[0], synthetic_result(200.0, 240.0, 30, duration=1.0)]
    fall = sg.waterfall(mixed, [0.0, 1.0], "LP_turbine_disc.x", max_frequency_hz=100.0)
    assert fall.frequency_hz[1] == pytest.approx(1.0)
    a_L, _ = station_amplitudes("LP_turbine_disc")
    assert fall.amplitude[0].max() == pytest.approx(a_L, rel=0.16)
    json.dumps(fall.to_dict(), allow_nan=False)


def test_impact_and_displacement_from_results_and_fingerprints():
    results = sweep_results()
    prints = [sg.fingerprint(r) for r in results]
    from_results, from_prints = sg.impact_vs_axis(results, SWEEP_SPEEDS), sg.impact_vs_axis(prints, SWEEP_SPEEDS)
    assert from_results.rub_class["L"] == from_prints.rub_class["L"] == ("none", "partial", "full_annular")
    assert np.allclose(from_results.peak_force["L"], from_prints.peak_force["L"])
    assert np.array_equal(from_results.peak_force["L"], [0.0, 80.0, 120.0])
    assert np.allclose(from_results.rms_force["L"], from_prints.rms_force["L"])
    assert np.allclose(from_results.rms_force["L"],
                       [np.sqrt(np.mean(r.channels["rub_L.force"] ** 2)) for r in results])
    json.dumps(from_results.to_dict(), allow_nan=False)

    nested = [results[:3], [results[2], results[0], results[1]]]
    grid = sg.impact_map(nested, [1.0, 2.0], SWEEP_SPEEDS)
    flat = sg.impact_map([p for row in ([prints[0], prints[1], prints[2]], [prints[2], prints[0], prints[1]])
                          for p in row], [1.0, 2.0], SWEEP_SPEEDS)
    assert grid.peak_force["L"].shape == (2, 3)
    assert np.allclose(grid.peak_force["L"], flat.peak_force["L"])
    assert np.allclose(grid.rms_force["L"][0], from_results.rms_force["L"])
    assert grid.rub_class["L"][1] == ("full_annular", "none", "partial") == flat.rub_class["L"][1]
    json.dumps(grid.to_dict(), allow_nan=False)

    # a running sweep: points 1 and 5 of the 2 x 3 grid done, the rest NaN / None
    partial = sg.impact_map([prints[1], prints[1]], [1.0, 2.0], SWEEP_SPEEDS, indices=[1, 5])
    assert np.array_equal(partial.peak_force["L"][[0, 1], [1, 2]], flat.peak_force["L"][[0, 1], [1, 2]])
    assert np.isnan(partial.peak_force["L"]).sum() == 4
    assert partial.rub_class["L"] == ((None, "partial", None), (None, None, "partial"))
    assert partial.to_dict()["peak_force"]["L"][0] == [None, flat.peak_force["L"][0, 1], None]
    with pytest.raises(ValueError, match="indices"):
        sg.impact_map([prints[1]], [1.0, 2.0], SWEEP_SPEEDS, indices=[6])

    stations = ("LP_turbine_disc", "bearing3_pedestal")
    displacement = sg.max_displacement(results, SWEEP_SPEEDS, stations)
    assert np.allclose(displacement.values["LP_turbine_disc"],
                       sg.max_displacement(prints, SWEEP_SPEEDS, stations).values["LP_turbine_disc"])
    expected = [np.abs(r.channels["bearing3_pedestal.x"]).max() for r in results]
    assert np.array_equal(displacement.values["bearing3_pedestal"], expected)
    with pytest.raises(ValueError):
        sg.max_displacement(results, SWEEP_SPEEDS[:2], stations)
