"""The one scenario format: a nested, JSON-able pydantic model in SI units.

Every parameter of the model is named, documented (with its unit) and bounded here once.
The API, the CLI, the worker and the presets all speak this format.  Values the paper
(Yang, Ouyang et al., Table 1) does not give are marked ``assumed`` in their description,
following ``docs/model.md`` section 16.4.

Overrides use dotted paths (``operating.omega_H=240``) on the JSON form; see
:func:`apply_overrides`.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError

from .kinematics import SAMPLE_RATE_LINE_FACTOR, minimum_sample_rate


class _Strict(BaseModel):
    """Unknown keys are refused, NaN and Infinity too."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True)


def _f(default: float, unit: str, doc: str, **bounds: float) -> Any:
    return Field(default, description=f"{doc} [{unit}]", json_schema_extra={"unit": unit}, **bounds)


Problem = tuple[tuple[str | int, ...], str, Any]


def _refuse(model: str, problems: list[Problem]) -> None:
    """Raise the cross-field ``problems`` (loc within the model, message, value) together.

    Each rule sits in the smallest model holding its fields: pydantic runs a model's own
    checks once its fields are valid, whatever the rest of the scenario holds, so one answer
    lists these errors beside the field errors elsewhere (a rule on the whole scenario would
    wait until every field is valid)."""
    if problems:
        raise ValidationError.from_exception_data(
            model, [InitErrorDetails(type=PydanticCustomError("bound", msg), loc=loc, input=value)
                    for loc, msg, value in problems])


# --------------------------------------------------------------------------- geometry
class Shaft(_Strict):
    length: float = _f(0.706, "m", "shaft length", gt=0.0, le=20.0)
    outer_radius: float = _f(0.0125, "m", "outer radius of the hollow section", gt=0.0, le=2.0)
    inner_radius: float = _f(0.0075, "m", "inner radius of the hollow section (0 = solid)", ge=0.0, le=2.0)
    n_elements: int = Field(20, ge=1, le=200, description="number of Rayleigh beam elements (uniform mesh) [-]")
    axial_offset: float = _f(0.0, "m", "axial position of node 0 from the LP front end", ge=-20.0, le=20.0)

    @model_validator(mode="after")
    def _hollow(self) -> "Shaft":
        if self.inner_radius >= self.outer_radius:
            _refuse("Shaft", [(("inner_radius",), f"must be < shaft.outer_radius = {self.outer_radius} m",
                               self.inner_radius)])
        return self


class Disc(_Strict):
    node: int = Field(..., ge=0, description="shaft node carrying the rigid disc [-]")
    outer_radius: float = _f(0.125, "m", "disc outer radius R_d", gt=0.0, le=5.0)
    inner_radius: float = _f(0.0125, "m", "disc inner radius r_d", ge=0.0, le=5.0)
    thickness: float = _f(0.0273, "m", "disc thickness T_d", gt=0.0, le=5.0)
    density: float = _f(7850.0, "kg/m^3", "disc density rho_d", gt=0.0, le=3.0e4)

    @model_validator(mode="after")
    def _annulus(self) -> "Disc":
        if self.inner_radius >= self.outer_radius:
            _refuse("Disc", [(("inner_radius",), f"must be < outer_radius = {self.outer_radius} m",
                              self.inner_radius)])
        return self


class Blades(_Strict):
    count: int = Field(8, ge=1, le=200, description="number of turbine blades N (Table 1) [-]")
    length: float = _f(0.03, "m", "blade length l_b (assumed; only enters the sliding-velocity sign, eq. 30)",
                       ge=0.0, le=5.0)


class TurbineDisc(Disc):
    blades: Blades = Blades()


class Rotor(_Strict):
    shaft: Shaft
    compressor_disc: Disc
    turbine_disc: TurbineDisc

    @model_validator(mode="after")
    def _discs_on_the_shaft(self) -> "Rotor":
        n_el = self.shaft.n_elements
        _refuse("Rotor", [((name, "node"), f"must be <= {n_el} (nodes 0..{n_el})", disc.node)
                          for name, disc in (("compressor_disc", self.compressor_disc), ("turbine_disc", self.turbine_disc))
                          if disc.node > n_el])
        return self


class Material(_Strict):
    youngs_modulus: float = _f(210e9, "Pa", "elastic modulus E of both shafts", gt=0.0, le=1e13)
    density: float = _f(7850.0, "kg/m^3", "density rho of both shafts", gt=0.0, le=3.0e4)


