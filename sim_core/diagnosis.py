"""Diagnosis: a measured fingerprint against a library of simulated fault hypotheses at the
measured operating point, ranked by a documented distance.

Hypothesis library (:func:`hypotheses`, grid in :data:`DEFAULT_GRID`)
----------------------------------------------------------------------
The base is the ``paper`` preset at the measured ``omega_L``, ``omega_H`` (simulation
``duration`` 1.0 s, ``discard`` 0.3 s, 10 kHz unless the caller's ``simulation`` settings
say otherwise).  Families and their severity parameters:

* ``healthy``: no fault;
* ``loose``: ``faults.looseness`` on the ``pedestal`` (bearing3, the HP support, by default),
  every pair of ``k_p1_ratio`` (``k_p1 = ratio x k_p2``, ``k_p2`` = the pedestal stiffness)
  and ``delta_1``;
* ``rub``: ``faults.rub`` with **one gap for both rotors** (``gap_L = gap_H = gap``).  In this
  layout the rotor whose orbit is larger (the HP disc at 200/240 rad/s) rubs first and its
  rub bounds the other; a per-rotor grid would square the library for a parameter the
  measured orbit rarely separates.  The recovered ``gap`` is the clearance of the rotor that
  rubs (see ``rub_rotor`` of the ranked entry);
* ``loose_rub``: both, over the ``loose_rub`` grid (every combination).

A rub hypothesis whose simulation never touches (``rub_L.class`` and ``rub_H.class`` both
``none``) is the healthy (or loose) machine; it is ranked under that effective family
(``family`` keeps the asked one).

Unknown imbalance (:func:`imbalance_step`)
------------------------------------------
The imbalance ``e_L``, ``e_H`` is fitted with the **healthy** model to the measured 1X lines:
``e_L`` to the ``1X_L`` line and ``e_H`` to the ``1X_H`` line of the first measured x channel
in :data:`CALIBRATION_STATIONS` (turbine discs first: the pedestals' 1X is what looseness
changes most).  Run 0 is at the nominal ``e`` (1e-5 m, Table 1); each further run multiplies
``e`` by ``(A_measured / A_simulated) ** (1 / s)``, with ``s = 1`` (the linearised system is
linear in ``e``) on the first step and the secant slope ``d ln A / d ln e`` of the last two
runs (clamped to 0.25 .. 4) afterwards; a step is clamped to 1/3 .. 3 and ``e`` to 0.05 ..
20 x nominal.  The system is not linear (Hertz contacts in 4 um clearances; near 200/240 rad/s
the healthy response even jumps between branches), hence :data:`CALIBRATION_RUNS` = 2 runs
before the library.  ``e`` is rounded to a 2^(1/32) (2.2 %) log grid so that diagnoses of
similar measurements share cached simulations.  At ``|omega_L| = |omega_H|`` (one 1X line)
both are scaled by that line.

``healthy`` and ``loose`` hypotheses run at the fitted ``e``; ``rub`` and ``loose_rub`` at
``max(e_fit, e_nominal)`` per rotor, rounded up on a 2^(1/4) grid (:func:`rub_imbalance`): a
rubbing rotor's 1X is bounded by the casing, not set by the imbalance (measured: the HP disc
1X at a 20 um gap is 2.19e-5 m +- 0.5 % for e = 5e-6 .. 1.5e-5 m), so the healthy model reads
a bounded orbit as a small imbalance, and a rub hypothesis run at that small ``e`` may never
reach its casing (and at e = 3e-6 m the healthy rotor drops to a chaotic low branch).

Distance (:func:`distance`)
---------------------------
Over the fingerprint keys both fingerprints have (not None), each feature gives
``z = (f(measured) - f(simulated)) / scale`` and a robust loss ``rho = min(|z|, RHO_CAP)``
(``RHO_CAP`` = 3: one chaotic feature cannot dominate).  A group's loss is the root mean
square of its features' ``rho`` (fault evidence is local - one loose pedestal among four
measured channels - and a plain mean would dilute it); ``D = sum(weight * group loss) /
sum(weight)`` over the groups present, so ``0 <= D <= RHO_CAP`` whatever was measured.
Amplitudes go through ``f = ln(max(a, floor))`` with ``floor = AMPLITUDE_FLOOR`` (1e-3, -60 dB)
x the measured RMS of that channel, at least ``ABSOLUTE_FLOOR``: below it live sensor noise
(2 % white noise reads ~4e-4 x RMS per line) and the chaotic scatter of small lines.

==============  ============================================  ========================  ======  =====================
group           keys (of each measured channel)               f, scale                  weight  why
==============  ============================================  ========================  ======  =====================
``offset``      ``{ch}.mean``                                 a; 2 um + 15 % of the     3.0     loose pedestal floats
                                                              larger abs(offset)                at ~delta_1/2 (#1
                                                                                                marker; wanders by
                                                                                                ~15 % with rub)
``orbit``       ``{disc}.orbit.major/minor``,                 ln a; ln 1.25             3.0     rub bounds the orbit
                ``{disc}.orbit_1X_*.major/minor``                                               at about the gap
``line_1X``     ``{ch}.1X_L_amp``, ``{ch}.1X_H_amp``          ln a; ln 2                2.0     1X collapse (rub),
                                                                                                100x 1X at a loose
                                                                                                pedestal
``line_2X``     ``{ch}.2X_L_amp``, ``{ch}.2X_H_amp``          ln a; ln 3                1.0     2X at the loose
                                                                                                pedestal
``rms``         ``{ch}.rms``                                  ln a; ln 2                1.0     broadband size, y too
``impulsive``   ``{ch}.crest_factor``, ``{ch}.kurtosis``      ln v; ln 1.5              1.0     casings knocked by
                                                                                                the loose pedestal
``whirl``       ``{disc}.full.backward_share``                ln max(v, 1e-3); ln 4     0.5     rub raises it (1e-3 ..
                                                                                                5e-3); the floor sits
                                                                                                above sensor noise
==============  ============================================  ========================  ======  =====================

Weight 0 (left out): the combination lines ``X_L+X_H``, ``X_H-X_L`` (their rub rise is within
the chaotic scatter, ``docs/validation.md``), harmonic ratios ``ratio_*`` (the 1X and 2X lines
carry them, and a ratio reads a skirt where there is no peak), ``beat_*`` (faults replace the
beat by other modulations), ``dominant_*`` and the whirl labels (categorical and
chaos-dependent), ``max_abs`` (offset plus amplitude: redundant), ``inclination`` (depends on
the imbalance phases, which are unknown) and every ``rub_*`` key (a measurement has no rub
force).

Ranking and confidence (:func:`rank`)
-------------------------------------
A hypothesis (a :data:`LIBRARY_MEMBERS`-member ensemble: one realisation of a chaotic response
is an anecdote, ``docs/diagnosis.md`` section 2) scores its members' mean ``D``, their standard
deviation ``distance_sd`` beside it.  Hypotheses sort by ``D``.  Each (effective) family scores its best ``D_f``; family
probabilities are ``p_f ~ exp(-(D_f - D_best) / TEMPERATURE)`` (0.1) and the confidence is
``p`` of the first family.  **Cannot tell apart** (``distinguishable = False``) when the best
hypothesis of another family is within ``MARGIN`` (0.12) of the best; both families are then
named (``indistinguishable_from``).  ``MARGIN`` is about the spread of ``D`` between chaotic
realisations of one hypothesis (initial LP disc offsets of -0.2 .. 0.8 um, 2 % noise):
0.03-0.05 for rub, 0.1-0.15 for looseness, more for loose+rub, whose pedestal wanders.
Severity: per parameter of the best hypothesis its value, the neighbouring grid values, the
values whose best hypothesis (same family) lies within ``MARGIN`` (a parameter without effect
there - ``delta_1`` once ``k_p1 > 0`` holds the pedestal out of its gap - spans its grid and is
``identified: False``) and the ``range`` of the truth: from the grid neighbour below the least
value within the margin to the one above the largest (tied hypotheses come first by chance).
"""

