"""Statistics over ensemble members, the step check, and the warnings they raise.

An ensemble (``simulation.ensemble``) integrates members from slightly perturbed initial
states in one kernel call.  Where the response is regular they stay together (spread 0);
where it is chaotic they separate within a few tenths of a second and their fingerprints
scatter: a fingerprint value is then the mean over the members with its standard
deviation, min and max (:func:`ensemble_fingerprint`).

Two warnings are raised here (``SimulationResult.warnings``):

- ``multistable``: members in different rub classes, or a robust statistic (RMS rub force,
  contact fraction, turbine-disc RMS) whose member values fall into two groups separated
  by more than 20 % of the largest value and 4x the spread inside either group;
- ``step_not_converged``: with ``simulation.check_step`` the run is repeated at half the step
  and a fingerprint value moved by more than 1 % (:func:`statistic_differences`).

Orbit inclinations are axes, defined modulo pi (-1.57 and +1.57 rad are one axis): their
ensemble mean is the axial mean (half the angle of the mean of exp(2i theta)) and their
differences are taken modulo pi (docs/validation.md, "Step convergence").  Phase lags
(``*_phase``, deg) are angles modulo 360 deg (359 and 1 deg are 2 deg apart): circular mean
(the angle of the mean of exp(i phi)) and differences modulo 360 deg; the step check compares
a phase change as the move ``A |dphi|`` of its line's vector (A the line's ``_amp``) against
``max(A, metre floor of the station)`` (docs/model.md, step convergence).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.stats import t as student_t

from .result import SimulationResult
from .signatures import FINGERPRINT_KEYS, fingerprints

#: a fingerprint value moving by more than this share under step halving is not converged
STEP_TOLERANCE = 0.01
#: values below this share of their scale are compared on the scale (a 1e-12 m line next to a
#: 1e-5 m orbit is rounding, not a statistic): metres against 1 % of the station's RMS,
#: shares against 0.01, orbit inclinations against 0.01 pi rad / (1 - (minor/major)^2)
FLOOR_SHARE = 0.01
#: harmonic ratios (``ratio_*``) are compared against at least this: a harmonic below 5 % of
#: 1X is not what a looseness reading rests on, and its share moves with the step at the
#: 1e-3 level (paper preset at h/2: 0.0069 -> 0.0065)
RATIO_FLOOR = 0.05
#: chance of calling at least one of the ~180 compared ensemble means "moved" when none did
#: (family-wise false-alarm rate): each mean is tested at FAMILY_FALSE_ALARM / (number compared)
#: against Student's t.  A fixed 2 sigma per value raised ~8 alarms per check by chance alone:
#: two 8-member ensembles at the same step, differing only in a 3 nm initial offset, had 14
#: (loose), 15 (rub) and 14 (loose_rub) of ~170 means beyond 2 standard errors, none beyond 3.3
FAMILY_FALSE_ALARM = 0.01
#: statistics tested for two groups of members (``multistable``)
ROBUST_KEYS = ("rub_L.rms_force", "rub_H.rms_force", "rub_L.contact_fraction", "rub_H.contact_fraction",
               "LP_turbine_disc.x.rms", "HP_turbine_disc.x.rms")
#: phase lags are angles modulo this [deg]
PHASE_PERIOD_DEG = 360.0
#: an angle's members have a mean direction only where the Rayleigh test rejects uniformity at this
RAYLEIGH_ALPHA = 0.01
BIMODAL_GAP_SHARE = 0.2
BIMODAL_GAP_SPREADS = 4.0


def member_fingerprints(result: SimulationResult) -> list[dict[str, Any]]:
    """The fingerprint of each member, member 1 first (their times, speeds and keyphasors are
    the same objects: one phase reference for all, :func:`~sim_core.signatures.fingerprint.fingerprints`)."""
    return fingerprints([replace(result, channels=channels, members=[]) for channels in result.member_channels()])


def ensemble_fingerprint(fingerprints: list[dict[str, Any]]) -> dict[str, Any]:
    """Per key: numbers as ``{"mean", "std", "min", "max"}`` (population std; None where a
    member has None), strings as ``{"mode", "values"}`` (most common, the distinct values)."""
    out: dict[str, Any] = {}
    for key in FINGERPRINT_KEYS:
        values = [fp[key] for fp in fingerprints]
        if any(isinstance(v, str) for v in values):
            counts = Counter(values)
            out[key] = {"mode": counts.most_common(1)[0][0], "values": sorted(counts)}
        elif any(v is None for v in values):
            out[key] = None
        elif _angle_period(key):
            out[key] = _circular_statistics(np.asarray(values, dtype=float), _angle_period(key))
        else:
            a = np.asarray(values, dtype=float)
            out[key] = {"mean": float(a.mean()), "std": float(a.std()), "min": float(a.min()), "max": float(a.max())}
    return out


def _is_phase(key: str) -> bool:
    return key.endswith("_phase") and FINGERPRINT_KEYS[key][0] == "deg"


def _angle_period(key: str) -> float | None:
    """The period of an angle key: 360 deg for a phase lag, pi for an orbit inclination (an
    axis); None for any other key."""
    if _is_phase(key):
        return PHASE_PERIOD_DEG
    return math.pi if key.endswith(".inclination") else None


def circular_difference(a: float, b: float, period: float) -> float:
    """``b - a`` for angles defined modulo ``period``, into [-period/2, period/2)."""
    return (b - a + 0.5 * period) % period - 0.5 * period


def _circular_statistics(angles: np.ndarray, period: float) -> dict[str, float]:
    """Mean, std, min and max of angles modulo ``period``: the mean is the angle of the mean of
    exp(2 pi i angle / period), scaled back; each angle is taken within period/2 of it for std,
    min and max."""
    w = 2.0 * math.pi / period
    mean = math.atan2(float(np.sin(w * angles).mean()), float(np.cos(w * angles).mean())) / w
    if period == PHASE_PERIOD_DEG:
        mean %= period                   # phase lags are reported in [0, 360)
    near = mean + np.array([circular_difference(mean, float(a), period) for a in angles])
    return {"mean": mean, "std": float(near.std()), "min": float(near.min()), "max": float(near.max())}


def rayleigh_p(length: float, members: int) -> float:
    """p-value of the Rayleigh test that ``members`` angles with mean resultant length
    ``length`` are uniform round the circle (Greenwood and Durand's small-sample form, Zar,
    Biostatistical Analysis, eq. 27.4: ``exp(sqrt(1 + 4N + 4(N^2 - R_n^2)) - (1 + 2N))``,
    R_n = N R)."""
    n, r_n = members, members * length
    return min(1.0, math.exp(math.sqrt(1.0 + 4.0 * n + 4.0 * max(n * n - r_n * r_n, 0.0)) - (1.0 + 2.0 * n)))


def circular_standard_error(angles: np.ndarray, period: float) -> float:
    """Standard error of the mean direction of angles modulo ``period`` (Fisher 1993, eq. 4.21:
    ``sqrt((1 - rho_2) / (2 N R^2))``, R the mean resultant length, rho_2 the mean cosine of
    twice the deviations from the mean), in the angles' unit.  Angles spread round the circle
    have no meaningful mean: std / sqrt(N - 1) of the unwrapped angles stays finite there and
    made large ensembles flag such phase lags as moved.  The error is infinite (no mean
    direction) where the Rayleigh test cannot tell the angles from uniform at
    :data:`RAYLEIGH_ALPHA`: Fisher's large-sample error is too small there (a nearly uniform 2X
    phase of 64 members flagged as moved).  Four members need R >= 0.985 (a spread of about
    10 deg, already far from resolving a 1 % move); fewer never have a mean direction."""
    w = 2.0 * math.pi / period
    z = np.exp(1j * w * np.asarray(angles, dtype=float))
    resultant = complex(z.mean())
    length = abs(resultant)
    if z.size > 1 and rayleigh_p(length, z.size) > RAYLEIGH_ALPHA:      # R = 0 gives p = 1
        return math.inf
    rho_2 = float((z ** 2 * (resultant.conjugate() / length) ** 2).real.mean())
    return math.sqrt(max(1.0 - rho_2, 0.0) / (2.0 * z.size * length ** 2)) / w


def angle_standard_errors(fingerprints: list[dict[str, Any]]) -> dict[str, float]:
    """:func:`circular_standard_error` of every phase lag [deg] and orbit inclination [rad]
    defined in all members."""
    out = {}
    for key in FINGERPRINT_KEYS:
        values = [fp[key] for fp in fingerprints]
        if _angle_period(key) and all(isinstance(v, float) for v in values):
            out[key] = circular_standard_error(np.asarray(values), _angle_period(key))
    return out


def _two_groups(values: np.ndarray) -> bool:
    v = np.sort(values)
    if v.size < 2 or v[-1] == v[0]:
        return False
    gaps = np.diff(v)
    cut = int(np.argmax(gaps)) + 1
    spread = max(v[:cut].std(), v[cut:].std())
    return bool(gaps[cut - 1] > BIMODAL_GAP_SHARE * np.abs(v).max() and gaps[cut - 1] > BIMODAL_GAP_SPREADS * spread)


def multistable_reasons(fingerprints: list[dict[str, Any]]) -> list[str]:
    """Why the members do not describe one attractor (empty if they do)."""
    reasons = []
    for rotor in ("L", "H"):
        classes = sorted({fp[f"rub_{rotor}.class"] for fp in fingerprints} - {None})
        if len(classes) > 1:
            reasons.append(f"rub_{rotor} members in classes {', '.join(classes)}")
    for key in ROBUST_KEYS:
        values = [fp[key] for fp in fingerprints]
        if all(isinstance(v, float) for v in values) and _two_groups(np.asarray(values)):
            reasons.append(f"{key} in two groups: {', '.join(f'{v:.4g}' for v in sorted(values))}")
    return reasons


def flag_multistable(result: SimulationResult, fingerprints: list[dict[str, Any]]) -> None:
    reasons = multistable_reasons(fingerprints)
    if reasons:
        result.add_warning("multistable", f"{result.ensemble_size} ensemble members: " + "; ".join(reasons))


def _floor(key: str, unit: str, means: dict[str, Any]) -> float:
    if unit == "m":
        station = key.split(".")[0]
        rms = [means.get(f"{station}.{d}.rms") for d in ("x", "y")]
        return FLOOR_SHARE * max([abs(r["mean"]) for r in rms if isinstance(r, dict)] + [0.0])
    if ".ratio_" in key:
        return RATIO_FLOOR
    if unit in ("-", "1/rev"):
        return FLOOR_SHARE
    if unit == "rad":
        # an orbit's inclination is defined only as far as the orbit is not a circle: its
        # sensitivity to the semi-axes grows as 1 / (1 - (minor/major)^2)
        base = key.rsplit(".", 1)[0]
        major, minor = means.get(f"{base}.major"), means.get(f"{base}.minor")
        roundness = (minor["mean"] / major["mean"]) ** 2 if (isinstance(major, dict) and isinstance(minor, dict)
                                                            and major["mean"] > 0) else 0.0
        return FLOOR_SHARE * math.pi / max(1.0 - roundness, FLOOR_SHARE)
    return 0.0


def _line_amplitude(phase_key: str, a: dict[str, Any], b: dict[str, Any]) -> float:
    """Largest mean amplitude [m] of a phase key's line at h and at h/2 (0 where undefined)."""
    amp_key = phase_key.removesuffix("_phase") + "_amp"
    return max([abs(v[amp_key]["mean"]) for v in (a, b) if isinstance(v.get(amp_key), dict)] + [0.0])