class Damping(_Strict):
    alpha: float = _f(10.0, "1/s", "mass-proportional Rayleigh damping of the shafts and discs (assumed)",
                      ge=0.0, le=1e4)
    beta: float = _f(0.0, "s", "stiffness-proportional Rayleigh damping of the shafts (shrinks the stable step)",
                     ge=0.0, le=1e-2)


# --------------------------------------------------------------------------- bearings
class BallSet(_Strict):
    """Hertz ball bearing with clearance (eqs. 16-20); the same law for all four bearings."""

    n_balls: int = Field(8, ge=1, le=64, description="number of rolling balls N_r [-]")
    contact_stiffness: float = _f(13340e6, "N/m^1.5", "Hertz contact stiffness C_b", gt=0.0, le=1e14)
    clearance: float = _f(4e-6, "m", "radial clearance r_0", ge=0.0, le=1e-2)
    outer_race_radius: float = _f(0.030, "m", "outer race radius R_b (assumed)", gt=0.0, le=2.0)
    inner_race_radius: float = _f(0.020, "m", "inner race radius r_b (assumed)", gt=0.0, le=2.0)
    linearization_deflection: float = _f(
        1e-5, "m", "radial deflection at which the balls are linearised for modal analysis, the linear "
        "initial state and the time-step estimate, when gravity does not set a static load", gt=0.0, le=1e-2)


class SupportBearing(_Strict):
    node: int = Field(..., ge=0, description="shaft node of the bearing inner ring [-]")
    casing: Literal["inner", "outer"] = Field(..., description="casing carrying this bearing's pedestal")


class InterShaftBearing(_Strict):
    LP_node: int = Field(16, ge=0, description="LP shaft node (inner ring) [-]")
    HP_node: int = Field(13, ge=0, description="HP shaft node (outer ring) [-]")


class Bearings(_Strict):
    balls: BallSet = BallSet()
    bearing1: SupportBearing = SupportBearing(node=0, casing="outer")
    bearing2: InterShaftBearing = InterShaftBearing()
    bearing3: SupportBearing = SupportBearing(node=0, casing="inner")
    bearing4: SupportBearing = SupportBearing(node=20, casing="outer")


class Ring(_Strict):
    mass: float = _f(2.0, "kg", "bearing outer ring mass m_br", gt=0.0, le=1e5)
    stiffness: float = _f(25e6, "N/m", "ring-pedestal stiffness k_br", gt=0.0, le=1e13)
    damping: float = _f(1050.0, "N s/m", "ring-pedestal damping c_br", ge=0.0, le=1e9)


class Pedestal(_Strict):
    mass: float = _f(10.0, "kg", "pedestal mass m_p", gt=0.0, le=1e6)
    stiffness: float = _f(250e6, "N/m", "pedestal-casing stiffness without looseness k_p2", gt=0.0, le=1e13)
    damping: float = _f(2100.0, "N s/m", "pedestal-casing damping without looseness c_p2", ge=0.0, le=1e9)


class Casing(_Strict):
    mass: float = _f(50.0, "kg", "lumped casing mass", gt=0.0, le=1e7)
    stiffness: float = _f(2500e6, "N/m", "support stiffness (inner: to the outer casing; outer: to ground)",
                          gt=0.0, le=1e14)
    damping: float = _f(2100.0, "N s/m", "support damping", ge=0.0, le=1e10)


class Casings(_Strict):
    inner: Casing = Casing()
    outer: Casing = Casing()


class Gravity(_Strict):
    enabled: bool = Field(False, description="apply gravity in -x; static equilibrium first, rub gaps from it")
    g: float = _f(9.81, "m/s^2", "gravitational acceleration", ge=0.0, le=100.0)


