"""Validity warnings of a result: where the answer lies outside what the model can say.

Each warning is ``{"code", "message", "time_s", "channel"}`` (``time_s`` [s] and ``channel``
may be None).  A flagged run still succeeded; the flag says how far to trust it.  The codes
and their thresholds are in ``docs/model.md`` ("Validity warnings"):

* ``contact_law_exceeded``: a turbine disc penetrates its casing by more than
  CONTACT_LAW_MAX_PENETRATION_SHARE of the rub gap.  The Lankarani-Nikravesh law (eqs. 27-28)
  is Hertz contact with hysteresis: it holds for local indentations small against the bodies;
  a blade tip a whole gap deep into the casing has bent or cut it, which no term models.
* ``not_stationary``: the RMS of a turbine-disc displacement still grows over the kept window
  (last third above the first by NOT_STATIONARY_GROWTH, the middle in between): the
  statistics describe a transient, not the operating point.  Judged only when each third
  spans the beat of the two speeds and a revolution of the slower shaft.
* ``dry_whirl``: full annular rub (contact fraction >= RUB_FULL_ANNULAR_CONTACT_FRACTION) with
  more than DRY_WHIRL_BACKWARD_SHARE of the disc's orbit energy whirling backward against its
  own rotor: the friction-driven instability the contact law reaches only by its extreme.
* ``speed_varies``: the speed profile (``operating.profile``) changes a rotor's speed over the
  kept window by more than SPEED_VARIES_SHARE: the steady-state fingerprint, whose lines sit
  at the start speeds ``operating.omega_L`` / ``omega_H``, does not describe the run; read
  it through order tracking against its keyphasors (1X/2X against speed) instead.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..result import SimulationResult
from .channels import ROTORS
from .rub import RUB_FULL_ANNULAR_CONTACT_FRACTION, rotor_speed
from .spectrum import full_spectrum

#: penetration [share of the rub gap] beyond which the contact law is not trusted
CONTACT_LAW_MAX_PENETRATION_SHARE = 0.5
#: relative RMS growth from the first to the last third of the kept window that flags a run
#: (a beat of the two speeds moves the thirds' RMS by ~10 % at most, 1 % on paper at 200/240)
NOT_STATIONARY_GROWTH = 0.25
#: backward share (against the rotor's spin) of the full-spectrum energy that makes full
#: annular rub a dry whirl
DRY_WHIRL_BACKWARD_SHARE = 0.5

#: change of a rotor's speed over the kept window [share of its largest |speed| there] that
#: smears a steady line over more than its Hann skirt on a 1 s window at 200 rad/s (1 %, 2 rad/s)
SPEED_VARIES_SHARE = 0.01

#: turbine disc and the casing its blades rub, per rotor (docs/model.md, "Layout")
RUB_PAIRS = {"L": ("LP_turbine_disc", "outer_casing"), "H": ("HP_turbine_disc", "inner_casing")}
#: channels whose RMS growth marks a run not stationary
GROWTH_CHANNELS = tuple(f"{disc}.{d}" for disc, _ in RUB_PAIRS.values() for d in ("x", "y"))
#: rub gap key of each rotor in ``faults.rub``
GAP_KEYS = {"L": "gap_L", "H": "gap_H"}


def warning(code: str, message: str, time_s: float | None = None, channel: str | None = None) -> dict[str, Any]:
    return {"code": code, "message": message, "time_s": None if time_s is None else float(time_s),
            "channel": channel}


def _static_offsets(result: SimulationResult) -> dict[str, np.ndarray]:
    """Static disc-minus-casing offset [m] (x, y) per rotor: zero without gravity (the gaps
    are measured from the static position, as the integrator does)."""
    if not result.scenario["structure"].get("gravity", {}).get("enabled"):
        return {rotor: np.zeros(2) for rotor in ROTORS}
    from ..linear import static_equilibrium
    from ..model import build_model
    from ..scenario import parse_scenario

    model = build_model(parse_scenario(result.scenario))
    q = static_equilibrium(model)
    stations = model.structure.stations
    return {rotor: np.array([q[stations[disc].x] - q[stations[casing].x], q[stations[disc].y] - q[stations[casing].y]])
            for rotor, (disc, casing) in RUB_PAIRS.items()}


def contact_law_warnings(result: SimulationResult) -> list[dict[str, Any]]:
    """``contact_law_exceeded`` per rotor whose deepest radial penetration (disc relative to
    its casing, from the static position, minus the gap) exceeds the share of the gap."""
    rub = result.scenario["faults"]["rub"]
    if not rub["enabled"]:
        return []
    out = []
    offsets = None
    for rotor, (disc, casing) in RUB_PAIRS.items():
        names = [f"{s}.{d}" for s in (disc, casing) for d in ("x", "y")]
        if any(n not in result.channels for n in names) or result.t.size == 0:
            continue
        offsets = offsets if offsets is not None else _static_offsets(result)
        dx = result.channels[f"{disc}.x"] - result.channels[f"{casing}.x"] - offsets[rotor][0]
        dy = result.channels[f"{disc}.y"] - result.channels[f"{casing}.y"] - offsets[rotor][1]
        radius = np.hypot(dx, dy)
        k = int(np.argmax(radius))
        gap = float(rub[GAP_KEYS[rotor]])
        penetration = float(radius[k]) - gap
        if penetration > CONTACT_LAW_MAX_PENETRATION_SHARE * gap:
            share = math.inf if gap == 0.0 else penetration / gap
            out.append(warning(
                "contact_law_exceeded",
                f"{disc} penetrates the {casing} by {penetration * 1e6:.3g} um, {share:.3g} x the "
                f"{gap * 1e6:.3g} um gap (the contact law holds below {CONTACT_LAW_MAX_PENETRATION_SHARE:g} x)",
                float(result.t[k]), f"rub_{rotor}.force"))
    return out


def _slowest_modulation_period(omega_L: float, omega_H: float) -> float:
    """The longest period [s] that modulates a healthy steady response: the beat of the two
    speeds and a revolution of the slower turning shaft (0 when neither turns)."""
    periods = [2.0 * math.pi / abs(w) for w in (omega_L, omega_H) if w != 0.0]
    if omega_L != omega_H:
        periods.append(2.0 * math.pi / abs(omega_H - omega_L))
    return max(periods, default=0.0)


def not_stationary_warnings(result: SimulationResult) -> list[dict[str, Any]]:
    """``not_stationary`` per disc channel whose mean-removed RMS grows through the thirds of
    the kept window by more than NOT_STATIONARY_GROWTH.

    A third shorter than the slowest modulation period (the beat, or a revolution of the
    slower shaft) cannot tell growth from a beat's swell, so such a window is not judged."""
    if result.t.size / 3 / result.sample_rate < _slowest_modulation_period(result.omega_L, result.omega_H):
        return []
    out = []
    for name in GROWTH_CHANNELS:
        if name not in result.channels or result.channels[name].size < 30:
            continue
        thirds = np.array_split(np.asarray(result.channels[name], dtype=float), 3)
        rms = [float(np.sqrt(np.mean((part - part.mean()) ** 2))) for part in thirds]
        if rms[0] < rms[1] < rms[2] and rms[2] > (1.0 + NOT_STATIONARY_GROWTH) * rms[0]:
            out.append(warning(
                "not_stationary",
                f"RMS of {name} grows {rms[0] * 1e6:.3g} -> {rms[1] * 1e6:.3g} -> {rms[2] * 1e6:.3g} um over "
                f"the thirds of the kept window (flagged above +{NOT_STATIONARY_GROWTH:.0%}): still a transient",
                float(result.t[-1]), name))
    return out


