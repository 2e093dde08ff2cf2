"""Assembly of the rotor-bearing-casing model (paper Section 2.1-2.5, eqs. 13, 15, 23, 33).

:class:`ModelBuilder` is general: shafts of Rayleigh beam elements with rigid discs,
point masses (bearing rings, pedestals, casings), linear links between stations or to the
ground, and nonlinear elements described as data (ball bearings, loose pedestals, blade
rub, imbalance) that the integrator evaluates.  :func:`build_model` builds the paper's
dual-rotor-bearing-double-casing system (eq. 33) from a :class:`~sim_core.scenario.Scenario`.

Equation of motion, in the global DOFs ``q``::

    M q'' + (C + omega_L G_L + omega_H G_H) q' + K q = f_linear_ext + f_nonlinear(q, q', t)

Every station has an ``x`` (vertical) and ``y`` (lateral) DOF; shaft nodes also carry
the slopes ``phi = dx/dz`` and ``psi = dy/dz``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .elements import rayleigh_beam, rigid_disc
from .kinematics import cage_speed
from .scenario import Scenario

ROTORS = ("LP", "HP")


@dataclass(frozen=True)
class Station:
    """A named point with x and y DOFs (and slopes for shaft nodes)."""

    name: str
    x: int
    y: int
    component: str             # 'LP', 'HP' (shaft nodes and discs), 'support', 'casing'
    z: float = 0.0             # axial position [m]
    phi: int = -1              # slope DOFs, -1 for point masses
    psi: int = -1


@dataclass(frozen=True)
class BallBearing:
    """Hertz ball bearing with clearance between two stations (eqs. 16-20).

    The relative displacement is ``inner - outer``; the outer station gets ``+F``, the
    inner ``-F``.  ``outer`` may be a bearing ring (support bearing) or the HP shaft
    (inter-shaft bearing).  Speeds are signed, in the common spin sense.
    """

    name: str
    inner: Station
    outer: Station
    inner_rotor: str           # rotor whose speed turns the inner race
    outer_rotor: str | None    # rotor turning the outer race, None for a fixed ring
    n_balls: int
    contact_stiffness: float
    clearance: float
    outer_race_radius: float
    inner_race_radius: float

    def cage_speed(self, speeds: dict[str, float]) -> float:
        """Signed cage speed [rad/s], eq. 16 (:func:`sim_core.kinematics.cage_speed`)."""
        return cage_speed(speeds[self.inner_rotor], speeds[self.outer_rotor] if self.outer_rotor else 0.0,
                          self.outer_race_radius, self.inner_race_radius)


@dataclass(frozen=True)
class LoosePedestal:
    """Tri-linear vertical pedestal-casing link (eqs. 21-22 read as docs/model.md section 5 says)."""

    pedestal: Station
    casing: Station
    k_p1: float
    c_p1: float
    k_p2: float
    c_p2: float
    delta_1: float


@dataclass(frozen=True)
class BladeRub:
    """Blade-casing rub of one bladed disc against a casing (eqs. 24-32)."""

    name: str
    disc: Station
    casing: Station
    rotor: str
    n_blades: int
    tip_radius: float          # R_d + l_b [m] (eq. 30)
    gap: float
    stiffness: float
    friction: float
    restitution: float
    grazing_velocity: float


@dataclass(frozen=True)
class Imbalance:
    disc: Station
    rotor: str
    mass_eccentricity: float   # m e [kg m]
    phase: float               # [rad]


@dataclass
class LinearStructure:
    """Assembled linear matrices and the DOF map."""

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    G: dict[str, np.ndarray]   # gyroscopic matrix per unit speed of each rotor
    stations: dict[str, Station]
    dof_component: np.ndarray  # component label of each DOF

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    def damping_matrix(self, speeds: dict[str, float]) -> np.ndarray:
        """C + sum over rotors of omega G (the velocity matrix of eq. 33)."""
        D = self.C.copy()
        for rotor, G in self.G.items():
            D += speeds.get(rotor, 0.0) * G
        return D


@dataclass
class RotorModel:
    """Linear structure plus the nonlinear elements and loads that act on it."""

    structure: LinearStructure
    bearings: list[BallBearing] = field(default_factory=list)
    looseness: list[LoosePedestal] = field(default_factory=list)
    rubs: list[BladeRub] = field(default_factory=list)
    imbalances: list[Imbalance] = field(default_factory=list)
    gravity_force: np.ndarray | None = None   # constant external load [N]
    speeds: dict[str, float] = field(default_factory=dict)
    linearization_deflection: float = 1e-5    # [m] see BallSet.linearization_deflection


class ModelBuilder:
    """Collects elements, then :meth:`build` assembles dense matrices."""

    def __init__(self) -> None:
        self._n = 0
        self._stations: dict[str, Station] = {}
        self._mass_terms: list[tuple[list[int], np.ndarray, str]] = []
        self._stiff_terms: list[tuple[list[int], np.ndarray, str]] = []
        self._damp_terms: list[tuple[list[int], np.ndarray]] = []
        self._gyro_terms: list[tuple[list[int], np.ndarray, str]] = []
        self._component: list[str] = []
        self._rayleigh: dict[str, tuple[float, float]] = {}

    def _new_dofs(self, count: int, component: str) -> list[int]:
        dofs = list(range(self._n, self._n + count))
        self._n += count
        self._component += [component] * count
        return dofs

    def _add_station(self, station: Station) -> Station:
        if station.name in self._stations:
            raise ValueError(f"duplicate station name {station.name!r}")
        self._stations[station.name] = station
        return station

    def add_shaft(self, rotor: str, node_z: np.ndarray, outer_radius: float, inner_radius: float,
                  youngs_modulus: float, density: float) -> list[Station]:
        """A shaft of Rayleigh beam elements between consecutive ``node_z``; stations
        ``{rotor}_node{i}``."""
        nodes = []
        for i, z in enumerate(node_z):
            x, y, phi, psi = self._new_dofs(4, rotor)
            nodes.append(self._add_station(Station(f"{rotor}_node{i}", x, y, rotor, float(z), phi, psi)))
        for a, b in zip(nodes[:-1], nodes[1:]):
            beam = rayleigh_beam(b.z - a.z, outer_radius, inner_radius, youngs_modulus, density)
            xplane = [a.x, a.phi, b.x, b.phi]
            yplane = [a.y, a.psi, b.y, b.psi]
            for plane in (xplane, yplane):
                self._mass_terms.append((plane, beam.mass, rotor))
                self._stiff_terms.append((plane, beam.stiffness, rotor))
            # eq. 13: +G in the x-plane rows (y-plane velocities), -G in the y-plane rows
            self._gyro_terms.append((xplane + yplane, np.block([
                [np.zeros((4, 4)), beam.gyro], [-beam.gyro, np.zeros((4, 4))]]), rotor))
        return nodes

    def add_disc(self, name: str, node: Station, outer_radius: float, inner_radius: float,
                 thickness: float, density: float) -> Station:
        """A rigid disc (eqs. 11-12) at a shaft node; the station ``name`` aliases the node."""
        inertia = rigid_disc(outer_radius, inner_radius, thickness, density)
        dofs = [node.x, node.y, node.phi, node.psi]
        self._mass_terms.append((dofs, np.diag([inertia.mass, inertia.mass,
                                                inertia.diametral, inertia.diametral]), node.component))
        gyro = np.zeros((4, 4))
        gyro[2, 3] = inertia.polar
        gyro[3, 2] = -inertia.polar
        self._gyro_terms.append((dofs, gyro, node.component))
        return self._add_station(Station(name, node.x, node.y, node.component, node.z, node.phi, node.psi))

    def add_mass(self, name: str, mass: float, component: str) -> Station:
        x, y = self._new_dofs(2, component)
        self._mass_terms.append(([x, y], np.diag([mass, mass]), component))
        return self._add_station(Station(name, x, y, component))

    def add_link(self, a: Station, b: Station | None, stiffness: float, damping: float,
                 directions: str = "xy") -> None:
        """Linear spring and damper between two stations (or to the ground when ``b`` is None)."""
        for d in directions:
            ia = getattr(a, d)
            if b is None:
                dofs, pattern = [ia], np.array([[1.0]])
            else:
                dofs, pattern = [ia, getattr(b, d)], np.array([[1.0, -1.0], [-1.0, 1.0]])
            self._stiff_terms.append((dofs, stiffness * pattern, "link"))
            self._damp_terms.append((dofs, damping * pattern))

    def set_rayleigh_damping(self, rotor: str, alpha: float, beta: float) -> None:
        """alpha M + beta K on a rotor's own (shaft and disc) matrices."""
        self._rayleigh[rotor] = (alpha, beta)

    def station(self, name: str) -> Station:
        return self._stations[name]

    def build(self) -> LinearStructure:
        n = self._n
        M, K, C = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
        G = {rotor: np.zeros((n, n)) for rotor in sorted({c for _, _, c in self._gyro_terms})}
        for dofs, mat, owner in self._mass_terms:
            M[np.ix_(dofs, dofs)] += mat
            if owner in self._rayleigh:
                C[np.ix_(dofs, dofs)] += self._rayleigh[owner][0] * mat
        for dofs, mat, owner in self._stiff_terms:
            K[np.ix_(dofs, dofs)] += mat
            if owner in self._rayleigh:
                C[np.ix_(dofs, dofs)] += self._rayleigh[owner][1] * mat
        for dofs, mat in self._damp_terms:
            C[np.ix_(dofs, dofs)] += mat
        for dofs, mat, owner in self._gyro_terms:
            G[owner][np.ix_(dofs, dofs)] += mat
        return LinearStructure(M=M, K=K, C=C, G=G, stations=dict(self._stations),
                               dof_component=np.array(self._component))