class Structure(_Strict):
    material: Material = Material()
    LP: Rotor
    HP: Rotor
    bearings: Bearings = Bearings()
    ring: Ring = Ring()
    pedestal: Pedestal = Pedestal()
    casings: Casings = Casings()
    damping: Damping = Damping()
    gravity: Gravity = Gravity()

    @model_validator(mode="after")
    def _bearings_on_the_shafts(self) -> "Structure":
        problems: list[Problem] = []
        b = self.bearings
        for name, rotor_name in (("bearing1", "LP"), ("bearing3", "HP"), ("bearing4", "LP")):
            n_el = getattr(self, rotor_name).shaft.n_elements
            node = getattr(b, name).node
            if node > n_el:
                problems.append((("bearings", name, "node"), f"must be <= {n_el} ({rotor_name} nodes 0..{n_el})", node))
        for key, rotor_name in (("LP_node", "LP"), ("HP_node", "HP")):
            n_el = getattr(self, rotor_name).shaft.n_elements
            node = getattr(b.bearing2, key)
            if node > n_el:
                problems.append((("bearings", "bearing2", key), f"must be <= {n_el} ({rotor_name} nodes 0..{n_el})", node))
        if b.bearing1.node == b.bearing4.node:
            problems.append((("bearings", "bearing4", "node"), "must differ from bearing1.node", b.bearing4.node))
        _refuse("Structure", problems)
        return self


# --------------------------------------------------------------------------- operation and faults
#: points of a speed table at most [-] (a run-up + dwell + coast-down needs a handful; the
#: bound keeps a scenario small enough to store, hash and send with every job)
MAX_PROFILE_POINTS = 1000
#: the largest angular acceleration of either rotor a profile may ask for [rad/s^2]: the speeds
#: are prescribed (the model has no torsional or drive dynamics, docs/model.md section 17), and
#: 1e4 rad/s^2 is 50x the fastest aero-engine spool (idle to take-off, ~1000 rad/s in ~5 s);
#: the step and the start come from the linearised system at fixed speeds, which a faster
#: change would leave in a fraction of one revolution
MAX_ANGULAR_ACCELERATION = 1e4
#: bound on every rotor speed of a scenario [rad/s]
MAX_SPEED = 5000.0

_ProfileSpeed = Annotated[float, Field(ge=-MAX_SPEED, le=MAX_SPEED)]
_ProfileTime = Annotated[float, Field(ge=0.0, le=600.0)]


class SpeedProfile(_Strict):
    """Rotor speeds against time (docs/model.md section 17): constant at ``operating.omega_L`` /
    ``omega_H``, a linear ramp from them to the end speeds at ``simulation.duration``, or a
    piecewise-linear table.  Only the fields of the chosen kind may be given."""

    kind: Literal["constant", "ramp", "table"] = Field(
        "constant", description="constant speeds (the default), a linear ramp over the run, or a "
        "piecewise-linear table of speeds against time [-]")
    omega_L_end: float | None = Field(None, ge=-MAX_SPEED, le=MAX_SPEED, description=(
        "ramp: LP speed at simulation.duration (below omega_L: a coast-down) [rad/s]"))
    omega_H_end: float | None = Field(None, ge=-MAX_SPEED, le=MAX_SPEED, description=(
        "ramp: HP speed at simulation.duration (negative = counter-rotation) [rad/s]"))
    t: list[_ProfileTime] | None = Field(None, min_length=2, max_length=MAX_PROFILE_POINTS, description=(
        "table: times, from 0, strictly increasing, the last at or after simulation.duration [s]"))
    omega_L: list[_ProfileSpeed] | None = Field(None, min_length=2, max_length=MAX_PROFILE_POINTS, description=(
        "table: LP speed at each time; linear in between; the first = operating.omega_L [rad/s]"))
    omega_H: list[_ProfileSpeed] | None = Field(None, min_length=2, max_length=MAX_PROFILE_POINTS, description=(
        "table: HP speed at each time; linear in between; the first = operating.omega_H [rad/s]"))

    @model_validator(mode="after")
    def _fields_of_the_kind(self) -> "SpeedProfile":
        own = {"constant": (), "ramp": ("omega_L_end", "omega_H_end"), "table": ("t", "omega_L", "omega_H")}
        problems: list[Problem] = []
        for kind, names in own.items():
            for name in names:
                value = getattr(self, name)
                if kind == self.kind and value is None:
                    problems.append(((name,), f"required for profile kind '{self.kind}'", value))
                elif kind != self.kind and value is not None:
                    problems.append(((name,), f"belongs to profile kind '{kind}', not '{self.kind}'", value))
        if self.kind == "table" and not problems:
            t = self.t
            if t[0] != 0.0:
                problems.append((("t", 0), "must be 0 (the table starts with the run)", t[0]))
            for i in range(1, len(t)):
                if t[i] <= t[i - 1]:
                    problems.append((("t", i), f"must be > t[{i - 1}] = {t[i - 1]} s (strictly increasing)", t[i]))
                    break
            for name in ("omega_L", "omega_H"):
                if len(getattr(self, name)) != len(t):
                    problems.append(((name,), f"has {len(getattr(self, name))} values; t has {len(t)}",
                                     getattr(self, name)))
        _refuse("SpeedProfile", problems)
        return self