def dry_whirl_warnings(result: SimulationResult) -> list[dict[str, Any]]:
    """``dry_whirl`` per rotor in full annular rub whose disc whirls mostly backward."""
    out = []
    for rotor, (disc, _) in RUB_PAIRS.items():
        contacts = result.channels.get(f"rub_{rotor}.contacts")
        speed = rotor_speed(result, rotor)
        if contacts is None or contacts.size == 0 or speed == 0.0:
            continue
        fraction = float(np.mean(np.rint(contacts) >= 1.0))
        if fraction < RUB_FULL_ANNULAR_CONTACT_FRACTION:
            continue
        spectrum = full_spectrum(result.channels[f"{disc}.x"], result.channels[f"{disc}.y"], result.sample_rate)
        if spectrum.backward_share is None:
            continue
        against_spin = spectrum.backward_share if speed > 0 else spectrum.forward_share
        if against_spin > DRY_WHIRL_BACKWARD_SHARE:
            out.append(warning(
                "dry_whirl",
                f"full annular rub (contact fraction {fraction:.3f}) with {against_spin:.0%} of the {disc} orbit "
                f"energy whirling backward against its rotor: dry-friction whirl",
                None, f"{disc}.x"))
    return out


def speed_varies_warnings(result: SimulationResult) -> list[dict[str, Any]]:
    """``speed_varies`` per rotor whose speed changes over the kept window by more than
    SPEED_VARIES_SHARE (from the ``speed_L``/``speed_H`` channels; results without them
    were run at constant speed)."""
    out = []
    for rotor in ROTORS:
        speed = result.channels.get(f"speed_{rotor}")
        if speed is None or speed.size == 0:
            continue
        low, high = float(speed.min()), float(speed.max())
        if high - low > SPEED_VARIES_SHARE * max(abs(low), abs(high)):
            out.append(warning(
                "speed_varies",
                f"omega_{rotor} runs {speed[0]:.4g} -> {speed[-1]:.4g} rad/s over the kept window (range "
                f"{low:.4g}-{high:.4g}): the steady-state fingerprint's lines at the start speed do not "
                "describe this run; use order tracking against the keyphasor (Bode, polar)",
                None, f"speed_{rotor}"))
    return out


def validity_warnings(result: SimulationResult) -> list[dict[str, Any]]:
    """Every validity warning of a result (possibly none), in code order."""
    return (contact_law_warnings(result) + not_stationary_warnings(result) + dry_whirl_warnings(result)
            + speed_varies_warnings(result))
