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

Modules: :mod:`.spectrum`, :mod:`.peaks`, :mod:`.orbit`, :mod:`.beat`, :mod:`.rub`,
:mod:`.looseness`, :mod:`.fingerprint`, :mod:`.sweep`, :mod:`.validity` (the warnings every
result carries); the channels they read are in :mod:`.channels`.  Thresholds are module constants; every result object has ``to_dict()``.

The modules import ``scipy`` alone and reach ``scipy.signal``, ``scipy.fft``, ... through it: scipy
loads a submodule on its first use.  Every run imports this package for its validity warnings, and
importing scipy.signal (with scipy.stats) would add ~1 s to the start of a run.
"""

from __future__ import annotations

from ..json_safe import jsonable
from .channels import (BEAT_CHANNEL, DISPLACEMENT_CHANNELS, FINGERPRINT_LINES, LOOSENESS_CHANNELS, ORBIT_DISCS,
                       RATIO_CHANNELS, ROTORS, SPECTRAL_CHANNELS, STATIONS)
from .spectrum import (FullSpectrum, Spectrum, TOLERANCE_BINS, TOLERANCE_RELATIVE, WINDOWS, amplitude_spectrum,
                       full_spectrum, label_tolerance)
from .peaks import (LABEL_MARGIN_DB, LABEL_MARGIN_PER_ORDER_DB, MAX_PEAKS, NAMED_LINE_ORDER, NOISE_FLOOR_BINS,
                    PEAK_MIN_PROMINENCE, PEAK_NOISE_FACTOR, PEAK_RELATIVE_THRESHOLD, Peak, PeakTable, bearing_lines,
                    find_peaks_labelled, frequency_label, label_margin_db, line_name, noise_floor_of)
from .orbit import ORBIT_LINE_RATIO, OrbitShape, orbit
from .beat import (BEAT_CUTOFF_RATIO, BEAT_FILTER_ORDER, BEAT_MIN_CORRELATION, BEAT_TRIM_FRACTION, BeatAnalysis,
                   beat, butter_lowpass_sos)
from .rub import (RUB_FULL_ANNULAR_CONTACT_FRACTION, RUB_NONE_CONTACT_FRACTION, RUB_NONE_PEAK_FORCE, RubIndicators,
                  rub_class, rub_indicators)
from .looseness import (HP_SIDE_STATIONS, LOOSENESS_ORDERS, LoosenessIndicators, channel_looseness,
                        looseness_indicators, order_name, reference_omega)
from .fingerprint import FINGERPRINT_KEYS, fingerprint, fingerprints
from .sweep import (ImpactCurve, ImpactMap, MaxDisplacement, Waterfall, impact_map, impact_vs_axis,
                    max_displacement, waterfall)
from .validity import (CONTACT_LAW_MAX_PENETRATION_SHARE, DRY_WHIRL_BACKWARD_SHARE, NOT_STATIONARY_GROWTH,
                       validity_warnings)

__all__ = ["BEAT_CHANNEL", "BEAT_CUTOFF_RATIO", "BEAT_FILTER_ORDER", "BEAT_MIN_CORRELATION", "BEAT_TRIM_FRACTION",
           "BeatAnalysis", "CONTACT_LAW_MAX_PENETRATION_SHARE", "DISPLACEMENT_CHANNELS", "DRY_WHIRL_BACKWARD_SHARE",
           "FINGERPRINT_KEYS", "FINGERPRINT_LINES", "FullSpectrum",
           "HP_SIDE_STATIONS", "ImpactCurve", "ImpactMap", "LABEL_MARGIN_DB", "LABEL_MARGIN_PER_ORDER_DB",
           "LOOSENESS_CHANNELS", "LOOSENESS_ORDERS", "LoosenessIndicators", "MAX_PEAKS", "MaxDisplacement",
           "NAMED_LINE_ORDER", "NOISE_FLOOR_BINS", "NOT_STATIONARY_GROWTH",
           "ORBIT_DISCS", "ORBIT_LINE_RATIO", "OrbitShape",
           "PEAK_MIN_PROMINENCE", "PEAK_NOISE_FACTOR", "PEAK_RELATIVE_THRESHOLD", "Peak", "PeakTable",
           "RATIO_CHANNELS", "ROTORS", "RUB_FULL_ANNULAR_CONTACT_FRACTION", "RUB_NONE_CONTACT_FRACTION",
           "RUB_NONE_PEAK_FORCE", "RubIndicators", "SPECTRAL_CHANNELS", "STATIONS", "Spectrum", "TOLERANCE_BINS",
           "TOLERANCE_RELATIVE", "WINDOWS", "Waterfall", "amplitude_spectrum", "bearing_lines", "beat",
           "butter_lowpass_sos", "channel_looseness", "find_peaks_labelled", "fingerprint", "fingerprints", "frequency_label",
           "full_spectrum", "impact_map", "impact_vs_axis", "jsonable", "label_margin_db", "label_tolerance",
           "line_name", "looseness_indicators", "max_displacement", "noise_floor_of", "orbit", "order_name",
           "reference_omega", "rub_class", "rub_indicators", "validity_warnings", "waterfall"]