class Operating(_Strict):
    omega_L: float = _f(200.0, "rad/s", "LP rotor speed (the start speed of a profile)", ge=-MAX_SPEED, le=MAX_SPEED)
    omega_H: float = _f(240.0, "rad/s", "HP rotor speed (negative = counter-rotation; the start speed of a profile)",
                        ge=-MAX_SPEED, le=MAX_SPEED)
    eta: float | None = Field(None, ge=-10.0, le=10.0, description=(
        "speed ratio omega_H/omega_L; when given, omega_H = eta*omega_L; constant profiles only [-]"))
    profile: SpeedProfile = SpeedProfile()

    @model_validator(mode="after")
    def _apply_eta(self) -> "Operating":
        problems: list[Problem] = []
        if self.eta is not None:
            if self.profile.kind != "constant":
                # a ratio held along a ramp would silently overrule omega_H_end or the HP table
                problems.append((("eta",), f"only with profile kind 'constant' (is '{self.profile.kind}'): give "
                                           "omega_H and the profile's HP speeds instead", self.eta))
            else:
                self.omega_H = self.eta * self.omega_L
        if self.profile.kind == "table":
            for rotor in ("omega_L", "omega_H"):
                first = getattr(self.profile, rotor)[0]
                if first != getattr(self, rotor):
                    problems.append((("profile", rotor, 0), f"must equal operating.{rotor} = "
                                     f"{getattr(self, rotor)} rad/s (the speed at t = 0)", first))
        _refuse("Operating", problems)
        return self

    def profile_speeds(self, duration: float) -> tuple[list[float], list[float], list[float]]:
        """Knot times [s] and the LP and HP speeds there [rad/s]; linear in between and constant
        after the last knot (:mod:`sim_core.speed_profile`)."""
        p = self.profile
        if p.kind == "ramp":
            return [0.0, duration], [self.omega_L, p.omega_L_end], [self.omega_H, p.omega_H_end]
        if p.kind == "table":
            return list(p.t), list(p.omega_L), list(p.omega_H)
        return [0.0], [self.omega_L], [self.omega_H]


class Imbalance(_Strict):
    e_L: float = _f(1e-5, "m", "mass eccentricity of the LP turbine disc", ge=0.0, le=1e-2)
    e_H: float = _f(1e-5, "m", "mass eccentricity of the HP turbine disc", ge=0.0, le=1e-2)
    phase_L: float = _f(0.0, "rad", "angle of the LP imbalance at t = 0, from x towards y", ge=-7.0, le=7.0)
    phase_H: float = _f(0.0, "rad", "angle of the HP imbalance at t = 0, from x towards y", ge=-7.0, le=7.0)


class Looseness(_Strict):
    enabled: bool = Field(False, description="tri-linear vertical looseness of one pedestal (eqs. 21-22)")
    pedestal: Literal["bearing1", "bearing3", "bearing4"] = Field("bearing3", description="loose pedestal")
    k_p1: float = _f(0.0, "N/m", "pedestal stiffness inside the looseness gap (0 = most serious)", ge=0.0, le=1e13)
    c_p1: float = _f(0.0, "N s/m", "pedestal damping inside the looseness gap (assumed 0)", ge=0.0, le=1e9)
    delta_1: float = _f(5e-5, "m", "looseness gap delta_1 (assumed)", ge=0.0, le=1e-2)