from __future__ import annotations

import copy
import itertools
import math
import statistics
from collections import Counter
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

from .presets import preset_dict
from .scenario import ScenarioError, parse_scenario
from .signatures import (DISPLACEMENT_CHANNELS, LOOSENESS_CHANNELS, ORBIT_DISCS, SPECTRAL_CHANNELS,
                         line_name)

FAMILIES = ("healthy", "loose", "rub", "loose_rub")
PEDESTALS = ("bearing1", "bearing3", "bearing4")

#: the library of :func:`hypotheses` unless a grid is given (values in SI: m, ratio of k_p2)
DEFAULT_GRID: dict[str, Any] = {
    "families": list(FAMILIES),
    "pedestal": "bearing3",
    "loose": {"k_p1_ratio": [0.0, 0.03, 0.1, 0.3], "delta_1": [2e-5, 3.5e-5, 5e-5, 7e-5]},
    "rub": {"gap": [1e-5, 1.5e-5, 2e-5, 3e-5, 4.5e-5]},
    # the rub gaps again: a coarser gap axis here would let rub alone win on the orbit size
    "loose_rub": {"k_p1_ratio": [0.0, 0.1], "delta_1": [3e-5, 5e-5], "gap": [1e-5, 1.5e-5, 2e-5, 3e-5, 4.5e-5]},
}
FAMILY_PARAMS = {"healthy": (), "loose": ("k_p1_ratio", "delta_1"), "rub": ("gap",),
                 "loose_rub": ("k_p1_ratio", "delta_1", "gap")}