def statistic_differences(a: dict[str, Any], b: dict[str, Any], members: int,
                          angle_errors: tuple[dict[str, float], dict[str, float]] = ({}, {})) -> dict[str, dict[str, Any]]:
    """Relative differences of the numeric values of two ensemble fingerprints (run at h and
    at h/2): ``{key: {"h", "h_half", "relative", "significant"}}``.

    ``relative = |b - a| / max(|a|, |b|, floor)`` (floors: :data:`FLOOR_SHARE`,
    :data:`RATIO_FLOOR`; inclinations differ modulo pi); a phase lag on a line of amplitude A
    [m] is compared as ``A |dphi [rad]| / max(A, metre floor)`` (and so is its standard error),
    its difference modulo 360 deg; a difference is significant above
    :data:`STEP_TOLERANCE` and, with more than one member, beyond Student's t quantile
    (2 (members - 1) degrees of freedom) at :data:`FAMILY_FALSE_ALARM` shared by the compared
    values (Bonferroni) in combined standard errors of the two means (of a phase lag or an
    inclination, the circular ones of ``angle_errors``, :func:`angle_standard_errors` of the
    members at h and at h/2, where given).  ``resolution`` is the
    relative difference the check could detect there (threshold x standard error / scale; 0 for
    one member; None for an angle without a mean direction, :func:`circular_standard_error`):
    where it exceeds 1 % the ensemble is too small to show 1 %.
    """
    compared = {}
    for key, (unit, _) in FINGERPRINT_KEYS.items():
        va, vb = a.get(key), b.get(key)
        if not (isinstance(va, dict) and isinstance(vb, dict) and "mean" in va and "mean" in vb):
            continue
        if _is_phase(key):
            # a phase change dphi on a line of amplitude A moves its vector by about A |dphi|:
            # compared in metres, as the line's amplitude is, against max(A, the station's floor)
            amplitude = _line_amplitude(key, a, b)
            per_unit, scale = amplitude * math.pi / 180.0, max(amplitude, _floor(key, "m", a))   # [m/deg], [m]
        else:
            per_unit, scale = 1.0, max(abs(va["mean"]), abs(vb["mean"]), _floor(key, unit, a))
        if scale > 0.0:
            compared[key] = (va, vb, scale, per_unit)
    threshold = (float(student_t.ppf(1.0 - FAMILY_FALSE_ALARM / (2.0 * len(compared)), 2 * (members - 1)))
                 if members > 1 and compared else 0.0)
    out = {}
    for key, (va, vb, scale, per_unit) in compared.items():
        period = _angle_period(key)
        diff = per_unit * abs(circular_difference(va["mean"], vb["mean"], period) if period
                              else vb["mean"] - va["mean"])
        relative = diff / scale
        naive = math.sqrt(max(members - 1, 1))
        standard_error = per_unit * math.hypot(angle_errors[0].get(key, va["std"] / naive),
                                               angle_errors[1].get(key, vb["std"] / naive)) if per_unit else 0.0
        significant = relative > STEP_TOLERANCE and (members == 1 or diff > threshold * standard_error)
        resolution = threshold * standard_error / scale
        out[key] = {"h": va["mean"], "h_half": vb["mean"], "relative": relative, "significant": significant,
                    "resolution": resolution if math.isfinite(resolution) else None}
    return out