class Rub(_Strict):
    enabled: bool = Field(False, description="blade-casing rub of both turbine discs (eqs. 24-32)")
    gap_L: float = _f(2e-5, "m", "initial gap LP turbine blades - outer casing delta_L0", ge=0.0, le=1e-2)
    gap_H: float = _f(2e-5, "m", "initial gap HP turbine blades - inner casing delta_H0", ge=0.0, le=1e-2)
    k_L: float = _f(2500e6, "N/m^1.5", "impact stiffness LP blades - outer casing (soft coating)", gt=0.0, le=1e15)
    k_H: float = _f(50000e6, "N/m^1.5", "impact stiffness HP blades - inner casing (hard coating)", gt=0.0, le=1e15)
    mu_L: float = _f(0.1, "-", "Coulomb friction coefficient LP blades - outer casing", ge=0.0, le=2.0)
    mu_H: float = _f(0.1, "-", "Coulomb friction coefficient HP blades - inner casing (assumed)", ge=0.0, le=2.0)
    restitution: float = _f(0.9, "-", "coefficient of restitution c_e (assumed)", gt=0.0, le=1.0)
    # 1e-3 m/s (assumed): below it the LN hysteresis of a grazing contact, a damper
    # k delta^1.5 0.75 (1 - c_e^2) / v0, is stiffer than the explicit step resolves (at 1e-4 the
    # mean HP rub force moved 8.3 -> 12.4 N under step halving); typical radial approach
    # velocities are omega x orbit ~ 200 rad/s x 20 um = 4 mm/s, so only true grazes are floored
    grazing_velocity: float = _f(
        1e-3, "m/s", "floor on the recorded approach velocity, guarding grazing contacts (eqs. 27-28)",
        gt=0.0, le=10.0)


class Faults(_Strict):
    looseness: Looseness = Looseness()
    rub: Rub = Rub()


class Reduction(_Strict):
    enabled: bool = Field(True, description="Craig-Bampton reduction of the shafts for time integration")
    cutoff_hz: float = _f(3000.0, "Hz", "highest fixed-interface shaft mode kept", gt=10.0, le=1e6)


class Ensemble(_Strict):
    size: int = Field(1, ge=1, le=64, description=(
        "members integrated together from perturbed initial states; every fingerprint value then "
        "carries mean, standard deviation, min and max over the members [-]"))
    spread: float = _f(1e-9, "m", "standard deviation of the initial-displacement perturbation of members "
                       "2..size on every boundary coordinate (member 1 is unperturbed)", ge=0.0, le=1e-4)


#: stored samples a run must keep: every signature needs 8 (a spectrum, an orbit)
MIN_KEPT_SAMPLES = 8


class Simulation(_Strict):
    duration: float = _f(1.3, "s", "simulated time (the default keeps 0.7 s after the default discard)",
                         gt=0.0, le=600.0)
    discard: float = _f(0.6, "s", "initial time not stored: the start transient, whose step-dependent remnant a "
                        "shorter discard keeps in the statistics.  The default is the time the slowest linearised "
                        "mode needs to decay to 10 % over the paper's operating points (0.52-0.60 s; info.transient "
                        "gives its 1 % time, twice that; docs/model.md section 13, discarded start)",
                        ge=0.0, le=600.0)
    sample_rate: float = _f(10000.0, "Hz", "rate of the stored channels; at least 2.5 x the highest labelled line "
                            "(2X of a shaft, X_L+X_H, the bearings' ball-pass lines)", gt=10.0, le=1e6)
    method: Literal["rk4", "generalized_alpha"] = Field("rk4", description=(
        "time integration: classical fourth-order Runge-Kutta (the paper's; four force evaluations per step) or the "
        "explicit generalized-alpha method (second order, one force evaluation per step, damping the unresolved "
        "contact mode as RK4 does; less CPU per simulated second at its own stable step, and every preset passes "
        "the same step check; measured costs: docs/model.md section 13)"))
    step_safety: float = _f(0.8, "-", "time step as a share of the method's stability limit: 2.83/omega_max for "
                            "rk4, 1.76/omega_max for generalized_alpha", gt=0.0, le=1.0)
    step: float | None = Field(None, gt=0.0, le=1e-2,
                               description="fixed time step; overrides the automatic step [s]")
    initial_state: Literal["gap_limited", "linear_steady", "rest"] = Field(
        "gap_limited", description=(
            "start from the linear steady-state response scaled so that no turbine disc starts beyond 0.9 of "
            "its rub gap (the default: no impact energy the operating point would not have), the unscaled "
            "linear steady state, or rest"))
    initial_offset: float = _f(0.0, "m", "extra initial x-displacement of the LP turbine disc (for ensembles)",
                               ge=-1e-3, le=1e-3)
    reduction: Reduction = Reduction()
    ensemble: Ensemble = Ensemble()
    check_step: bool = Field(False, description=(
        "also run the twin at half the step and report the differences of the fingerprint values; "
        "a difference beyond 1 % adds the warning step_not_converged"))

    @model_validator(mode="after")
    def _discard_within_duration(self) -> "Simulation":
        if self.discard >= self.duration:
            _refuse("Simulation", [(("discard",), f"must be < simulation.duration = {self.duration} s", self.discard)])
        kept = int(round(self.duration * self.sample_rate)) - int(round(self.discard * self.sample_rate))
        if kept < MIN_KEPT_SAMPLES:
            _refuse("Simulation", [(("duration",), f"keeps {kept} samples after simulation.discard at "
                                                   f"simulation.sample_rate = {self.sample_rate:g} Hz; the signatures "
                                                   f"need at least {MIN_KEPT_SAMPLES}", self.duration)])
        return self


