"""Linearisation, static equilibrium and linear analysis (modes, Campbell diagram).

Ball bearings have no stiffness at rest inside their clearance, so they are linearised:
at the static load when gravity is on, otherwise at ``bearings.balls.linearization_deflection``
(cage-angle averaged Jacobian of eqs. 17-20).  A loose pedestal is linearised on the
branch of eq. 21 where it sits (inside the gap without gravity: ``k_p1``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg as sla

from . import forces_numpy
from .model import BallBearing, RotorModel
from .reduction import Reduction, craig_bampton

_CAGE_SAMPLES = 16   # cage positions over one ball pitch for averaged bearing laws


def _cage_angles(bearing: BallBearing) -> np.ndarray:
    return 2.0 * np.pi / bearing.n_balls * (np.arange(_CAGE_SAMPLES) + 0.5) / _CAGE_SAMPLES


def mean_bearing_force(bearing: BallBearing, dx: float, dy: float) -> np.ndarray:
    """Bearing force of eq. 20 averaged over the cage angle (for statics)."""
    fx, fy = forces_numpy.ball_bearing_force(dx, dy, _cage_angles(bearing), bearing.n_balls, bearing.clearance,
                                             bearing.contact_stiffness)
    return np.mean(np.column_stack([fx, fy]), axis=0)


def bearing_stiffness(bearing: BallBearing, dx: float, dy: float) -> np.ndarray:
    """Cage-averaged 2x2 Jacobian dF/d(inner - outer) by central differences."""
    h = 1e-9
    J = np.empty((2, 2))
    for j, (ex, ey) in enumerate(((h, 0.0), (0.0, h))):
        J[:, j] = (mean_bearing_force(bearing, dx + ex, dy + ey)
                   - mean_bearing_force(bearing, dx - ex, dy - ey)) / (2 * h)
    return J


def radial_bearing_stiffness(bearing: BallBearing, deflection: float) -> float:
    """Radial stiffness [N/m] at a radial deflection, cage-averaged."""
    return float(bearing_stiffness(bearing, deflection, 0.0)[0, 0])


def _stamp(K: np.ndarray, a: tuple[int, int], b: tuple[int, int], J: np.ndarray) -> None:
    """Add a 2x2 link stiffness J between the (x, y) DOFs a and b."""
    ia, ib = list(a), list(b)
    K[np.ix_(ia, ia)] += J
    K[np.ix_(ib, ib)] += J
    K[np.ix_(ia, ib)] -= J
    K[np.ix_(ib, ia)] -= J


def _looseness_slope(link, d: float) -> tuple[float, float]:
    inside = 0.0 <= d <= link.delta_1
    return (link.k_p1, link.c_p1) if inside else (link.k_p2, link.c_p2)


def nonlinear_linearization(model: RotorModel, q_static: np.ndarray | None,
                            deflection: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping (full DOFs) of the linearised bearings and loose pedestals."""
    n = model.structure.n_dof
    K, C = np.zeros((n, n)), np.zeros((n, n))
    q = np.zeros(n) if q_static is None else q_static
    for b in model.bearings:
        dx = q[b.inner.x] - q[b.outer.x]
        dy = q[b.inner.y] - q[b.outer.y]
        if q_static is None or np.hypot(dx, dy) <= b.clearance:
            k = radial_bearing_stiffness(b, deflection)
            J = np.diag([k, k])
        else:
            J = bearing_stiffness(b, dx, dy)
        _stamp(K, (b.inner.x, b.inner.y), (b.outer.x, b.outer.y), J)
    for link in model.looseness:
        k, c = _looseness_slope(link, q[link.pedestal.x] - q[link.casing.x])
        for mat, val in ((K, k), (C, c)):
            _stamp_scalar(mat, link.pedestal.x, link.casing.x, val)
    return K, C


def _stamp_scalar(K: np.ndarray, i: int, j: int, k: float) -> None:
    K[i, i] += k
    K[j, j] += k
    K[i, j] -= k
    K[j, i] -= k