def is_resolved(difference: dict[str, Any]) -> bool:
    """Whether the check could detect a 1 % move of this value (its ``resolution``)."""
    return difference["resolution"] is not None and difference["resolution"] <= STEP_TOLERANCE


def step_check(coarse: list[dict[str, Any]], fine: list[dict[str, Any]], step: float | None,
               half_step: float | None) -> dict[str, Any]:
    """The record ``info["step_check"]`` of the same members' fingerprints at ``step`` (``coarse``)
    and at ``half_step`` [s]: every difference, the values resolved to 1 %, the worst move and
    the values that moved significantly by more than 1 % (``not_converged``)."""
    diffs = statistic_differences(ensemble_fingerprint(coarse), ensemble_fingerprint(fine), len(coarse),
                                  (angle_standard_errors(coarse), angle_standard_errors(fine)))
    worst = max(diffs, key=lambda k: diffs[k]["relative"]) if diffs else None
    return {"step_s": step, "half_step_s": half_step, "tolerance": STEP_TOLERANCE, "members": len(coarse),
            "family_false_alarm": FAMILY_FALSE_ALARM, "resolved": sum(is_resolved(d) for d in diffs.values()),
            "max_relative": diffs[worst]["relative"] if worst else 0.0, "worst_key": worst,
            "not_converged": sorted(k for k, d in diffs.items() if d["significant"]), "differences": diffs}