class Scenario(_Strict):
    name: str = Field("custom", max_length=200, description="free label")
    structure: Structure
    operating: Operating = Operating()
    imbalance: Imbalance = Imbalance()
    faults: Faults = Faults()
    simulation: Simulation = Simulation()

    @model_validator(mode="after")
    def _profile_fits_the_run(self) -> "Scenario":
        """A table covers the run; no rotor reverses (its keyphasor counts turns one way); the
        angular acceleration stays within MAX_ANGULAR_ACCELERATION."""
        op, duration = self.operating, self.simulation.duration
        if op.profile.kind == "constant":
            return self
        problems: list[Problem] = []
        t, w_L, w_H = op.profile_speeds(duration)
        where = {"ramp": lambda rotor, i: ("operating", "profile", f"{rotor}_end"),
                 "table": lambda rotor, i: ("operating", "profile", rotor, i)}[op.profile.kind]
        if t[-1] < duration:
            problems.append((("operating", "profile", "t", len(t) - 1),
                             f"must be >= simulation.duration = {duration} s (the table covers the run)", t[-1]))
        for rotor, w in (("omega_L", w_L), ("omega_H", w_H)):
            if min(w) < 0.0 < max(w):
                sense = next(v for v in w if v != 0.0)
                i = next(i for i in range(len(w)) if w[i] * sense < 0.0)
                problems.append((where(rotor, i), f"changes the sense of rotation of {rotor} (speeds from "
                                 f"{min(w)} to {max(w)} rad/s): a rotor turns one way in a run", w[i]))
                continue
            for i in range(len(t) - 1):
                if t[i] >= duration:
                    break
                rate = (w[i + 1] - w[i]) / (t[i + 1] - t[i])
                if abs(rate) > MAX_ANGULAR_ACCELERATION:
                    problems.append((where(rotor, i + 1), f"asks for an angular acceleration of {rate:.4g} rad/s^2 "
                                     f"(over {t[i]}-{t[i + 1]} s); must be within +-{MAX_ANGULAR_ACCELERATION:g} "
                                     "rad/s^2 (prescribed speeds, no drive dynamics: docs/model.md section 17)", w[i + 1]))
                    break
        _refuse("Scenario", problems)
        return self

    @model_validator(mode="after")
    def _sampling_resolves_the_lines(self) -> "Scenario":
        """A sample rate below SAMPLE_RATE_LINE_FACTOR x the highest labelled line would fold
        it onto a lower one and name it wrongly (60 Hz shows the 38.2 Hz 1X_H at 21.7 Hz).
        With a speed profile the highest line of the run counts: the lines are linear in the
        speeds, so their largest magnitude is at a knot or at the end of the run."""
        balls = self.structure.bearings.balls
        t, w_L, w_H = self.operating.profile_speeds(self.simulation.duration)
        duration = self.simulation.duration
        points = [(a, b) for ti, a, b in zip(t, w_L, w_H) if ti <= duration]
        points.append((_interpolate(duration, t, w_L), _interpolate(duration, t, w_H)))
        minimum = max(minimum_sample_rate(a, b, balls.n_balls, balls.outer_race_radius, balls.inner_race_radius)
                      for a, b in points)
        rate = self.simulation.sample_rate
        if rate < minimum:
            _refuse("Scenario", [(("simulation", "sample_rate"),
                                  f"{rate:g} Hz is below the minimum {math.ceil(minimum):g} Hz for this scenario: "
                                  f"{SAMPLE_RATE_LINE_FACTOR:g} x its highest labelled line (2X of a shaft, "
                                  "X_L+X_H or a ball-pass line), which a lower rate would alias", rate)])
        return self

    # ------------------------------------------------------------------ helpers
    def canonical_json(self) -> str:
        """Sorted, compact JSON: equal scenarios give equal strings."""
        return json.dumps(self.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))

    def content_hash(self, code_version: str) -> str:
        """Hash of the scenario and the code version: the cache key of a result."""
        return hashlib.sha256((code_version + "\n" + self.canonical_json()).encode()).hexdigest()