def nonlinear_static_force(model: RotorModel, q: np.ndarray) -> np.ndarray:
    """Static (velocity-free, cage-averaged) nonlinear internal forces on the DOFs."""
    f = np.zeros_like(q)
    for b in model.bearings:
        F = mean_bearing_force(b, q[b.inner.x] - q[b.outer.x], q[b.inner.y] - q[b.outer.y])
        f[[b.outer.x, b.outer.y]] += F
        f[[b.inner.x, b.inner.y]] -= F
    for link in model.looseness:
        F = forces_numpy.looseness_force(q[link.pedestal.x] - q[link.casing.x], 0.0, link.k_p1,
                                         link.c_p1, link.k_p2, link.c_p2, link.delta_1)
        f[link.pedestal.x] -= F
        f[link.casing.x] += F
    return f


#: a loose pedestal inside its dead zone stiffens the Newton tangent by this share of k_p2
DEAD_ZONE_STEERING = 1e-4


def _steer_dead_zones(model: RotorModel, q: np.ndarray, K_t: np.ndarray) -> None:
    """Keep the Newton tangent regular where a loose pedestal with k_p1 ~ 0 sits in its dead
    zone (the HP spool would pivot freely); small enough to leave the direction Newton's."""
    for link in model.looseness:
        if 0.0 <= q[link.pedestal.x] - q[link.casing.x] <= link.delta_1:
            _stamp_scalar(K_t, link.pedestal.x, link.casing.x,
                          max(0.0, DEAD_ZONE_STEERING * link.k_p2 - link.k_p1))


def static_equilibrium(model: RotorModel, rtol: float = 1e-10, max_iter: int = 200) -> np.ndarray:
    """Solve K q = f_gravity + f_nonlinear(q) (zero without gravity) by damped Newton.

    The tangent is the structure plus the cage-averaged bearing Jacobian; a bearing still
    inside its clearance (zero Hertz stiffness, a mechanism) contributes its reference
    linearised stiffness instead, and a loose pedestal inside its dead zone a small share of
    its seated stiffness (:func:`_steer_dead_zones`); both only steer the iteration.  Backtracking halves the step until the residual decreases.
    """
    n = model.structure.n_dof
    if model.gravity_force is None:
        return np.zeros(n)
    K = model.structure.K
    fg = model.gravity_force

    def residual(q: np.ndarray) -> np.ndarray:
        return fg + nonlinear_static_force(model, q) - K @ q

    K_ref, _ = nonlinear_linearization(model, None, model.linearization_deflection)
    _steer_dead_zones(model, np.zeros(n), K_ref)
    q = sla.solve(K + K_ref, fg)
    r = residual(q)
    scale = np.linalg.norm(fg)
    for _ in range(max_iter):
        norm = np.linalg.norm(r)
        if norm <= rtol * scale:
            return q
        K_t, _ = nonlinear_linearization(model, q, model.linearization_deflection)
        _steer_dead_zones(model, q, K_t)
        dq = sla.solve(K + K_t, r)
        step = 1.0
        while step > 1e-6:
            q_new = q + step * dq
            r_new = residual(q_new)
            if np.linalg.norm(r_new) < (1.0 - 1e-4 * step) * norm:
                break
            step *= 0.5
        q, r = q_new, r_new
    raise RuntimeError(f"static equilibrium did not converge: residual {np.linalg.norm(r):.3e} N "
                       f"after {max_iter} Newton iterations")


def boundary_dofs(model: RotorModel) -> np.ndarray:
    """DOFs kept physical in a reduction: where nonlinear forces or loads act, and all
    non-shaft DOFs (rings, pedestals, casings)."""
    s = model.structure
    dofs = set(np.flatnonzero(np.isin(s.dof_component, ("support", "casing"))).tolist())
    for b in model.bearings:
        dofs |= {b.inner.x, b.inner.y, b.outer.x, b.outer.y}
    for name in ("LP_turbine_disc", "HP_turbine_disc"):
        if name in s.stations:
            dofs |= {s.stations[name].x, s.stations[name].y}
    for imb in model.imbalances:
        dofs |= {imb.disc.x, imb.disc.y}
    return np.array(sorted(dofs), dtype=int)