def check_step(result: SimulationResult, half_step: float, coarse: list[dict[str, Any]],
               fine: list[dict[str, Any]]) -> None:
    """Record in ``result`` how its members' fingerprints (``coarse``) move at ``half_step`` [s]
    (``fine``: the twin's) in ``info["step_check"]`` and warn ``step_not_converged`` if a value
    moved significantly by more than 1 %."""
    check = result.info["step_check"] = step_check(coarse, fine, result.info.get("step"), half_step)
    moved = check["not_converged"]
    if moved:
        diffs = check["differences"]
        top = sorted(moved, key=lambda k: -diffs[k]["relative"])[:5]
        result.add_warning("step_not_converged", (
            f"{len(moved)} fingerprint values move by more than {100 * STEP_TOLERANCE:.0f} % at half the step "
            f"({result.info.get('step'):.3g} s -> {half_step:.3g} s), largest: "
            + ", ".join(f"{k} {100 * diffs[k]['relative']:.1f} %" for k in top) + _transient_hint(result)))


def _transient_hint(result: SimulationResult) -> str:
    """Why values may move although the step is fine: a window that starts before the slowest
    linear mode has decayed to 10 % (half its 1 % time, ``info.transient``; the rule of the
    default ``simulation.discard``) keeps a step-dependent remnant of the start transient
    (docs/validation.md, "Step convergence": on paper at 0.3 s, none from 0.6 s)."""
    transient = result.info.get("transient") or {}
    discarded, decay = transient.get("discarded_s"), transient.get("slowest_linear_decay_to_1pct_s")
    if discarded is None or not decay or discarded >= 0.5 * decay:
        return ""
    return (f"; the window starts at {discarded:g} s, before the slowest linear mode has decayed to 10 % "
            f"({0.5 * decay:.2f} s): a longer simulation.discard removes the start transient's remnant")
