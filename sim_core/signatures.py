"""Vibration signatures of a dual-rotor result: spectra, orbits, beats, rub and looseness
indicators, one flat fingerprint per result and sweep aggregates.

Conventions
-----------
* SI units: m, N, s; ``frequency_hz`` in Hz, every ``omega`` in rad/s.
* Speeds are signed (negative = counter-rotation).  x is vertical, y lateral; positive spin
  turns x towards y, so *forward* whirl is counter-clockwise in (x, y): the ``e^{+i w t}``
  component of ``x + i y``.
* Spectral line names (:func:`line_name`) describe ``|m omega_L + n omega_H|`` with the
  **signed** speeds; ``(m, n)`` and ``(-m, -n)`` are the same line and the pair is taken with
  ``n > 0`` (or ``n = 0, m > 0``).  Single terms carry their order (``"1X_L"``, ``"2X_H"``);
  two-term names drop a coefficient of 1 and list the positive term first (``"X_L+X_H"``,
  ``"X_H-X_L"``, ``"2X_H-X_L"``, ``"X_L+2X_H"``, ``"X_H-2X_L"``).  In counter-rotation
  (``omega_H < 0``) ``"X_L+X_H"`` therefore sits at ``||omega_L| - |omega_H||`` and
  ``"X_H-X_L"`` at ``|omega_L| + |omega_H|``.
* Amplitudes are peak amplitudes (a sine ``A sin(w t)`` reads ``A``).  Values that are
  undefined for a result (no beat, zero reference amplitude, a line at zero frequency, a rotor
  at rest) are ``None`` (JSON null), never NaN.

Thresholds are the module constants below; every result object has ``to_dict()``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.fft
import scipy.signal

from .result import SimulationResult

# --------------------------------------------------------------------------- settings
#: windows accepted by :func:`amplitude_spectrum` and :func:`full_spectrum` (periodic, DFT-even)
WINDOWS = ("hann", "flattop")

#: line-label tolerance: ``max(TOLERANCE_BINS * bin width, TOLERANCE_RELATIVE * omega)``
TOLERANCE_BINS = 2.0
TOLERANCE_RELATIVE = 0.005
#: a spectral peak must reach this share of the largest peak (-60 dB) ...
PEAK_RELATIVE_THRESHOLD = 1e-3
#: ... and this multiple of the noise floor (median amplitude of the non-DC bins, +20 dB) ...
PEAK_NOISE_FACTOR = 10.0
#: ... and a prominence of this share of its height (>= 6 dB above its higher base)
PEAK_MIN_PROMINENCE = 0.5
#: at most this many peaks are returned, largest first
MAX_PEAKS = 64
#: rank of a named (bearing) line among combinations ranked by total order |m| + |n|:
#: 1X, 2X, sum and difference lines win over it, third and higher orders lose to it
NAMED_LINE_ORDER = 2.5

#: rub class ``none`` below this contact fraction or this peak force [N]
RUB_NONE_CONTACT_FRACTION = 1e-3
RUB_NONE_PEAK_FORCE = 1e-6
#: rub class ``full_annular`` from this contact fraction on; ``partial`` in between
RUB_FULL_ANNULAR_CONTACT_FRACTION = 0.95

#: envelope low-pass cut-off as a share of the carrier (dominant) frequency: beat harmonics
#: below it pass, envelope ripple at the carrier (e.g. from a 2X harmonic) is cut ~30-fold
BEAT_CUTOFF_RATIO = 0.7
#: Butterworth order of the (zero-phase, sosfiltfilt) envelope low-pass
BEAT_FILTER_ORDER = 8
#: share of the record ignored at each end (Hilbert and filter end effects)
BEAT_TRIM_FRACTION = 0.05
#: normalised envelope autocorrelation a beat period must reach; no beat (None) below
BEAT_MIN_CORRELATION = 0.5

#: an orbit whose minor/major semi-axis ratio is below this is a line: whirl ``none``
ORBIT_LINE_RATIO = 1e-6

#: harmonic orders of the looseness ratios (amplitude at order * omega_ref over 1X)
LOOSENESS_ORDERS = (0.5, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0)
#: stations referred to the HP speed by :func:`reference_omega`; all others to the LP speed
HP_SIDE_STATIONS = frozenset({"HP_compressor_disc", "HP_turbine_disc", "bearing3_ring",
                              "bearing3_pedestal", "inner_casing"})

STATIONS = ("LP_compressor_disc", "LP_turbine_disc", "HP_compressor_disc", "HP_turbine_disc",
            "bearing1_ring", "bearing3_ring", "bearing4_ring", "bearing1_pedestal",
            "bearing3_pedestal", "bearing4_pedestal", "inner_casing", "outer_casing")
ROTORS = ("L", "H")
_ROTOR_STRUCTURE = {"L": "LP", "H": "HP"}

# fingerprint content
DISPLACEMENT_CHANNELS = tuple(f"{s}.{d}" for s in STATIONS for d in ("x", "y"))
SPECTRAL_CHANNELS = ("LP_turbine_disc.x", "HP_turbine_disc.x", "bearing1_pedestal.x",
                     "bearing3_pedestal.x", "bearing4_pedestal.x", "inner_casing.x", "outer_casing.x")
#: (m, n) of the lines whose amplitudes the fingerprint reports per spectral channel
FINGERPRINT_LINES = ((1, 0), (0, 1), (2, 0), (0, 2), (1, 1), (-1, 1))
LOOSENESS_CHANNELS = ("bearing1_pedestal.x", "bearing3_pedestal.x", "bearing4_pedestal.x",
                      "inner_casing.x", "outer_casing.x")
RATIO_CHANNELS = ("bearing3_pedestal.x", "inner_casing.x")
BEAT_CHANNEL = "LP_turbine_disc.x"
ORBIT_DISCS = (("LP_turbine_disc", "1X_L"), ("HP_turbine_disc", "1X_H"))


# --------------------------------------------------------------------------- helpers
def jsonable(value: Any) -> Any:
    """JSON-safe copy: signature objects to dicts, numpy scalars and arrays to Python, NaN
    and Infinity to None (the API's answers use it too)."""
    if isinstance(value, _Serialisable):
        return value.to_dict()
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            return jsonable(value.tolist())
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _number(value)
    return value


def _number(value: Any) -> float | None:
    """A finite float, or None for None/NaN/inf."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


class _Serialisable:
    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (arrays as lists, NaN as None)."""
        return {f.name: jsonable(getattr(self, f.name)) for f in fields(self)}


@lru_cache(maxsize=32)
def _window(name: str, n: int) -> tuple[np.ndarray, float]:
    """Read-only periodic window and its sum (the coherent gain times n)."""
    if name not in WINDOWS:
        raise ValueError(f"window must be one of {WINDOWS}, not {name!r}")
    w = scipy.signal.get_window(name, n)
    w.setflags(write=False)
    return w, float(w.sum())


def _as_signal(signal: Any, name: str = "signal") -> np.ndarray:
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1 or x.size < 8:
        raise ValueError(f"{name} must be 1-D with at least 8 samples")
    return x


def _interpolate(amplitude: np.ndarray, k: int, window: str) -> tuple[float, float]:
    """Fractional bin offset and amplitude of the line whose largest bin is ``k``.

    Hann: the exact two-bin ratio of the Hann kernel (Grandke), ``delta = (2a - 1)/(1 + a)``
    with ``a`` the larger neighbour over the peak, amplitude ``peak / W(delta)`` - exact for an
    isolated sine.  Flattop: parabolic offset, the peak bin as amplitude (scalloping < 0.12 %).
    """
    peak = float(amplitude[k])
    if k <= 0 or k >= amplitude.size - 1 or peak <= 0.0:
        return 0.0, peak
    left, right = float(amplitude[k - 1]), float(amplitude[k + 1])
    if window == "hann":
        side = 1.0 if right >= left else -1.0
        ratio = max(left, right) / peak
        delta = min(max((2.0 * ratio - 1.0) / (1.0 + ratio), 0.0), 0.5)
        if delta == 0.0:
            return 0.0, peak
        return side * delta, peak * math.pi * delta * (1.0 - delta ** 2) / math.sin(math.pi * delta)
    curvature = left - 2.0 * peak + right
    offset = 0.5 * (left - right) / curvature if curvature < 0.0 else 0.0
    return min(max(offset, -0.5), 0.5), peak


def label_tolerance(omega: float, bin_width_omega: float, tolerance_bins: float = TOLERANCE_BINS,
                    tolerance_relative: float = TOLERANCE_RELATIVE) -> float:
    """Half-width [rad/s] within which a peak at ``omega`` matches a line."""
    return max(tolerance_bins * bin_width_omega, tolerance_relative * abs(omega))


def _line(amplitude: np.ndarray, omega_bin0: float, d_omega: float, omega: float, window: str,
          dc_index: int) -> tuple[float, float] | None:
    """(omega, amplitude) of the largest bin within the label tolerance of ``omega``.

    Interpolated when that bin is a local maximum, else the raw bin (no line there).
    """
    position = (omega - omega_bin0) / d_omega
    if position < 0.0 or position > amplitude.size - 1:
        return None
    half = label_tolerance(omega, d_omega) / d_omega
    lo = max(int(math.ceil(position - half)), 0)
    hi = min(int(math.floor(position + half)), amplitude.size - 1)
    segment = amplitude[lo:hi + 1].copy()
    if lo <= dc_index <= hi:
        segment[dc_index - lo] = -np.inf
    if not np.isfinite(segment).any():
        return None
    k = lo + int(np.argmax(segment))
    local_max = 0 < k < amplitude.size - 1 and amplitude[k] >= amplitude[k - 1] and amplitude[k] >= amplitude[k + 1]
    delta, value = _interpolate(amplitude, k, window) if local_max else (0.0, float(amplitude[k]))
    return omega_bin0 + (k + delta) * d_omega, value


# --------------------------------------------------------------------------- spectra
@dataclass(frozen=True, eq=False)
class Spectrum(_Serialisable):
    """Single-sided amplitude spectrum of a real, mean-removed signal."""

    frequency_hz: np.ndarray   # [Hz]
    omega: np.ndarray          # [rad/s]
    amplitude: np.ndarray      # [signal unit] peak amplitude, coherent gain corrected
    mean: float                # [signal unit] removed before the transform
    sample_rate: float         # [Hz]
    n_samples: int
    window: str

    @property
    def bin_width_omega(self) -> float:
        return 2.0 * math.pi * self.sample_rate / self.n_samples

    def line(self, omega: float) -> tuple[float, float] | None:
        """(omega, amplitude) of the line near ``|omega|`` (within :func:`label_tolerance`).

        None for ``omega = 0`` or beyond Nyquist.
        """
        omega = abs(omega)
        if omega == 0.0:
            return None
        return _line(self.amplitude, 0.0, self.bin_width_omega, omega, self.window, dc_index=0)

    def dominant(self) -> tuple[float, float]:
        """(omega, amplitude) of the largest non-DC line, interpolated."""
        k = 1 + int(np.argmax(self.amplitude[1:]))
        delta, value = _interpolate(self.amplitude, k, self.window)
        return (k + delta) * self.bin_width_omega, value


def amplitude_spectrum(signal: Any, sample_rate: float, window: str = "hann") -> Spectrum:
    """Single-sided amplitude spectrum, corrected by the window's coherent gain.

    The mean is removed first and reported as ``mean``.  A sine on a bin centre reads its
    amplitude exactly at that bin with either window; off-bin, the flattop bin reads it within
    0.12 %, and for Hann :meth:`Spectrum.line`, :meth:`Spectrum.dominant` and
    :func:`find_peaks_labelled` undo the scalloping (exact for an isolated sine, < 1 % with
    neighbours a few bins away).
    """
    x = _as_signal(signal)
    n = x.size
    w, w_sum = _window(window, n)
    mean = float(x.mean())
    amplitude = np.abs(scipy.fft.rfft((x - mean) * w)) * (2.0 / w_sum)
    amplitude[0] *= 0.5
    if n % 2 == 0:
        amplitude[-1] *= 0.5
    frequency = np.arange(amplitude.size) * (sample_rate / n)
    return Spectrum(frequency_hz=frequency, omega=2.0 * math.pi * frequency, amplitude=amplitude,
                    mean=mean, sample_rate=float(sample_rate), n_samples=n, window=window)


# --------------------------------------------------------------------------- line labels
def _canonical(m: int, n: int) -> tuple[int, int]:
    return (-m, -n) if n < 0 or (n == 0 and m < 0) else (m, n)


def line_name(m: int, n: int) -> str:
    """Name of the line ``|m omega_L + n omega_H|`` (see the module conventions)."""
    m, n = _canonical(m, n)
    if n == 0:
        return f"{m}X_L"
    if m == 0:
        return f"{n}X_H"
    lp = "X_L" if abs(m) == 1 else f"{abs(m)}X_L"
    hp = "X_H" if n == 1 else f"{n}X_H"
    return f"{lp}+{hp}" if m > 0 else f"{hp}-{lp}"


@dataclass(frozen=True)
class _Combinations:
    omega: np.ndarray   # [rad/s] folded line frequencies
    order: np.ndarray   # |m| + |n|
    m: np.ndarray
    n: np.ndarray


def _combinations(omega_L: float, omega_H: float, max_order: int) -> _Combinations:
    """Distinct canonical (m, n), |m|, |n| <= max_order, with a non-zero line frequency."""
    m, n = np.meshgrid(np.arange(-max_order, max_order + 1), np.arange(0, max_order + 1), indexing="ij")
    m, n = m.ravel(), n.ravel()
    keep = (n > 0) | (m > 0)
    if omega_L == 0.0:
        keep &= m == 0
    if omega_H == 0.0:
        keep &= n == 0
    omega = np.abs(m * omega_L + n * omega_H)
    keep &= omega > 1e-9 * (abs(omega_L) + abs(omega_H))
    m, n, omega = m[keep], n[keep], omega[keep]
    return _Combinations(omega=omega, order=np.abs(m) + np.abs(n), m=m, n=n)


def _label(omega: float, tolerance: float, combinations: _Combinations,
           extra_lines: Mapping[str, float]) -> tuple[str, int | None, int | None, float | None]:
    """(label, m, n, line omega) of the best line within ``tolerance``; ranked by total order
    (named lines at NAMED_LINE_ORDER), then by distance."""
    best: tuple[float, float, str, int | None, int | None, float | None] | None = None
    deviation = np.abs(combinations.omega - omega)
    for i in np.flatnonzero(deviation <= tolerance):
        candidate = (float(combinations.order[i]), float(deviation[i]),
                     line_name(int(combinations.m[i]), int(combinations.n[i])),
                     int(combinations.m[i]), int(combinations.n[i]), float(combinations.omega[i]))
        if best is None or candidate[:2] < best[:2]:
            best = candidate
    for name, line_omega in extra_lines.items():
        distance = abs(abs(line_omega) - omega)
        if distance <= tolerance and (best is None or (NAMED_LINE_ORDER, distance) < best[:2]):
            best = (NAMED_LINE_ORDER, distance, name, None, None, abs(float(line_omega)))
    if best is None:
        return "unlabelled", None, None, None
    return best[2], best[3], best[4], best[5]


@dataclass(frozen=True, eq=False)
class Peak(_Serialisable):
    omega: float              # [rad/s] interpolated
    frequency_hz: float       # [Hz]
    amplitude: float          # [signal unit] interpolated
    label: str                # line name, extra-line name or 'unlabelled'
    m: int | None             # combination orders (None for named lines / unlabelled)
    n: int | None
    line_omega: float | None  # [rad/s] frequency of the matched line
    deviation: float | None   # [rad/s] peak minus line frequency
    tolerance: float          # [rad/s] matching half-width used for this peak


@dataclass(frozen=True, eq=False)
class PeakTable(_Serialisable):
    """Labelled peaks, largest first, with the rules that produced them."""

    peaks: tuple[Peak, ...]
    omega_L: float
    omega_H: float
    extra_lines: dict[str, float]
    max_order: int
    tolerance_bins: float
    tolerance_relative: float
    relative_threshold: float
    noise_factor: float
    noise_floor: float           # [signal unit] median non-DC amplitude
    amplitude_threshold: float   # [signal unit] max(relative * largest, factor * noise floor)

    def by_label(self, label: str) -> Peak | None:
        """The largest peak with this label, or None."""
        return next((p for p in self.peaks if p.label == label), None)


def find_peaks_labelled(spectrum: Spectrum, omega_L: float, omega_H: float,
                        extra_lines: Mapping[str, float] | None = None, max_order: int = 8,
                        tolerance_bins: float = TOLERANCE_BINS,
                        tolerance_relative: float = TOLERANCE_RELATIVE,
                        relative_threshold: float = PEAK_RELATIVE_THRESHOLD,
                        noise_factor: float = PEAK_NOISE_FACTOR, max_peaks: int = MAX_PEAKS) -> PeakTable:
    """Peaks of ``spectrum``, each labelled with the nearest speed combination or named line.

    A peak is a local maximum (DC excluded) at or above ``max(relative_threshold * largest
    peak, noise_factor * median amplitude)`` whose prominence is at least PEAK_MIN_PROMINENCE
    of its height.  Its frequency and amplitude are interpolated (:func:`amplitude_spectrum`).
    It matches a line ``|m omega_L + n omega_H|`` (``|m|, |n| <= max_order``) or an
    ``extra_lines`` entry (name -> rad/s, e.g. ``"bearing1.VC"``) lying within
    ``max(tolerance_bins * bin width, tolerance_relative * omega)``; among matches the lowest
    total order ``|m| + |n|`` wins (named lines rank NAMED_LINE_ORDER), then the nearest.
    """
    extra = {str(k): abs(float(v)) for k, v in (extra_lines or {}).items()}
    amplitude = spectrum.amplitude
    noise_floor = float(np.median(amplitude[1:]))
    candidates, _ = scipy.signal.find_peaks(amplitude)
    candidates = candidates[candidates > 0]
    table = dict(omega_L=float(omega_L), omega_H=float(omega_H), extra_lines=extra, max_order=int(max_order),
                 tolerance_bins=float(tolerance_bins), tolerance_relative=float(tolerance_relative),
                 relative_threshold=float(relative_threshold), noise_factor=float(noise_factor),
                 noise_floor=noise_floor)
    if candidates.size == 0:
        return PeakTable(peaks=(), amplitude_threshold=0.0, **table)
    threshold = max(relative_threshold * float(amplitude[candidates].max()), noise_factor * noise_floor)
    candidates = candidates[amplitude[candidates] >= threshold]
    if candidates.size:
        prominence = scipy.signal.peak_prominences(amplitude, candidates)[0]
        candidates = candidates[prominence >= PEAK_MIN_PROMINENCE * amplitude[candidates]]
    candidates = candidates[np.argsort(-amplitude[candidates], kind="stable")][:max_peaks]
    combinations = _combinations(float(omega_L), float(omega_H), int(max_order))
    d_omega = spectrum.bin_width_omega
    peaks = []
    for k in candidates:
        delta, value = _interpolate(amplitude, int(k), spectrum.window)
        omega = (k + delta) * d_omega
        tolerance = label_tolerance(omega, d_omega, tolerance_bins, tolerance_relative)
        label, m, n, line_omega = _label(omega, tolerance, combinations, extra)
        peaks.append(Peak(omega=float(omega), frequency_hz=float(omega / (2.0 * math.pi)), amplitude=value,
                          label=label, m=m, n=n, line_omega=line_omega,
                          deviation=None if line_omega is None else float(omega - line_omega),
                          tolerance=tolerance))
    return PeakTable(peaks=tuple(peaks), amplitude_threshold=threshold, **table)


def bearing_lines(info: Mapping[str, Any]) -> dict[str, float]:
    """Named lines [rad/s] from ``info["bearing_frequencies"]``: ``"bearing1.cage"``, ``"bearing1.VC"``."""
    lines: dict[str, float] = {}
    for bearing, frequencies in (info.get("bearing_frequencies") or {}).items():
        for key, suffix in (("cage", "cage"), ("varying_compliance", "VC")):
            value = _number(frequencies.get(key)) if isinstance(frequencies, Mapping) else None
            if value:
                lines[f"{bearing}.{suffix}"] = abs(value)
    return lines


# --------------------------------------------------------------------------- full spectrum
@dataclass(frozen=True, eq=False)
class FullSpectrum(_Serialisable):
    """Two-sided amplitude spectrum of ``x + i y``: positive = forward whirl, negative = backward.

    A circular forward orbit of radius r reads r at +omega; an ellipse with semi-axes a >= b
    reads (a + b)/2 on one side and (a - b)/2 on the other.
    """

    frequency_hz: np.ndarray   # [Hz] from -fs/2 upwards
    omega: np.ndarray          # [rad/s]
    amplitude: np.ndarray      # [m] whirl radius of each component
    mean_x: float              # [m]
    mean_y: float              # [m]
    forward_share: float | None    # share of the non-DC energy at f > 0 (Nyquist bin excluded)
    backward_share: float | None   # share at f < 0; both None for a constant orbit
    sample_rate: float
    n_samples: int
    window: str

    def line(self, omega: float) -> tuple[float, float] | None:
        """(signed omega, radius) of the component near the signed ``omega``."""
        if omega == 0.0:
            return None
        d_omega = 2.0 * math.pi * self.sample_rate / self.n_samples
        dc_index = self.n_samples // 2
        return _line(self.amplitude, float(self.omega[0]), d_omega, omega, self.window, dc_index)


def full_spectrum(x: Any, y: Any, sample_rate: float, window: str = "hann") -> FullSpectrum:
    """Full (two-sided) spectrum of the mean-removed orbit ``x + i y``, coherent gain corrected."""
    x, y = _as_signal(x, "x"), _as_signal(y, "y")
    if x.size != y.size:
        raise ValueError("x and y must have the same length")
    n = x.size
    w, w_sum = _window(window, n)
    mean_x, mean_y = float(x.mean()), float(y.mean())
    z = ((x - mean_x) + 1j * (y - mean_y)) * w
    amplitude = np.abs(scipy.fft.fftshift(scipy.fft.fft(z))) / w_sum
    frequency = scipy.fft.fftshift(scipy.fft.fftfreq(n, 1.0 / sample_rate))
    power = amplitude ** 2
    forward = float(power[frequency > 0].sum())
    backward = float(power[(frequency < 0) & (frequency > -sample_rate / 2)].sum())
    total = forward + backward
    return FullSpectrum(frequency_hz=frequency, omega=2.0 * math.pi * frequency, amplitude=amplitude,
                        mean_x=mean_x, mean_y=mean_y,
                        forward_share=forward / total if total > 0 else None,
                        backward_share=backward / total if total > 0 else None,
                        sample_rate=float(sample_rate), n_samples=n, window=window)


# --------------------------------------------------------------------------- orbits
@dataclass(frozen=True, eq=False)
class OrbitShape(_Serialisable):
    """An orbit and its shape numbers.

    Raw orbits: semi-axes of the covariance ellipse (``sqrt(2 * eigenvalue)``, exact for an
    elliptical orbit).  Filtered orbits: the ellipse of the fitted 1X component,
    ``x + i y = F e^{i w t} + B e^{-i w t}``: major ``|F| + |B|``, minor ``||F| - |B||``.
    ``whirl`` is 'forward' (counter-clockwise, x towards y), 'backward', or 'none' for a line
    or zero orbit (minor/major < ORBIT_LINE_RATIO or zero swept area).
    """

    x: np.ndarray              # [m] raw or filtered orbit
    y: np.ndarray              # [m]
    filter: str | None         # None, '1X_L' or '1X_H'
    omega: float | None        # [rad/s] signed speed of the filter rotor
    major: float               # [m] major semi-axis
    minor: float               # [m] minor semi-axis
    inclination: float         # [rad] major axis from x towards y, in (-pi/2, pi/2]
    whirl: str                 # relative to the positive spin sense (see above)
    whirl_vs_rotor: str | None   # filtered: relative to the filter rotor's own spin
    forward_radius: float | None   # [m] |F| (filtered only)
    backward_radius: float | None  # [m] |B| (filtered only)


def _wrap_half_pi(angle: float) -> float:
    angle = (angle + math.pi / 2.0) % math.pi - math.pi / 2.0
    return math.pi / 2.0 if angle == -math.pi / 2.0 else angle


def _whirl(major: float, minor: float, signed_area: float) -> str:
    if major == 0.0 or minor <= ORBIT_LINE_RATIO * major or signed_area == 0.0:
        return "none"
    return "forward" if signed_area > 0.0 else "backward"


def orbit(x: Any, y: Any, sample_rate: float, filter: str | None = None, omega_L: float | None = None,
          omega_H: float | None = None) -> OrbitShape:
    """Raw orbit, or its 1X component of one rotor, with shape numbers.

    ``filter='1X_L'``/``'1X_H'`` fits ``c + a cos(w t) + b sin(w t)`` at exactly
    ``w = |omega_L|``/``|omega_H|`` by Hann-weighted least squares (leakage from lines a few
    bins away is negligible); the returned orbit is that fit.
    """
    x, y = _as_signal(x, "x"), _as_signal(y, "y")
    if x.size != y.size:
        raise ValueError("x and y must have the same length")
    if filter is None:
        centred = np.vstack((x - x.mean(), y - y.mean()))
        eigenvalues, eigenvectors = np.linalg.eigh(np.einsum("in,jn->ij", centred, centred) / x.size)
        major, minor = (math.sqrt(2.0 * max(float(v), 0.0)) for v in eigenvalues[::-1])
        inclination = _wrap_half_pi(math.atan2(eigenvectors[1, 1], eigenvectors[0, 1]))
        xc, yc = centred
        area = 0.5 * float(np.einsum("n,n->", xc[:-1], yc[1:]) - np.einsum("n,n->", xc[1:], yc[:-1]))
        return OrbitShape(x=x, y=y, filter=None, omega=None, major=major, minor=minor, inclination=inclination,
                          whirl=_whirl(major, minor, area), whirl_vs_rotor=None,
                          forward_radius=None, backward_radius=None)
    speeds = {"1X_L": omega_L, "1X_H": omega_H}
    if filter not in speeds:
        raise ValueError(f"filter must be None, '1X_L' or '1X_H', not {filter!r}")
    speed = speeds[filter]
    if speed is None or speed == 0.0:
        raise ValueError(f"filter {filter!r} needs a non-zero rotor speed")
    w = abs(float(speed))
    phase = w * np.arange(x.size) / sample_rate
    basis = np.vstack((np.ones_like(phase), np.cos(phase), np.sin(phase)))
    weighted = basis * _window("hann", x.size)[0]
    # einsum, not BLAS: long-vector BLAS calls stall on thread wake-ups on a busy machine
    coefficients = np.linalg.solve(np.einsum("in,jn->ij", basis, weighted),
                                   np.einsum("in,jn->ij", weighted, np.vstack((x, y))))
    (mean_x, mean_y), (cos_x, cos_y), (sin_x, sin_y) = coefficients
    cos_part, sin_part = complex(cos_x, cos_y), complex(sin_x, sin_y)
    forward, backward = 0.5 * (cos_part - 1j * sin_part), 0.5 * (cos_part + 1j * sin_part)
    major, minor = abs(forward) + abs(backward), abs(abs(forward) - abs(backward))
    whirl = _whirl(major, minor, abs(forward) - abs(backward))
    flipped = {"forward": "backward", "backward": "forward", "none": "none"}
    return OrbitShape(x=mean_x + cos_x * basis[1] + sin_x * basis[2], y=mean_y + cos_y * basis[1] + sin_y * basis[2],
                      filter=filter, omega=float(speed), major=major, minor=minor,
                      inclination=_wrap_half_pi(0.5 * (np.angle(forward) + np.angle(backward))),
                      whirl=whirl, whirl_vs_rotor=whirl if speed > 0 else flipped[whirl],
                      forward_radius=abs(forward), backward_radius=abs(backward))


# --------------------------------------------------------------------------- beat
@dataclass(frozen=True, eq=False)
class BeatAnalysis(_Serialisable):
    """Envelope of a signal and its beat.

    The signal is tapered over BEAT_TRIM_FRACTION of the record at each end (Tukey) before the
    Hilbert transform, which keeps the envelope error of the finite record below ~0.2 % of the
    amplitude in between (Bedrosian); only that middle part is analysed and returned.
    ``period`` is the first maximum of the envelope's autocorrelation after its first zero
    crossing, searched up to half the analysed length (None if there is none or it is below
    BEAT_MIN_CORRELATION); ``depth`` is
    ``(max - min)/(max + min)`` of the envelope.  The low-pass removes beat harmonics above
    ``cutoff_hz``: a two-tone beat of depth <= 0.5 reads within ~1 % while the beat frequency
    is <= 0.2 times the carrier; deeper beats (depth -> 1) need more harmonics and read low.
    """

    envelope: np.ndarray       # [signal unit] low-passed Hilbert envelope of the analysed part
    start_index: int           # sample index of envelope[0] in the signal
    period: float | None       # [s]
    frequency_hz: float | None  # [Hz] 1/period
    depth: float | None        # [-] None for a zero envelope
    envelope_max: float
    envelope_min: float
    cutoff_hz: float           # [Hz] envelope low-pass cut-off (0 = not filtered)


@lru_cache(maxsize=8)
def _taper(n: int) -> np.ndarray:
    """Read-only Tukey window, cosine tapers over BEAT_TRIM_FRACTION of n at each end."""
    w = scipy.signal.windows.tukey(n, 2.0 * BEAT_TRIM_FRACTION)
    w.setflags(write=False)
    return w


def _autocorrelation_period(values: np.ndarray, sample_rate: float) -> float | None:
    e = values - values.mean()
    m = e.size
    if not np.any(e):
        return None
    n_fft = scipy.fft.next_fast_len(2 * m)
    spectrum = scipy.fft.rfft(e, n_fft)
    r = scipy.fft.irfft(spectrum.real ** 2 + spectrum.imag ** 2, n_fft)[: m // 2]
    r = r / (m - np.arange(r.size))
    r = r / r[0]
    below = np.flatnonzero(r < 0.0)
    if below.size == 0:
        return None
    above = below[0] + np.flatnonzero(r[below[0]:] >= 0.0)
    if above.size == 0:
        return None
    start = int(above[0])
    after = start + np.flatnonzero(r[start:] < 0.0)
    stop = int(after[0]) if after.size else r.size
    k = start + int(np.argmax(r[start:stop]))
    if r[k] < BEAT_MIN_CORRELATION:
        return None
    offset = 0.0
    if 0 < k < r.size - 1:
        curvature = r[k - 1] - 2.0 * r[k] + r[k + 1]
        if curvature < 0.0:
            offset = 0.5 * (r[k - 1] - r[k + 1]) / curvature
    return (k + offset) / sample_rate


def butter_lowpass_sos(order: int, cutoff_hz: float, sample_rate: float) -> np.ndarray:
    """Digital Butterworth low-pass of even ``order`` as second-order sections, equal to
    ``scipy.signal.butter(order, cutoff_hz, fs=sample_rate, output='sos')`` (its twin in the
    tests): conjugate pole pairs with two zeros at z = -1 each, ordered by pole radius (closest
    to the unit circle last), the gain in the first.  scipy's general pole-zero pairing costs
    ~0.5-1 ms, a tenth of a fingerprint; this is ~0.1 ms.
    """
    if order < 2 or order % 2:
        raise ValueError(f"order must be even and >= 2, not {order}")
    _, poles, gain = scipy.signal.butter(order, cutoff_hz, fs=sample_rate, output="zpk")
    pairs = sorted((p for p in poles if p.imag > 0.0), key=abs)
    sos = np.array([[1.0, 2.0, 1.0, 1.0, -2.0 * p.real, abs(p) ** 2] for p in pairs])
    sos[0, :3] *= gain
    return sos


def beat(signal: Any, sample_rate: float, cutoff_hz: float | None = None) -> BeatAnalysis:
    """Envelope (Hilbert transform of the mean-removed signal, zero-phase Butterworth
    low-pass), beat period and modulation depth.

    ``cutoff_hz`` defaults to BEAT_CUTOFF_RATIO times the signal's dominant frequency.
    """
    x = _as_signal(signal)
    if cutoff_hz is None:
        omega, _ = amplitude_spectrum(x, sample_rate).dominant()
        cutoff_hz = BEAT_CUTOFF_RATIO * omega / (2.0 * math.pi)
    envelope = np.abs(scipy.signal.hilbert((x - x.mean()) * _taper(x.size)))
    if 0.0 < cutoff_hz < 0.5 * sample_rate:
        envelope = scipy.signal.sosfiltfilt(butter_lowpass_sos(BEAT_FILTER_ORDER, cutoff_hz, sample_rate), envelope)
    else:
        cutoff_hz = 0.0
    trim = int(math.ceil(BEAT_TRIM_FRACTION * x.size))
    steady = envelope[trim: x.size - trim]
    e_max, e_min = float(steady.max()), float(steady.min())
    period = _autocorrelation_period(steady, sample_rate)
    return BeatAnalysis(envelope=steady, start_index=trim, period=period,
                        frequency_hz=None if period is None else 1.0 / period,
                        depth=(e_max - e_min) / (e_max + e_min) if e_max + e_min > 0.0 else None,
                        envelope_max=e_max, envelope_min=e_min, cutoff_hz=float(cutoff_hz))


# --------------------------------------------------------------------------- rub
@dataclass(frozen=True, eq=False)
class RubIndicators(_Serialisable):
    peak_force: float          # [N] max resultant normal force
    rms_force: float           # [N] RMS over the whole record (zeros included)
    contact_fraction: float    # [-] share of samples with >= 1 blade in contact
    contact_onsets: int        # rising edges of 'any blade in contact' (not at sample 0)
    blade_impacts: int         # sum of the increases of the blade count
    revolutions: float         # |omega| T / 2 pi
    contacts_per_rev: float | None       # contact_onsets / revolutions (None at rest)
    blade_impacts_per_rev: float | None  # blade_impacts / revolutions
    blade_impact_ratio: float | None     # blade_impacts_per_rev / n_blades (1 = each blade once a turn)
    rub_class: str             # 'none', 'partial' or 'full_annular'


def rub_class(contact_fraction: float, peak_force: float) -> str:
    """'none' below RUB_NONE_CONTACT_FRACTION or RUB_NONE_PEAK_FORCE, 'full_annular' from
    RUB_FULL_ANNULAR_CONTACT_FRACTION on, 'partial' otherwise."""
    if contact_fraction < RUB_NONE_CONTACT_FRACTION or peak_force < RUB_NONE_PEAK_FORCE:
        return "none"
    return "full_annular" if contact_fraction >= RUB_FULL_ANNULAR_CONTACT_FRACTION else "partial"


def rub_indicators(force: Any, contacts: Any, sample_rate: float, omega: float, n_blades: int) -> RubIndicators:
    """Impact force, contact share, contacts per revolution and rub class of one rotor.

    ``contacts`` is the number of blades in contact (rounded to integers).
    """
    force, contacts = _as_signal(force, "force"), np.rint(_as_signal(contacts, "contacts"))
    if force.size != contacts.size:
        raise ValueError("force and contacts must have the same length")
    touching = contacts >= 1.0
    onsets = int(np.count_nonzero(touching[1:] & ~touching[:-1]))
    increases = np.diff(contacts)
    impacts = int(increases[increases > 0].sum())
    revolutions = abs(omega) * force.size / sample_rate / (2.0 * math.pi)
    peak = float(np.abs(force).max())
    fraction = float(np.count_nonzero(touching)) / force.size
    per_rev = impacts / revolutions if revolutions > 0 else None
    return RubIndicators(peak_force=peak, rms_force=float(np.sqrt(np.mean(force ** 2))), contact_fraction=fraction,
                         contact_onsets=onsets, blade_impacts=impacts, revolutions=revolutions,
                         contacts_per_rev=onsets / revolutions if revolutions > 0 else None,
                         blade_impacts_per_rev=per_rev,
                         blade_impact_ratio=None if per_rev is None else per_rev / n_blades,
                         rub_class=rub_class(fraction, peak))


# --------------------------------------------------------------------------- looseness
@dataclass(frozen=True, eq=False)
class LoosenessIndicators(_Serialisable):
    omega_ref: float                    # [rad/s] |reference speed|
    amplitude_1X: float | None          # [signal unit] line at omega_ref
    ratios: dict[str, float | None]     # '0.5X', '1.5X', '2X', ... '7X': amplitude / 1X amplitude
    mean_offset: float                  # [signal unit] mean of the signal
    rms: float                          # [signal unit] of the mean-removed signal
    crest_factor: float | None          # [-] max |s - mean| / rms
    kurtosis: float | None              # [-] Pearson (normal = 3) of the mean-removed signal


def order_name(order: float) -> str:
    """``0.5 -> '0.5X'``, ``2.0 -> '2X'``."""
    return f"{order:g}X"


def reference_omega(station: str, omega_L: float, omega_H: float) -> float:
    """|speed| a station's harmonics are referred to: HP for HP_SIDE_STATIONS, else LP."""
    return abs(omega_H if station in HP_SIDE_STATIONS else omega_L)


def _crest_and_kurtosis(centred: np.ndarray) -> list[tuple[float, float | None, float | None]]:
    """(RMS, crest factor, Pearson kurtosis m4 / m2^2) of each row of mean-removed signals;
    crest and kurtosis are None for a zero row."""
    squares = centred * centred
    m2 = squares.mean(axis=1)
    m4 = np.einsum("ij,ij->i", squares, squares) / centred.shape[1]
    peak = np.abs(centred).max(axis=1)
    return [(math.sqrt(v), float(p) / math.sqrt(v) if v > 0 else None, _number(q / v ** 2) if v > 0 else None)
            for v, p, q in zip(m2, peak, m4)]


def _harmonic_ratios(spectrum: Spectrum, omega_ref: float) -> tuple[float | None, dict[str, float | None]]:
    """1X amplitude at ``omega_ref`` and the LOOSENESS_ORDERS amplitudes over it."""
    fundamental = spectrum.line(omega_ref)
    base = fundamental[1] if fundamental else None
    ratios: dict[str, float | None] = {}
    for order in LOOSENESS_ORDERS:
        line = spectrum.line(order * omega_ref)
        ratios[order_name(order)] = line[1] / base if line and base else None
    return base, ratios


def channel_looseness(signal: Any, sample_rate: float, omega_ref: float,
                      spectrum: Spectrum | None = None) -> LoosenessIndicators:
    """Looseness indicators of one signal; ``spectrum`` may pass its amplitude spectrum."""
    x = _as_signal(signal)
    spectrum = spectrum if spectrum is not None else amplitude_spectrum(x, sample_rate)
    omega_ref = abs(float(omega_ref))
    base, ratios = _harmonic_ratios(spectrum, omega_ref)
    mean = float(x.mean())
    rms, crest, kurt = _crest_and_kurtosis((x - mean)[None, :])[0]
    return LoosenessIndicators(omega_ref=omega_ref, amplitude_1X=base, ratios=ratios, mean_offset=mean,
                               rms=rms, crest_factor=crest, kurtosis=kurt)


def _steady_slice(t: np.ndarray, steady_window: tuple[float, float] | None) -> slice:
    if steady_window is None:
        return slice(None)
    start, stop = steady_window
    i0, i1 = int(np.searchsorted(t, start, "left")), int(np.searchsorted(t, stop, "right"))
    if i1 - i0 < 8:
        raise ValueError(f"steady_window {steady_window} holds fewer than 8 samples")
    return slice(i0, i1)


def looseness_indicators(result: SimulationResult, channels: Sequence[str] = LOOSENESS_CHANNELS,
                         steady_window: tuple[float, float] | None = None) -> dict[str, LoosenessIndicators]:
    """:func:`channel_looseness` of each channel, referred to :func:`reference_omega` of its station."""
    window = _steady_slice(result.t, steady_window)
    return {name: channel_looseness(result.channels[name][window], result.sample_rate,
                                    reference_omega(name.rsplit(".", 1)[0], result.omega_L, result.omega_H))
            for name in channels}


# --------------------------------------------------------------------------- fingerprint
def _fingerprint_keys() -> dict[str, tuple[str, str]]:
    keys: dict[str, tuple[str, str]] = {
        "omega_L": ("rad/s", "LP speed (signed)"),
        "omega_H": ("rad/s", "HP speed (signed)"),
        "window_duration": ("s", "length of the analysed (steady) window"),
    }
    for ch in DISPLACEMENT_CHANNELS:
        keys[f"{ch}.mean"] = ("m", f"mean (static offset) of {ch}")
        keys[f"{ch}.max_abs"] = ("m", f"max |{ch}| including the offset")
        keys[f"{ch}.rms"] = ("m", f"RMS of the mean-removed {ch}")
    for ch in SPECTRAL_CHANNELS:
        for m, n in FINGERPRINT_LINES:
            keys[f"{ch}.{line_name(m, n)}_amp"] = (
                "m", f"amplitude of {ch} at |{m} omega_L + {n} omega_H| (Hann, interpolated); None at 0 Hz")
        keys[f"{ch}.dominant_omega"] = ("rad/s", f"frequency of the largest line of {ch}")
        keys[f"{ch}.dominant_amp"] = ("m", f"amplitude of the largest line of {ch}")
        keys[f"{ch}.dominant_label"] = (
            "-", f"label of the largest line of {ch} (find_peaks_labelled rules); 'none' if zero")
    for ch in LOOSENESS_CHANNELS:
        keys[f"{ch}.crest_factor"] = ("-", f"max |s - mean| / RMS of {ch}; None if constant")
        keys[f"{ch}.kurtosis"] = ("-", f"Pearson kurtosis (normal = 3) of {ch}; None if constant")
    for ch in RATIO_CHANNELS:
        keys[f"{ch}.ref_omega"] = ("rad/s", f"|speed| the harmonics of {ch} refer to (reference_omega)")
        for order in LOOSENESS_ORDERS:
            keys[f"{ch}.ratio_{order_name(order)}"] = (
                "-", f"amplitude at {order:g} x ref_omega over 1X of {ch}; None if 1X is 0 or undefined")
    for rotor in ROTORS:
        r = f"rub_{rotor}"
        keys[f"{r}.peak_force"] = ("N", f"peak resultant blade-casing normal force, {rotor} turbine disc")
        keys[f"{r}.rms_force"] = ("N", "RMS of that force over the window")
        keys[f"{r}.contact_fraction"] = ("-", "share of samples with >= 1 blade in contact")
        keys[f"{r}.contacts_per_rev"] = ("1/rev", "contact onsets per revolution; None at rest")
        keys[f"{r}.blade_impacts_per_rev"] = ("1/rev", "blade contact onsets per revolution; None at rest")
        keys[f"{r}.class"] = ("-", "rub class: none / partial / full_annular (rub_class)")
    keys[f"{BEAT_CHANNEL}.beat_period"] = ("s", f"beat period of {BEAT_CHANNEL}; None if no beat")
    keys[f"{BEAT_CHANNEL}.beat_depth"] = ("-", f"envelope modulation depth of {BEAT_CHANNEL}; None if zero")
    for disc, filt in ORBIT_DISCS:
        keys[f"{disc}.orbit.major"] = ("m", f"major semi-axis of the raw {disc} orbit (covariance ellipse)")
        keys[f"{disc}.orbit.minor"] = ("m", f"minor semi-axis of the raw {disc} orbit")
        keys[f"{disc}.orbit.whirl"] = ("-", "forward / backward / none (counter-clockwise = forward)")
        keys[f"{disc}.orbit_{filt}.major"] = ("m", f"major semi-axis of the {filt} {disc} orbit; None at rest")
        keys[f"{disc}.orbit_{filt}.minor"] = ("m", f"minor semi-axis of the {filt} {disc} orbit; None at rest")
        keys[f"{disc}.orbit_{filt}.inclination"] = ("rad", "major axis angle from x towards y; None at rest")
        keys[f"{disc}.orbit_{filt}.whirl"] = ("-", "forward / backward / none of the 1X orbit; None at rest")
        keys[f"{disc}.full.backward_share"] = ("-", f"backward share of the full-spectrum energy of {disc}")
    return keys


#: every fingerprint key -> (unit, description); :func:`fingerprint` returns exactly these keys
FINGERPRINT_KEYS: dict[str, tuple[str, str]] = _fingerprint_keys()


def _blade_count(scenario: Mapping[str, Any], rotor: str) -> int:
    return int(scenario["structure"][_ROTOR_STRUCTURE[rotor]]["turbine_disc"]["blades"]["count"])


def _rotor_speed(result: SimulationResult, rotor: str) -> float:
    return result.omega_L if rotor == "L" else result.omega_H


def fingerprint(result: SimulationResult, steady_window: tuple[float, float] | None = None) -> dict[str, Any]:
    """One flat, JSON-safe dict of signatures with exactly the keys of FINGERPRINT_KEYS.

    ``steady_window = (t_start, t_end)`` [s] restricts the analysis to that part of ``result.t``.
    Values are floats, strings or None (undefined, see the module conventions).

    A result may hold only some channels (a measurement: a few probes, no rub force): every
    key that needs a missing channel is None - the station keys of an absent channel, the
    orbit and full-spectrum keys of a disc without both x and y, the rub keys of a rotor
    without ``rub_{rotor}.force`` and ``.contacts``.  The key set never changes.
    """
    window = _steady_slice(result.t, steady_window)
    fs, omega_L, omega_H = result.sample_rate, result.omega_L, result.omega_H
    signals = {name: np.asarray(result.channels[name][window], dtype=float) for name in DISPLACEMENT_CHANNELS
               if name in result.channels}
    n = np.asarray(result.t[window]).size
    out: dict[str, Any] = dict.fromkeys(FINGERPRINT_KEYS)
    out.update(omega_L=omega_L, omega_H=omega_H, window_duration=n / fs)
    means = {}
    for name, s in signals.items():
        means[name] = float(s.mean())
        out[f"{name}.mean"] = means[name]
        out[f"{name}.max_abs"] = float(np.abs(s).max())
        out[f"{name}.rms"] = float(np.sqrt(np.mean((s - means[name]) ** 2)))

    spectra = {name: amplitude_spectrum(signals[name], fs) for name in SPECTRAL_CHANNELS if name in signals}
    combinations = _combinations(omega_L, omega_H, 8)
    extra = bearing_lines(result.info)
    dominant_omega = {}
    for name, spectrum in spectra.items():
        for m, n_H in FINGERPRINT_LINES:
            line = spectrum.line(m * omega_L + n_H * omega_H)
            out[f"{name}.{line_name(m, n_H)}_amp"] = line[1] if line else None
        omega, amplitude = spectrum.dominant()
        dominant_omega[name] = omega
        tolerance = label_tolerance(omega, spectrum.bin_width_omega)
        out[f"{name}.dominant_omega"] = omega
        out[f"{name}.dominant_amp"] = amplitude
        out[f"{name}.dominant_label"] = _label(omega, tolerance, combinations, extra)[0] if amplitude > 0 else "none"

    present = [name for name in LOOSENESS_CHANNELS if name in signals]
    if present:
        statistics = _crest_and_kurtosis(np.vstack([signals[name] - means[name] for name in present]))
        for name, (_, crest, kurt) in zip(present, statistics):
            out[f"{name}.crest_factor"] = crest
            out[f"{name}.kurtosis"] = kurt
    for name in RATIO_CHANNELS:
        if name not in spectra:
            continue
        omega_ref = reference_omega(name.rsplit(".", 1)[0], omega_L, omega_H)
        out[f"{name}.ref_omega"] = omega_ref
        for order, ratio in _harmonic_ratios(spectra[name], omega_ref)[1].items():
            out[f"{name}.ratio_{order}"] = ratio

    for rotor in ROTORS:
        r = f"rub_{rotor}"
        if f"{r}.force" not in result.channels or f"{r}.contacts" not in result.channels:
            continue
        rub = rub_indicators(result.channels[f"{r}.force"][window], result.channels[f"{r}.contacts"][window], fs,
                             _rotor_speed(result, rotor), _blade_count(result.scenario, rotor))
        out[f"{r}.peak_force"] = rub.peak_force
        out[f"{r}.rms_force"] = rub.rms_force
        out[f"{r}.contact_fraction"] = rub.contact_fraction
        out[f"{r}.contacts_per_rev"] = rub.contacts_per_rev
        out[f"{r}.blade_impacts_per_rev"] = rub.blade_impacts_per_rev
        out[f"{r}.class"] = rub.rub_class

    if BEAT_CHANNEL in spectra:
        beat_cutoff = BEAT_CUTOFF_RATIO * dominant_omega[BEAT_CHANNEL] / (2.0 * math.pi)
        beat_result = beat(signals[BEAT_CHANNEL], fs, cutoff_hz=beat_cutoff)
        out[f"{BEAT_CHANNEL}.beat_period"] = beat_result.period
        out[f"{BEAT_CHANNEL}.beat_depth"] = beat_result.depth

    for disc, filt in ORBIT_DISCS:
        if f"{disc}.x" not in signals or f"{disc}.y" not in signals:
            continue
        x, y = signals[f"{disc}.x"], signals[f"{disc}.y"]
        raw = orbit(x, y, fs)
        out[f"{disc}.orbit.major"] = raw.major
        out[f"{disc}.orbit.minor"] = raw.minor
        out[f"{disc}.orbit.whirl"] = raw.whirl
        speed = omega_L if filt == "1X_L" else omega_H
        filtered = orbit(x, y, fs, filter=filt, omega_L=omega_L, omega_H=omega_H) if speed else None
        for key in ("major", "minor", "inclination", "whirl"):
            out[f"{disc}.orbit_{filt}.{key}"] = getattr(filtered, key) if filtered else None
        out[f"{disc}.full.backward_share"] = full_spectrum(x, y, fs).backward_share

    return {key: out[key] if isinstance(out[key], str) else _number(out[key]) for key in FINGERPRINT_KEYS}


# --------------------------------------------------------------------------- sweeps
def _check_length(items: Sequence[Any], axis_values: Any) -> np.ndarray:
    axis = np.asarray(axis_values, dtype=float)
    if axis.ndim != 1 or axis.size != len(items):
        raise ValueError(f"results ({len(items)}) and axis values ({axis.size}) must match")
    return axis


@dataclass(frozen=True, eq=False)
class Waterfall(_Serialisable):
    channel: str
    axis_values: np.ndarray    # one per result
    frequency_hz: np.ndarray   # common grid [Hz]
    omega: np.ndarray          # [rad/s]
    amplitude: np.ndarray      # [signal unit] shape (len(axis_values), len(frequency_hz))
    window: str


def waterfall(results: Sequence[SimulationResult], axis_values: Any, channel: str, max_frequency_hz: float,
              window: str = "hann") -> Waterfall:
    """Amplitude spectra of ``channel`` stacked along the sweep axis on a common grid.

    The grid spacing is the coarsest bin width among the results and ends at the lower of
    ``max_frequency_hz`` and the lowest Nyquist frequency; a finer spectrum is peak-held onto
    it (max over the bins within half a grid step), equal grids are used as they are.
    """
    axis = _check_length(results, axis_values)
    spectra = [amplitude_spectrum(r.channels[channel], r.sample_rate, window) for r in results]
    step = max(s.sample_rate / s.n_samples for s in spectra)
    top = min([max_frequency_hz] + [s.frequency_hz[-1] for s in spectra])
    grid = np.arange(int(math.floor(top / step + 1e-9)) + 1) * step
    rows = []
    for s in spectra:
        if math.isclose(s.sample_rate / s.n_samples, step, rel_tol=1e-9):
            rows.append(s.amplitude[: grid.size])
            continue
        starts = np.searchsorted(s.frequency_hz, grid - step / 2, "left")
        stop = int(np.searchsorted(s.frequency_hz, grid[-1] + step / 2, "left"))
        rows.append(np.maximum.reduceat(s.amplitude[:stop], np.minimum(starts, stop - 1)))
    return Waterfall(channel=channel, axis_values=axis, frequency_hz=grid, omega=2.0 * math.pi * grid,
                     amplitude=np.vstack(rows), window=window)


def _rub_summary(item: SimulationResult | Mapping[str, Any], rotor: str) -> tuple[float, float, str]:
    """(peak force, contact fraction, class) from a result or its fingerprint."""
    if isinstance(item, Mapping):
        r = f"rub_{rotor}"
        return float(item[f"{r}.peak_force"]), float(item[f"{r}.contact_fraction"]), str(item[f"{r}.class"])
    rub = rub_indicators(item.channels[f"rub_{rotor}.force"], item.channels[f"rub_{rotor}.contacts"],
                         item.sample_rate, _rotor_speed(item, rotor), _blade_count(item.scenario, rotor))
    return rub.peak_force, rub.contact_fraction, rub.rub_class


@dataclass(frozen=True, eq=False)
class ImpactCurve(_Serialisable):
    axis_values: np.ndarray
    peak_force: dict[str, np.ndarray]         # rotor 'L'/'H' -> [N] per point
    contact_fraction: dict[str, np.ndarray]   # rotor -> [-] per point
    rub_class: dict[str, tuple[str, ...]]     # rotor -> class per point


def impact_vs_axis(results: Sequence[SimulationResult | Mapping[str, Any]], axis_values: Any) -> ImpactCurve:
    """Peak rub force, contact fraction and rub class per rotor along a 1-D sweep
    (results or their fingerprints)."""
    axis = _check_length(results, axis_values)
    summaries = {rotor: [_rub_summary(item, rotor) for item in results] for rotor in ROTORS}
    return ImpactCurve(axis_values=axis,
                       peak_force={r: np.array([s[0] for s in v]) for r, v in summaries.items()},
                       contact_fraction={r: np.array([s[1] for s in v]) for r, v in summaries.items()},
                       rub_class={r: tuple(s[2] for s in v) for r, v in summaries.items()})


@dataclass(frozen=True, eq=False)
class ImpactMap(_Serialisable):
    axis1_values: np.ndarray
    axis2_values: np.ndarray
    peak_force: dict[str, np.ndarray]        # rotor -> [N], shape (len(axis1), len(axis2))
    contact_fraction: dict[str, np.ndarray]  # rotor -> [-], same shape
    rub_class: dict[str, tuple[tuple[str, ...], ...]]  # rotor -> classes, same shape


def impact_map(results: Sequence[Any], axis1_values: Any, axis2_values: Any) -> ImpactMap:
    """:func:`impact_vs_axis` over a 2-D sweep.

    ``results`` is nested (``results[i][j]`` at ``axis1[i], axis2[j]``) or flat in that
    row-major order; items are results or fingerprints.
    """
    axis1, axis2 = np.asarray(axis1_values, dtype=float), np.asarray(axis2_values, dtype=float)
    flat = [item for row in results for item in row] if results and isinstance(results[0], (list, tuple)) \
        else list(results)
    if len(flat) != axis1.size * axis2.size:
        raise ValueError(f"{len(flat)} results for a {axis1.size} x {axis2.size} sweep")
    shape = (axis1.size, axis2.size)
    peak, fraction, classes = {}, {}, {}
    for rotor in ROTORS:
        summaries = [_rub_summary(item, rotor) for item in flat]
        peak[rotor] = np.array([s[0] for s in summaries]).reshape(shape)
        fraction[rotor] = np.array([s[1] for s in summaries]).reshape(shape)
        classes[rotor] = tuple(tuple(s[2] for s in summaries[i * shape[1]:(i + 1) * shape[1]])
                               for i in range(shape[0]))
    return ImpactMap(axis1_values=axis1, axis2_values=axis2, peak_force=peak, contact_fraction=fraction,
                     rub_class=classes)


@dataclass(frozen=True, eq=False)
class MaxDisplacement(_Serialisable):
    axis_values: np.ndarray
    direction: str                     # 'x' or 'y'
    values: dict[str, np.ndarray]      # station -> [m] max |displacement| per point


def max_displacement(results: Sequence[SimulationResult | Mapping[str, Any]], axis_values: Any,
                     stations: Sequence[str] = STATIONS, direction: str = "x") -> MaxDisplacement:
    """Max |x| (or |y|) of each station per sweep point (results or fingerprints)."""
    axis = _check_length(results, axis_values)
    if direction not in ("x", "y"):
        raise ValueError("direction must be 'x' or 'y'")

    def peak(item: SimulationResult | Mapping[str, Any], station: str) -> float:
        name = f"{station}.{direction}"
        if isinstance(item, Mapping):
            return float(item[f"{name}.max_abs"])
        return float(np.abs(item.channels[name]).max())

    return MaxDisplacement(axis_values=axis, direction=direction,
                           values={s: np.array([peak(item, s) for item in results]) for s in stations})


def line_amplitude_lsq(x: np.ndarray, t: np.ndarray, omega: float) -> float:
    """Amplitude of the line at exactly omega [rad/s] by least squares (sin, cos and a mean)."""
    basis = np.c_[np.cos(omega * t), np.sin(omega * t), np.ones_like(t)]
    c = np.linalg.lstsq(basis, x, rcond=None)[0]
    return float(np.hypot(c[0], c[1]))


def envelope_period(x: np.ndarray, sample_rate: float) -> float:
    """Period [s] of the strongest Hilbert-envelope modulation between 0.5 and 100 Hz."""
    from scipy.signal import hilbert

    env = np.abs(hilbert(x - x.mean()))
    env = env - env.mean()
    pad = 16 * env.size                        # zero padding: frequency grid ~0.04 Hz
    spectrum = np.abs(np.fft.rfft(env * np.hanning(env.size), pad))
    freq = np.fft.rfftfreq(pad, 1.0 / sample_rate)
    band = (freq > 0.5) & (freq < 100.0)
    return float(1.0 / freq[band][np.argmax(spectrum[band])])