@dataclass(frozen=True)
class LinearizedSystem:
    M: np.ndarray
    K: np.ndarray      # structure plus linearised bearings and pedestals
    C: np.ndarray      # structural damping plus linearised pedestal damping (no gyroscopics)
    G: dict[str, np.ndarray]
    q_static: np.ndarray

    def velocity_matrix(self, speeds: dict[str, float]) -> np.ndarray:
        D = self.C.copy()
        for rotor, G in self.G.items():
            D = D + speeds.get(rotor, 0.0) * G
        return D


def linearize(model: RotorModel, reduction: Reduction | None = None) -> LinearizedSystem:
    """The linearised system at the static state, optionally in reduced coordinates."""
    s = model.structure
    q_static = static_equilibrium(model)
    K_nl, C_nl = nonlinear_linearization(model, q_static if model.gravity_force is not None else None,
                                         model.linearization_deflection)
    M, K, C, G = s.M, s.K + K_nl, s.C + C_nl, s.G
    if reduction is not None:
        M, K, C = reduction.project(M), reduction.project(K), reduction.project(C)
        G = {r: reduction.project(g) for r, g in G.items()}
    return LinearizedSystem(M=M, K=K, C=C, G=G, q_static=q_static)


def state_matrix(M: np.ndarray, K: np.ndarray, D: np.ndarray) -> np.ndarray:
    n = M.shape[0]
    Minv_K = sla.solve(M, K, assume_a="sym")
    Minv_D = sla.solve(M, D, assume_a="sym")
    return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, -Minv_D]])


# ----------------------------------------------------------------------------- modes
@dataclass(frozen=True)
class Mode:
    frequency_hz: float        # damped natural frequency
    frequency_rad_s: float
    damping_ratio: float
    log_decrement: float
    whirl: str                 # 'forward' / 'backward' (rotor stations), 'planar' for casings
    forward_share: float       # share of the rotor-station orbit amplitude whirling forward
    energy_share: dict[str, float]   # kinetic-energy share per component (LP, HP, support, casing)
    dominant: str


@dataclass(frozen=True)
class ModalResult:
    speeds: dict[str, float]
    modes: list[Mode]
    highest_frequency_hz: float   # undamped magnitude |lambda| / 2 pi of the fastest mode

    def to_dict(self) -> dict:
        return asdict(self)


def _classify(vec: np.ndarray, structure, M: np.ndarray) -> tuple[str, float, dict[str, float]]:
    comp = structure.dof_component
    energy = np.real(np.conj(vec) * (M @ vec))
    total = energy.sum()
    shares = {c: float(energy[comp == c].sum() / total) for c in ("LP", "HP", "support", "casing")}
    fwd = bwd = 0.0
    for st in structure.stations.values():
        if st.phi < 0:      # whirl is read on rotor nodes only
            continue
        X, Y = vec[st.x], vec[st.y]
        fwd += abs(X + 1j * Y) ** 2   # e^{+i w t} component of x + i y
        bwd += abs(X - 1j * Y) ** 2
    forward_share = fwd / (fwd + bwd) if fwd + bwd > 0 else 0.5
    if shares["LP"] + shares["HP"] < 0.05:
        whirl = "planar"
    else:
        whirl = "forward" if forward_share >= 0.5 else "backward"
    return whirl, float(forward_share), shares


