"""One flat, JSON-safe dict of signatures per result, with a unit and description per key."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..json_safe import finite_or_none
from ..result import SimulationResult
from .beat import BEAT_CUTOFF_RATIO, beat
from .channels import (BEAT_CHANNEL, DISPLACEMENT_CHANNELS, FINGERPRINT_LINES, LOOSENESS_CHANNELS, ORBIT_DISCS,
                       PHASE_LINES, RATIO_CHANNELS, ROTORS, SPECTRAL_CHANNELS)
from .looseness import LOOSENESS_ORDERS, _crest_and_kurtosis, _harmonic_ratios, _steady_slice, order_name, reference_omega
from .orbit import orbit
from .order_tracking import line_vectors, phase_lag_deg, revolutions_at
from .peaks import _combinations, _label, bearing_lines, line_name
from .rub import blade_count, rotor_speed, rub_indicators
from .runup import keyphasor_channel, rotor_keyphasor, speed_channel
from .spectrum import amplitude_spectrum, full_spectrum, label_tolerance


#: the channels :func:`~.runup.rotor_keyphasor` reads besides the times and the scenario
PHASE_REFERENCE_CHANNELS = tuple(name for rotor in ROTORS for name in (speed_channel(rotor), keyphasor_channel(rotor)))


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
        for m, n in PHASE_LINES:
            rotor = "L" if n == 0 else "H"
            keys[f"{ch}.{line_name(m, n)}_phase"] = (
                "deg", f"phase lag of {ch} at {line_name(m, n)}: from the {rotor} keyphasor event to the next positive "
                       "peak of that order, 0-360 (for a simulated rotor the event is the instant its imbalance of "
                       "phase 0 points along +x); one least-squares fit of the 1X/2X lines over the window; None "
                       "when the line's amplitude is 0, the rotor does not turn, there is no keyphasor, or another "
                       "of these lines lies within 1 / window_duration of it")
        keys[f"{ch}.dominant_omega"] = ("rad/s", f"frequency of the largest line of {ch}")
        keys[f"{ch}.dominant_amp"] = ("m", f"amplitude of the largest line of {ch}")
        keys[f"{ch}.dominant_label"] = (
            "-", f"label of the largest line of {ch}: the lowest-order line within the label tolerance "
                 "(no noise-floor margin); 'none' if zero")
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

#: the keys whose values are text (labels, classes, whirl directions); the others are numbers
FINGERPRINT_TEXT_KEYS: frozenset[str] = frozenset(
    key for key in FINGERPRINT_KEYS if key.endswith((".dominant_label", ".class", ".whirl")))


def fingerprint(result: SimulationResult, steady_window: tuple[float, float] | None = None) -> dict[str, Any]:
    """One flat, JSON-safe dict of signatures with exactly the keys of FINGERPRINT_KEYS.

    ``steady_window = (t_start, t_end)`` [s] restricts the analysis to that part of ``result.t``.
    Values are floats, strings or None (undefined, see the module conventions).

    A result may hold only some channels (a measurement: a few probes, no rub force): every
    key that needs a missing channel is None - the station keys of an absent channel, the
    orbit and full-spectrum keys of a disc without both x and y, the rub keys of a rotor
    without ``rub_{rotor}.force`` and ``.contacts``.  The key set never changes.
    """
    return fingerprints([result], steady_window)[0]


def fingerprints(results: list[SimulationResult], steady_window: tuple[float, float] | None = None
                 ) -> list[dict[str, Any]]:
    """The :func:`fingerprint` of each of ``results``.  Results that share their times, speeds,
    keyphasors and scenario (the same objects: an ensemble's members, sim_core.ensemble) share
    the rotors' angles and one least-squares fit of the phase lines for all their channels."""
    outs, signal_sets = zip(*(_fingerprint_but_phases(result, steady_window) for result in results))
    groups: dict[tuple[int, ...], list[int]] = {}
    for k, result in enumerate(results):
        shared = [result.t, getattr(result, "scenario", None)] + [result.channels.get(name)
                                                                   for name in PHASE_REFERENCE_CHANNELS]
        key = tuple(id(x) for x in shared) + (result.omega_L, result.omega_H)
        groups.setdefault(key, []).append(k)
    for members in groups.values():
        first = results[members[0]]
        vectors = _phase_vectors(first, _steady_slice(first.t, steady_window), [signal_sets[k] for k in members])
        for k, member_vectors in zip(members, vectors):
            out = outs[k]
            for name, vector in member_vectors.items():
                for line, c in vector.items():
                    if out[f"{name}.{line}_amp"]:
                        out[f"{name}.{line}_phase"] = float(phase_lag_deg(c))
    return [{key: out[key] if isinstance(out[key], str) else finite_or_none(out[key]) for key in FINGERPRINT_KEYS}
            for out in outs]


def _fingerprint_but_phases(result: SimulationResult, steady_window: tuple[float, float] | None
                            ) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Every key of :func:`fingerprint` but the phases (None), and the displacement signals."""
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
                             rotor_speed(result, rotor), blade_count(result.scenario, rotor))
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

    return out, signals


def _phase_vectors(result: SimulationResult, window: slice,
                   signal_sets: list[dict[str, np.ndarray]]) -> list[dict[str, dict[str, complex]]]:
    """Vector of each of PHASE_LINES per spectral channel of each of ``signal_sets`` (signals of
    results sharing ``result``'s times and keyphasors; :func:`~.order_tracking.line_vectors`)
    against the rotors' keyphasors (:func:`~.runup.rotor_keyphasor`), omitting a line whose
    rotor has no keyphasor or which another line lies within the window's resolution of."""
    t = np.asarray(result.t[window], dtype=float)
    if t.size < 2:
        return [{} for _ in signal_sets]
    angles, speeds = {}, {"L": abs(result.omega_L), "H": abs(result.omega_H)}
    for rotor in ROTORS:
        try:
            angles[rotor] = 2.0 * np.pi * revolutions_at(rotor_keyphasor(result, rotor).events, t)
        except ValueError:      # no keyphasor: the rotor does not turn, or no events
            continue
    # (m, n) -> (rotor, order, line frequency [rad/s])
    lines = {(m, n): ("L", m, m * speeds["L"]) if n == 0 else ("H", n, n * speeds["H"]) for m, n in PHASE_LINES}
    resolution = 2.0 * np.pi / (t[-1] - t[0])
    fitted = {line_name(*line): order * angles[rotor] for line, (rotor, order, omega) in lines.items()
              if rotor in angles and omega > 0
              and all(abs(omega - other[2]) >= resolution for key, other in lines.items() if key != line)}
    if not fitted:
        return [{} for _ in signal_sets]
    vectors = line_vectors({(k, name): signals[name] for k, signals in enumerate(signal_sets)
                            for name in SPECTRAL_CHANNELS if name in signals}, fitted)
    out: list[dict[str, dict[str, complex]]] = [{} for _ in signal_sets]
    for (k, name), vector in vectors.items():
        out[k][name] = vector
    return out