def _interpolate(x: float, xs: list[float], ys: list[float]) -> float:
    """Piecewise-linear ``ys(x)``, constant beyond the last point."""
    for i in range(len(xs) - 1):
        if x <= xs[i + 1]:
            return ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])
    return ys[-1]


class ScenarioError(ValueError):
    """A scenario or override that cannot be accepted; ``errors`` lists (path, message)."""

    def __init__(self, errors: list[tuple[str, str]]):
        self.errors = errors
        super().__init__("; ".join(f"{p}: {m}" for p, m in errors))


def error_list(exc: ValidationError) -> list[tuple[str, str]]:
    """pydantic errors as (dotted path, message) pairs."""
    return [(".".join(str(p) for p in e["loc"]) or "<root>", e["msg"]) for e in exc.errors()]


def parse_scenario(data: dict[str, Any], overrides: dict[str, Any] | None = None) -> Scenario:
    """The one scenario builder (API, CLI, worker, presets): ``data`` with the dotted-path
    ``overrides`` set, validated with JSON's types as the schema states them (strict: "250"
    is not a number, 0 is not false; an integer is a number).  The CLI turns ``--set`` text
    into typed values first (:func:`parse_set_options`)."""
    if overrides:
        data = apply_overrides(data, overrides)
    try:
        return Scenario.model_validate(data, strict=True)
    except ValidationError as exc:
        raise ScenarioError(error_list(exc)) from None


def parameter_unit(path: str) -> str:
    """The unit of the scenario value at a dotted path (``"-"`` for a flag, a choice or a
    label); ScenarioError if the path names no value."""
    model: type[BaseModel] = Scenario
    parts = path.split(".")
    for i, part in enumerate(parts):
        info = model.model_fields.get(part)
        if info is None:
            raise ScenarioError([(path, f"unknown key '{part}' at '{'.'.join(parts[:i]) or '<root>'}'")])
        if i < len(parts) - 1:
            if not (isinstance(info.annotation, type) and issubclass(info.annotation, BaseModel)):
                raise ScenarioError([(path, f"'{'.'.join(parts[:i + 1])}' is a value, not an object")])
            model = info.annotation
    extra = info.json_schema_extra
    if isinstance(extra, dict) and "unit" in extra:
        return str(extra["unit"])
    # an optional number documents its unit at the end of its description only
    found = re.search(r"\[([^\[\]]+)\]$", info.description or "")
    return found.group(1) if found else "-"


def parse_value(text: str) -> Any:
    """CLI override value: JSON if it parses (numbers, true/false, null), else the string."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        return text
    if isinstance(value, float) and not math.isfinite(value):
        return text
    return value


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """Return a copy of the scenario dict with dotted-path overrides set.

    Only existing keys can be set (``operating.eta``, which defaults to null, exists).  The
    input is not changed: the objects along each overridden path are copied, the rest is
    shared with it (a sweep makes one such copy per point; a deep copy of the whole scenario
    each time cost more than validating it).
    """
    out = dict(data)
    errors = []
    for path, value in overrides.items():
        parts = path.split(".")
        node: Any = out
        for i, part in enumerate(parts):
            if not isinstance(node, dict) or part not in node:
                known = ", ".join(sorted(node)) if isinstance(node, dict) else "none (not an object)"
                errors.append((path, f"unknown key '{part}' at '{'.'.join(parts[:i]) or '<root>'}' "
                                     f"(known: {known})"))
                break
            if i == len(parts) - 1:
                node[part] = value
            else:
                node[part] = child = dict(node[part]) if isinstance(node[part], dict) else node[part]
                node = child
    if errors:
        raise ScenarioError(errors)
    return out


def parse_set_options(items: list[str]) -> dict[str, Any]:
    """``path=value`` strings from the CLI's ``--set`` into an overrides dict."""
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ScenarioError([(item, "expected path=value, e.g. operating.omega_H=240")])
        path, text = item.split("=", 1)
        out[path.strip()] = parse_value(text.strip())
    return out