def eigen(lin: LinearizedSystem, speeds: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues with positive imaginary part, ascending frequency, and their DOF vectors."""
    A = state_matrix(lin.M, lin.K, lin.velocity_matrix(speeds))
    lam, vec = sla.eig(A)
    n = lin.M.shape[0]
    keep = lam.imag > 1e-6
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(lam.imag)
    return lam[order], vec[:, order]


def modal_analysis(model: RotorModel, n_modes: int = 12) -> ModalResult:
    lin = linearize(model)
    lam_all = sla.eigvals(state_matrix(lin.M, lin.K, lin.velocity_matrix(model.speeds)))
    lam, vec = eigen(lin, model.speeds)
    modes = []
    for k in range(min(n_modes, lam.size)):
        wn = abs(lam[k])
        zeta = -lam[k].real / wn
        whirl, fshare, shares = _classify(vec[:, k], model.structure, lin.M)
        modes.append(Mode(
            frequency_hz=float(lam[k].imag / (2 * np.pi)), frequency_rad_s=float(lam[k].imag),
            damping_ratio=float(zeta),
            log_decrement=float(2 * np.pi * zeta / np.sqrt(max(1 - zeta**2, 1e-300))),
            whirl=whirl, forward_share=fshare, energy_share=shares,
            dominant=max(shares, key=shares.get)))
    return ModalResult(speeds=dict(model.speeds), modes=modes,
                       highest_frequency_hz=float(np.abs(lam_all).max() / (2 * np.pi)))


# ----------------------------------------------------------------------------- Campbell
@dataclass(frozen=True)
class CriticalSpeed:
    omega_L: float             # LP speed at the crossing [rad/s]
    omega_H: float
    frequency_hz: float
    excitation: str            # '1X_L' or '1X_H'
    mode_index: int
    whirl: str


@dataclass(frozen=True)
class CampbellResult:
    eta: float
    omega_L: list[float]                      # [rad/s]
    frequencies_hz: list[list[float]]         # [speed][mode]
    whirl: list[list[str]]
    excitation_hz: dict[str, list[float]]     # 1X_L and 1X_H lines
    critical_speeds: list[CriticalSpeed]
    reduction_cutoff_hz: float

    def to_dict(self) -> dict:
        return asdict(self)


def campbell(model: RotorModel, eta: float, max_speed: float, n_speeds: int = 100,
             n_modes: int = 10, cutoff_hz: float = 20000.0) -> CampbellResult:
    """Natural frequencies along omega_H = eta omega_L, with the 1X lines of both rotors.

    Uses a Craig-Bampton model whose cutoff lies far above the modes shown (checked in
    the tests against the full model).  Critical speeds are where a mode crosses a 1X
    line (linear interpolation between speed points).
    """
    bnd = boundary_dofs(model)
    red = craig_bampton(model.structure.M, model.structure.K, bnd, cutoff_hz)
    lin = linearize(model, red)
    T = red.T
    omega_L = np.linspace(0.0, max_speed, n_speeds)
    freqs = np.full((n_speeds, n_modes), np.nan)
    whirls = [["" for _ in range(n_modes)] for _ in range(n_speeds)]
    for i, wL in enumerate(omega_L):
        speeds = {"LP": wL, "HP": eta * wL}
        lam, vec = eigen(lin, speeds)
        m = min(n_modes, lam.size)
        freqs[i, :m] = lam.imag[:m] / (2 * np.pi)
        full = T @ vec[:, :m]
        M_full = model.structure.M
        for k in range(m):
            whirls[i][k] = _classify(full[:, k], model.structure, M_full)[0]
    lines = {"1X_L": omega_L / (2 * np.pi), "1X_H": np.abs(eta) * omega_L / (2 * np.pi)}
    crit: list[CriticalSpeed] = []
    for name, line in lines.items():
        for k in range(n_modes):
            diff = freqs[:, k] - line
            for i in np.flatnonzero((diff[:-1] > 0) & (diff[1:] <= 0)):
                s = diff[i] / (diff[i] - diff[i + 1])
                wL = omega_L[i] + s * (omega_L[i + 1] - omega_L[i])
                crit.append(CriticalSpeed(float(wL), float(eta * wL),
                                          float(freqs[i, k] + s * (freqs[i + 1, k] - freqs[i, k])),
                                          name, k, whirls[i + 1][k]))
    crit.sort(key=lambda c: c.omega_L)
    return CampbellResult(eta=float(eta), omega_L=omega_L.tolist(), frequencies_hz=freqs.tolist(),
                          whirl=whirls, excitation_hz={k: v.tolist() for k, v in lines.items()},
                          critical_speeds=crit, reduction_cutoff_hz=float(cutoff_hz))