PARAM_BOUNDS = {"k_p1_ratio": (0.0, 10.0), "delta_1": (1e-7, 1e-3), "gap": (1e-7, 1e-3)}
#: at most this many library points (grid limit)
MAX_HYPOTHESES = 200
#: each hypothesis runs as an ensemble of at least this many members (``simulation.ensemble``)
LIBRARY_MEMBERS = 4

# ------------------------------------------------------------------- imbalance calibration
NOMINAL_E = 1e-5
CALIBRATION_RUNS = 2
CALIBRATION_STATIONS = {
    "L": ("LP_turbine_disc", "HP_turbine_disc", "bearing4_pedestal", "bearing1_pedestal", "outer_casing",
          "inner_casing", "bearing3_pedestal"),
    "H": ("HP_turbine_disc", "LP_turbine_disc", "inner_casing", "outer_casing", "bearing4_pedestal",
          "bearing1_pedestal", "bearing3_pedestal"),
}
E_BOUNDS = (0.05 * NOMINAL_E, 20.0 * NOMINAL_E)
STEP_BOUNDS = (1.0 / 3.0, 3.0)
SLOPE_BOUNDS = (0.25, 4.0)
E_GRID_STEPS_PER_OCTAVE = 32
RUB_E_STEPS_PER_OCTAVE = 4
#: |omega_L| and |omega_H| closer than this share are one 1X line
SAME_LINE_RELATIVE = 0.01

# ------------------------------------------------------------------- distance
RHO_CAP = 3.0
AMPLITUDE_FLOOR = 1e-3
ABSOLUTE_FLOOR = 1e-11
OFFSET_SCALE = 2e-6
OFFSET_RELATIVE = 0.15
BACKWARD_FLOOR = 1e-3
#: group -> (weight, scale of f, kind)
GROUPS: dict[str, tuple[float, float, str]] = {
    "offset": (3.0, OFFSET_SCALE, "linear"),
    "orbit": (3.0, math.log(1.25), "amplitude"),
    "line_1X": (2.0, math.log(2.0), "amplitude"),
    "line_2X": (1.0, math.log(3.0), "amplitude"),
    "rms": (1.0, math.log(2.0), "amplitude"),
    "impulsive": (1.0, math.log(1.5), "log"),
    "whirl": (0.5, math.log(4.0), "share"),
}

# ------------------------------------------------------------------- ranking
MARGIN = 0.12
TEMPERATURE = 0.1
TOP = 5