# ----------------------------------------------------------------------------- paper model
#: stations of the paper's system that the API and the result name
DISC_STATIONS = ("LP_compressor_disc", "LP_turbine_disc", "HP_compressor_disc", "HP_turbine_disc")
SUPPORT_BEARINGS = ("bearing1", "bearing3", "bearing4")


def build_model(scenario: Scenario) -> RotorModel:
    """The dual-rotor-bearing-double-casing system of eq. 33 from a scenario."""
    st = scenario.structure
    mat = st.material
    b = ModelBuilder()
    shaft_nodes: dict[str, list[Station]] = {}
    for rotor in ROTORS:
        spec = getattr(st, rotor)
        sh = spec.shaft
        z = sh.axial_offset + np.linspace(0.0, sh.length, sh.n_elements + 1)
        shaft_nodes[rotor] = b.add_shaft(rotor, z, sh.outer_radius, sh.inner_radius,
                                         mat.youngs_modulus, mat.density)
        for disc_name in ("compressor_disc", "turbine_disc"):
            d = getattr(spec, disc_name)
            b.add_disc(f"{rotor}_{disc_name}", shaft_nodes[rotor][d.node], d.outer_radius,
                       d.inner_radius, d.thickness, d.density)
        b.set_rayleigh_damping(rotor, st.damping.alpha, st.damping.beta)

    inner_casing = b.add_mass("inner_casing", st.casings.inner.mass, "casing")
    outer_casing = b.add_mass("outer_casing", st.casings.outer.mass, "casing")
    casings = {"inner": inner_casing, "outer": outer_casing}
    b.add_link(inner_casing, outer_casing, st.casings.inner.stiffness, st.casings.inner.damping)  # eq. 23
    b.add_link(outer_casing, None, st.casings.outer.stiffness, st.casings.outer.damping)

    loose = scenario.faults.looseness
    balls = st.bearings.balls
    model = RotorModel(structure=None)  # type: ignore[arg-type]
    shaft_of = {"bearing1": "LP", "bearing3": "HP", "bearing4": "LP"}
    for name in SUPPORT_BEARINGS:
        spec = getattr(st.bearings, name)
        rotor = shaft_of[name]
        ring = b.add_mass(f"{name}_ring", st.ring.mass, "support")
        pedestal = b.add_mass(f"{name}_pedestal", st.pedestal.mass, "support")
        casing = casings[spec.casing]
        b.add_link(ring, pedestal, st.ring.stiffness, st.ring.damping)            # eq. 15
        if loose.enabled and loose.pedestal == name:
            b.add_link(pedestal, casing, st.pedestal.stiffness, st.pedestal.damping, directions="y")
            model.looseness.append(LoosePedestal(pedestal, casing, loose.k_p1, loose.c_p1,
                                                 st.pedestal.stiffness, st.pedestal.damping, loose.delta_1))
        else:
            b.add_link(pedestal, casing, st.pedestal.stiffness, st.pedestal.damping)
        model.bearings.append(BallBearing(
            name, shaft_nodes[rotor][spec.node], ring, rotor, None, balls.n_balls,
            balls.contact_stiffness, balls.clearance, balls.outer_race_radius, balls.inner_race_radius))
    inter = st.bearings.bearing2
    model.bearings.insert(1, BallBearing(
        "bearing2", shaft_nodes["LP"][inter.LP_node], shaft_nodes["HP"][inter.HP_node], "LP", "HP",
        balls.n_balls, balls.contact_stiffness, balls.clearance, balls.outer_race_radius,
        balls.inner_race_radius))

    model.structure = b.build()
    stations = model.structure.stations
    rub = scenario.faults.rub
    imb = scenario.imbalance
    for rotor, casing, gap, k, mu, e, phase in (
            ("LP", outer_casing, rub.gap_L, rub.k_L, rub.mu_L, imb.e_L, imb.phase_L),
            ("HP", inner_casing, rub.gap_H, rub.k_H, rub.mu_H, imb.e_H, imb.phase_H)):
        disc_spec = getattr(st, rotor).turbine_disc
        disc = stations[f"{rotor}_turbine_disc"]
        disc_mass = rigid_disc(disc_spec.outer_radius, disc_spec.inner_radius, disc_spec.thickness,
                               disc_spec.density).mass
        model.imbalances.append(Imbalance(disc, rotor, disc_mass * e, phase))
        if rub.enabled:
            model.rubs.append(BladeRub(
                f"rub_{rotor[0]}", disc, casing, rotor, disc_spec.blades.count,
                disc_spec.outer_radius + disc_spec.blades.length, gap, k, mu, rub.restitution,
                rub.grazing_velocity))
    if st.gravity.enabled:
        # consistent gravity load in -x: -g M e_x, e_x the rigid translation in x
        Mdiag_x = np.zeros(model.structure.n_dof)
        for s in stations.values():
            Mdiag_x[s.x] = 1.0
        model.gravity_force = -st.gravity.g * (model.structure.M @ Mdiag_x)
    model.speeds = {"LP": scenario.operating.omega_L, "HP": scenario.operating.omega_H}
    model.linearization_deflection = balls.linearization_deflection
    return model