# =================================================================== library
@dataclass(frozen=True)
class Hypothesis:
    family: str
    params: tuple[tuple[str, float], ...] = ()

    @property
    def param_dict(self) -> dict[str, float]:
        return dict(self.params)

    @property
    def label(self) -> str:
        if not self.params:
            return self.family
        parts = []
        for k, v in self.params:
            parts.append(f"{k}={v:g}" if k == "k_p1_ratio" else f"{k}={v * 1e6:g}um")
        return f"{self.family}({', '.join(parts)})"

    def to_dict(self) -> dict[str, Any]:
        return {"family": self.family, "params": self.param_dict, "label": self.label}


def parse_grid(grid: Mapping[str, Any] | None) -> dict[str, Any]:
    """The library grid: :data:`DEFAULT_GRID` with the given entries replaced, validated."""
    out = copy.deepcopy(DEFAULT_GRID)
    if grid is None:
        return out
    if not isinstance(grid, Mapping):
        raise ScenarioError([("grid", "must be an object")])
    errors: list[tuple[str, str]] = []
    for key, value in grid.items():
        if key == "families":
            if not isinstance(value, list) or not value or any(v not in FAMILIES for v in value):
                errors.append(("grid.families", f"must be a non-empty list of {', '.join(FAMILIES)}"))
            else:
                out["families"] = list(dict.fromkeys(value))
        elif key == "pedestal":
            if value not in PEDESTALS:
                errors.append(("grid.pedestal", f"must be one of {', '.join(PEDESTALS)}"))
            else:
                out["pedestal"] = value
        elif key in ("loose", "rub", "loose_rub"):
            if not isinstance(value, Mapping):
                errors.append((f"grid.{key}", "must be an object of parameter -> list of values"))
                continue
            for param, values in value.items():
                path = f"grid.{key}.{param}"
                if param not in FAMILY_PARAMS[key]:
                    errors.append((path, f"unknown parameter (known: {', '.join(FAMILY_PARAMS[key])})"))
                    continue
                lo, hi = PARAM_BOUNDS[param]
                if (not isinstance(values, list) or not values
                        or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                               for v in values)):
                    errors.append((path, "must be a non-empty list of numbers"))
                    continue
                if any(not lo <= v <= hi for v in values):
                    errors.append((path, f"values must lie in {lo:g} .. {hi:g}"))
                    continue
                out[key][param] = sorted({float(v) for v in values})
        else:
            errors.append((f"grid.{key}", "unknown entry (known: families, pedestal, loose, rub, loose_rub)"))
    if not errors:
        n = len(hypotheses(out))
        if n > MAX_HYPOTHESES:
            errors.append(("grid", f"{n} hypotheses; the limit is {MAX_HYPOTHESES}"))
    if errors:
        raise ScenarioError(errors)
    return out


def hypotheses(grid: Mapping[str, Any]) -> list[Hypothesis]:
    out = []
    for family in grid["families"]:
        names = FAMILY_PARAMS[family]
        if not names:
            out.append(Hypothesis(family))
            continue
        for values in itertools.product(*(grid[family][p] for p in names)):
            out.append(Hypothesis(family, tuple(zip(names, (float(v) for v in values)))))
    return out


def base_scenario(omega_L: float, omega_H: float, simulation: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``paper`` preset at the measured speeds, at the scenario format's simulation defaults
    (the window 0.6-1.3 s: the start transient's step-dependent remnant discarded) unless
    ``simulation`` overrides them."""
    data = preset_dict("paper")
    data["name"] = "diagnosis"
    data["operating"]["omega_L"] = float(omega_L)
    data["operating"]["omega_H"] = float(omega_H)
    data["operating"]["eta"] = None
    data["simulation"].update(simulation or {})
    return parse_scenario(data).model_dump(mode="json")


def with_imbalance(base: Mapping[str, Any], e_L: float, e_H: float, name: str | None = None) -> dict[str, Any]:
    data = copy.deepcopy(dict(base))
    data["imbalance"]["e_L"] = float(e_L)
    data["imbalance"]["e_H"] = float(e_H)
    if name is not None:
        data["name"] = name
    return data


def hypothesis_scenario(base: Mapping[str, Any], hypothesis: Hypothesis, e_fit: tuple[float, float],
                        pedestal: str = "bearing3") -> dict[str, Any]:
    """The validated scenario of one hypothesis (imbalance as the module docstring states)."""
    e_L, e_H = rub_imbalance(e_fit) if hypothesis.family in ("rub", "loose_rub") else e_fit
    data = with_imbalance(base, e_L, e_H, name=f"diagnosis {hypothesis.label}")
    data["simulation"]["ensemble"]["size"] = max(data["simulation"]["ensemble"]["size"], LIBRARY_MEMBERS)
    p = hypothesis.param_dict
    if hypothesis.family in ("loose", "loose_rub"):
        loose = data["faults"]["looseness"]
        loose.update(enabled=True, pedestal=pedestal, delta_1=p["delta_1"],
                     k_p1=p["k_p1_ratio"] * data["structure"]["pedestal"]["stiffness"])
    if hypothesis.family in ("rub", "loose_rub"):
        data["faults"]["rub"].update(enabled=True, gap_L=p["gap"], gap_H=p["gap"])
    return parse_scenario(data).model_dump(mode="json")


# =================================================================== imbalance calibration
def calibration_keys(measured: Mapping[str, Any]) -> dict[str, str]:
    """Rotor -> fingerprint key of the 1X line the imbalance of that rotor is fitted to."""
    out = {}
    for rotor, stations in CALIBRATION_STATIONS.items():
        for station in stations:
            key = f"{station}.x.1X_{rotor}_amp"
            value = measured.get(key)
            if value is not None and value > 0.0:
                out[rotor] = key
                break
    missing = [r for r in ("L", "H") if r not in out]
    if missing:
        raise ScenarioError([("channels", "the imbalance fit needs the x channel of one of "
                                          + ", ".join(CALIBRATION_STATIONS[missing[0]]) + " with a 1X line")])
    return out


def quantise_e(e: float) -> float:
    """``e`` on the 2^(1/32) log grid around NOMINAL_E, within E_BOUNDS."""
    e = min(max(e, E_BOUNDS[0]), E_BOUNDS[1])
    k = round(E_GRID_STEPS_PER_OCTAVE * math.log2(e / NOMINAL_E))
    return float(f"{NOMINAL_E * 2.0 ** (k / E_GRID_STEPS_PER_OCTAVE):.6g}")


def rub_imbalance(e_fit: tuple[float, float]) -> tuple[float, float]:
    """The imbalance of the rub hypotheses: ``max(e_fit, NOMINAL_E)`` per rotor, rounded up on
    a 2^(1/4) grid (the bounded response does not resolve finer; coarse steps share runs)."""
    out = []
    for e in e_fit:
        k = math.ceil(RUB_E_STEPS_PER_OCTAVE * math.log2(max(e, NOMINAL_E) / NOMINAL_E) - 1e-9)
        out.append(float(f"{NOMINAL_E * 2.0 ** (k / RUB_E_STEPS_PER_OCTAVE):.6g}"))
    return out[0], out[1]


def _same_line(measured: Mapping[str, Any]) -> bool:
    wL, wH = abs(measured["omega_L"]), abs(measured["omega_H"])
    return abs(wL - wH) <= SAME_LINE_RELATIVE * max(wL, wH)


def imbalance_step(measured: Mapping[str, Any], history: Sequence[tuple[tuple[float, float], Mapping[str, Any]]]
                   ) -> tuple[float, float]:
    """The next ``(e_L, e_H)`` from the calibration runs so far: [((e_L, e_H), fingerprint), ...]."""
    if not history:
        return NOMINAL_E, NOMINAL_E
    keys = calibration_keys(measured)
    if _same_line(measured):
        keys = {"L": keys["H"], "H": keys["H"]}
    out = []
    for j, rotor in enumerate(("L", "H")):
        key = keys[rotor]
        target = float(measured[key])
        e_last, fp_last = history[-1][0][j], history[-1][1]
        a_last = fp_last.get(key)
        if not a_last or a_last <= 0.0:
            out.append(quantise_e(e_last))
            continue
        slope = 1.0
        if len(history) >= 2:
            e_prev, a_prev = history[-2][0][j], history[-2][1].get(key)
            if a_prev and a_prev > 0.0 and abs(math.log(e_last / e_prev)) > 1e-3:
                slope = math.log(a_last / a_prev) / math.log(e_last / e_prev)
                slope = min(max(slope, SLOPE_BOUNDS[0]), SLOPE_BOUNDS[1])
        factor = (target / a_last) ** (1.0 / slope)
        factor = min(max(factor, STEP_BOUNDS[0]), STEP_BOUNDS[1])
        out.append(quantise_e(e_last * factor))
    if _same_line(measured):
        out = [out[1], out[1]]
    return out[0], out[1]


# =================================================================== distance
@dataclass(frozen=True)
class Term:
    key: str
    group: str
    measured: float
    simulated: float
    z: float
    rho: float

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "group": self.group, "measured": self.measured, "simulated": self.simulated,
                "z": self.z, "rho": self.rho}


def _feature_keys() -> list[tuple[str, str, str | None]]:
    """(key, group, channel whose measured RMS sets the amplitude floor)."""
    out: list[tuple[str, str, str | None]] = []
    for ch in DISPLACEMENT_CHANNELS:
        out.append((f"{ch}.mean", "offset", None))
        out.append((f"{ch}.rms", "rms", ch))
    for ch in SPECTRAL_CHANNELS:
        for m, n in ((1, 0), (0, 1)):
            out.append((f"{ch}.{line_name(m, n)}_amp", "line_1X", ch))
        for m, n in ((2, 0), (0, 2)):
            out.append((f"{ch}.{line_name(m, n)}_amp", "line_2X", ch))
    for ch in LOOSENESS_CHANNELS:
        out.append((f"{ch}.crest_factor", "impulsive", None))
        out.append((f"{ch}.kurtosis", "impulsive", None))
    for disc, filt in ORBIT_DISCS:
        for part in ("major", "minor"):
            out.append((f"{disc}.orbit.{part}", "orbit", f"{disc}.x"))
            out.append((f"{disc}.orbit_{filt}.{part}", "orbit", f"{disc}.x"))
        out.append((f"{disc}.full.backward_share", "whirl", None))
    return out


FEATURES = _feature_keys()


def feature_terms(measured: Mapping[str, Any], simulated: Mapping[str, Any]) -> list[Term]:
    terms = []
    for key, group, floor_channel in FEATURES:
        a, b = measured.get(key), simulated.get(key)
        if a is None or b is None or isinstance(a, str) or isinstance(b, str):
            continue
        _, scale, kind = GROUPS[group]
        if kind == "linear":
            fa, fb = a, b
            scale = scale + OFFSET_RELATIVE * max(abs(a), abs(b))
        elif kind == "amplitude":
            rms = measured.get(f"{floor_channel}.rms") if floor_channel else None
            floor = max(AMPLITUDE_FLOOR * (rms or 0.0), ABSOLUTE_FLOOR)
            fa, fb = math.log(max(a, floor)), math.log(max(b, floor))
        elif kind == "share":
            fa, fb = math.log(max(a, BACKWARD_FLOOR)), math.log(max(b, BACKWARD_FLOOR))
        else:
            if a <= 0.0 or b <= 0.0:
                continue
            fa, fb = math.log(a), math.log(b)
        z = (fa - fb) / scale
        terms.append(Term(key, group, float(a), float(b), z, min(abs(z), RHO_CAP)))
    return terms


def combine(terms: Iterable[Term]) -> tuple[float, dict[str, float]]:
    """D and the loss of each group present (root mean square of its features' rho)."""
    by_group: dict[str, list[float]] = {}
    for term in terms:
        by_group.setdefault(term.group, []).append(term.rho)
    losses = {g: math.sqrt(sum(r * r for r in v) / len(v)) for g, v in by_group.items()}
    weight = sum(GROUPS[g][0] for g in losses)
    if weight == 0.0:
        return math.inf, losses
    return sum(GROUPS[g][0] * loss for g, loss in losses.items()) / weight, losses


def distance(measured: Mapping[str, Any], simulated: Mapping[str, Any]) -> float:
    return combine(feature_terms(measured, simulated))[0]


# =================================================================== ranking
def members_of(simulated: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The member fingerprints of a simulation given as a list of them or as one fingerprint."""
    return [simulated] if isinstance(simulated, Mapping) else list(simulated)


def effective_family(hypothesis: Hypothesis, simulated: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> str:
    """The family a simulation shows: a rub hypothesis none of whose members touches is not rubbing."""
    if hypothesis.family in ("rub", "loose_rub") and _rub_rotor(simulated) is None:
        return "healthy" if hypothesis.family == "rub" else "loose"
    return hypothesis.family


def _rub_rotor(simulated: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> str | None:
    """The rotors that touch their casing in any member ("L", "H", "L+H"), None for none."""
    rotors = [r for r in ("L", "H")
              if any(fp.get(f"rub_{r}.class", "none") != "none" for fp in members_of(simulated))]
    return "+".join(rotors) if rotors else None


def rank(measured: Mapping[str, Any], entries: Sequence[tuple[Hypothesis, Mapping[str, Any] | None]],
         grid: Mapping[str, Any], e_fit: tuple[float, float] | None = None, n_expected: int | None = None,
         extra: Sequence[Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """The ranking of the finished hypotheses (``fingerprint`` None = not finished yet).

    ``extra[i]`` is merged into the ranked entry of ``entries[i]`` (job ids, for the service).
    """
    scored = []
    for i, (hypothesis, simulated) in enumerate(entries):
        if simulated is None:
            continue
        members = members_of(simulated)
        terms = [feature_terms(measured, fp) for fp in members]
        combined = [combine(t) for t in terms]
        distances, groups = [d for d, _ in combined], set.intersection(*(set(losses) for _, losses in combined))
        scored.append({"hypothesis": hypothesis, "members": members, "terms": terms,
                       "distance": statistics.fmean(distances),
                       "distance_sd": _spread(distances),
                       "group_loss": {g: sum(losses[g] for _, losses in combined) / len(combined) for g in groups},
                       "effective_family": effective_family(hypothesis, members),
                       "extra": dict(extra[i]) if extra else {}})
    scored.sort(key=lambda s: (s["distance"], s["hypothesis"].label))
    n_done = len(scored)
    finished_families = {s["hypothesis"].family for s in scored}
    out: dict[str, Any] = {"n_hypotheses": n_expected if n_expected is not None else len(entries),
                           "n_finished": n_done,
                           "families_waiting": [f for f in dict.fromkeys(h.family for h, _ in entries)
                                                if f not in finished_families],
                           "imbalance": None if e_fit is None else
                           {"e_L": e_fit[0], "e_H": e_fit[1],
                            "rub_e_L": rub_imbalance(e_fit)[0], "rub_e_H": rub_imbalance(e_fit)[1]},
                           "margin": MARGIN, "temperature": TEMPERATURE}
    if not scored:
        out.update(ranking=[], families={}, best=None, confidence=None, distinguishable=None,
                   indistinguishable_from=[], deciding_features=[], severity=None)
        return out
    best = scored[0]
    family_best: dict[str, dict[str, Any]] = {}
    for s in scored:
        family_best.setdefault(s["effective_family"], s)
    d0 = best["distance"]
    weights = {f: math.exp(-(s["distance"] - d0) / TEMPERATURE) for f, s in family_best.items()}
    total = sum(weights.values())
    families = {f: {"distance": s["distance"], "probability": weights[f] / total, "best": s["hypothesis"].label}
                for f, s in family_best.items()}
    close = [f for f, s in family_best.items()
             if f != best["effective_family"] and s["distance"] - d0 < MARGIN]
    runner = next((s for s in scored if s["effective_family"] != best["effective_family"]), None)
    out.update(
        ranking=[_entry(s, rank_index) for rank_index, s in enumerate(scored)],
        families=families,
        best=_entry(best, 0),
        family=best["effective_family"],
        confidence=families[best["effective_family"]]["probability"],
        distinguishable=not close,
        indistinguishable_from=close,
        runner_up=_entry(runner, scored.index(runner)) if runner else None,
        deciding_features=deciding_features(best, runner) if runner else [],
        severity=severity(best, scored, grid),
    )
    return out


def _spread(distances: Sequence[float]) -> float:
    """Sample standard deviation of the members' D (0 for one member or an infinite D)."""
    return statistics.stdev(distances) if len(distances) > 1 and all(map(math.isfinite, distances)) else 0.0


def _entry(s: Mapping[str, Any], index: int) -> dict[str, Any]:
    h: Hypothesis = s["hypothesis"]
    return dict(rank=index + 1, family=h.family, effective_family=s["effective_family"], params=h.param_dict,
                label=h.label, distance=s["distance"], distance_sd=s["distance_sd"], members=len(s["members"]),
                group_loss=s["group_loss"], rub_rotor=_rub_rotor(s["members"]), **s["extra"])


def deciding_features(best: Mapping[str, Any], runner: Mapping[str, Any], top: int = 8) -> list[dict[str, Any]]:
    """The features whose weighted losses separate the best hypothesis from the best of another
    family most, largest first: ``contribution`` is their share of ``D_runner - D_best``; each a
    mean over the hypothesis' members, as ``D`` is (``best``, ``runner_up``: mean simulated values)."""
    def weighted(s: Mapping[str, Any]) -> dict[str, tuple[float, float, float, Term]]:
        per_member = []
        for terms in s["terms"]:
            counts = Counter(t.group for t in terms)
            weight = sum(GROUPS[g][0] for g in counts)
            per_member.append({t.key: (GROUPS[t.group][0] * t.rho / counts[t.group] / weight, t) for t in terms})
        n = len(per_member)
        return {key: (sum(m[key][0] for m in per_member) / n, sum(m[key][1].simulated for m in per_member) / n,
                      sum(m[key][1].z for m in per_member) / n, per_member[0][key][1])
                for key in set.intersection(*(set(m) for m in per_member))}

    wb, wr = weighted(best), weighted(runner)
    rows = []
    for key in wb.keys() & wr.keys():
        (cb, simulated_b, zb, tb), (cr, simulated_r, zr, _) = wb[key], wr[key]
        rows.append({"key": key, "group": tb.group, "contribution": cr - cb, "measured": tb.measured,
                     "best": simulated_b, "runner_up": simulated_r, "z_best": zb, "z_runner_up": zr})
    rows.sort(key=lambda r: -r["contribution"])
    return [r for r in rows[:top] if r["contribution"] > 0.0]


def severity(best: Mapping[str, Any], scored: Sequence[Mapping[str, Any]], grid: Mapping[str, Any]) -> dict[str, Any]:
    """Per severity parameter of the best hypothesis: its value, its grid neighbours, the values
    within MARGIN and their ``range`` (module docstring; the grid's ends where there is none)."""
    h: Hypothesis = best["hypothesis"]
    out: dict[str, Any] = {"family": best["effective_family"], "params": {}}
    if best["effective_family"] != h.family:
        out["note"] = f"the best hypothesis, {h.label}, never touched its casing: no rub severity to report"
        return out
    same = [s for s in scored if s["hypothesis"].family == h.family]
    for name, value in h.params:
        axis = list(grid[h.family][name])
        i = axis.index(value)
        within = sorted({s["hypothesis"].param_dict[name] for s in same
                         if s["distance"] - best["distance"] < MARGIN}) or axis     # none: D infinite
        out["params"][name] = {
            "value": value,
            "lower_neighbour": axis[i - 1] if i > 0 else None,
            "upper_neighbour": axis[i + 1] if i + 1 < len(axis) else None,
            "grid": axis,
            "within_margin": within,
            "range": [axis[max(axis.index(within[0]) - 1, 0)], axis[min(axis.index(within[-1]) + 1, len(axis) - 1)]],
            "identified": len(within) < len(axis) or len(axis) == 1,
        }
    return out
