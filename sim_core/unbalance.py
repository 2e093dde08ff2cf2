"""Linear unbalance response: the steady forced response of the linearised model (Bode data).

The model is linearised as for the modes and the Campbell diagram
(:func:`sim_core.linear.linearize`: structure plus the ball bearings linearised at the
static load, or at ``bearings.balls.linearization_deflection`` without gravity; see
``docs/model.md``).  Along ``omega_H = eta omega_L`` each imbalance ``m e`` (phase ``beta``)
of rotor r turning at ``omega_r`` loads its disc with the force of the time integration
(eq. 33's imbalance term, ``docs/model.md``)::

    F_x + i F_y = m e omega_r^2 exp(i (omega_r t + beta)),  i.e.  F = m e omega_r^2 e^{i beta} (e_x - i e_y)
    x(t) = Re(X exp(i omega_r t)),   (K - omega_r^2 M + i omega_r (C + omega_L G_L + omega_H G_H)) X = F

so the LP imbalance gives the LP-synchronous response (1X of the LP keyphasor) and the HP
imbalance the HP-synchronous one (1X of the HP keyphasor); a run-up's probe signal is their
sum.  ROSS's ``run_unbalance_response`` solves the same equation for one rotor.

Phase is the keyphasor convention of :mod:`sim_core.order_tracking`: the lag in degrees,
0-360, from the keyphasor event of the exciting rotor (the instant its phase-0 imbalance
points along +x) to the next positive peak of the probe's synchronous response; a
counter-rotating rotor (negative speed) is read in its own sense of rotation.  It is what
order tracking of a steady simulated run reports.  Amplitudes are m peak.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .blas import single_threaded
from .linear import LinearizedSystem, linearize
from .model import RotorModel
from .order_tracking import m_peak_to_um_pk_pk, phase_lag_deg, rad_s_to_rpm
from .scenario import ScenarioError

_SHAFT_NODE = re.compile(r"_node\d+$")


def probe_stations(model: RotorModel) -> list[str]:
    """Every named station but the plain shaft nodes (for the paper system: the discs,
    bearing rings, pedestals and casings, the stations of a result's channels)."""
    return [name for name in model.structure.stations if not _SHAFT_NODE.search(name)]


@dataclass(frozen=True)
class UnbalanceResponse:
    eta: float                          # omega_H / omega_L [-]
    omega_L: np.ndarray                 # [rad/s]
    channels: list[str]                 # probe channels '{station}.{x|y}'
    response: dict[str, np.ndarray]     # exciting rotor -> complex X [speed, channel] [m]

    @property
    def omega_H(self) -> np.ndarray:
        return self.eta * self.omega_L

    def speed(self, rotor: str) -> np.ndarray:
        """Speed of the exciting rotor [rad/s]."""
        return self.omega_L if rotor == "LP" else self.omega_H

    def amplitude(self, rotor: str) -> np.ndarray:
        """[speed, channel] amplitude of the response to ``rotor``'s imbalance [m peak]."""
        return np.abs(self.response[rotor])

    def phase_lag_deg(self, rotor: str) -> np.ndarray:
        """[speed, channel] phase lag against ``rotor``'s keyphasor [deg, 0-360)."""
        X = self.response[rotor]
        forward = self.speed(rotor)[:, None] >= 0.0
        # x = Re(X e^{i w t}); against the rotation angle |w| t the coefficient is X, or
        # conj(X) when the rotor turns in the negative sense
        return phase_lag_deg(np.where(forward, X, np.conj(X)))

    def to_dict(self) -> dict:
        """The Bode data: speeds, then one series per channel and exciting rotor."""
        series = []
        for rotor in self.response:
            amplitude, phase = self.amplitude(rotor), self.phase_lag_deg(rotor)
            for j, channel in enumerate(self.channels):
                series.append({"channel": channel, "rotor": rotor, "order": 1,
                               "amplitude_m_peak": amplitude[:, j].tolist(),
                               "amplitude_um_pk_pk": m_peak_to_um_pk_pk(amplitude[:, j]).tolist(),
                               "phase_lag_deg": phase[:, j].tolist()})
        return {"eta": self.eta, "omega_L_rad_s": self.omega_L.tolist(), "omega_H_rad_s": self.omega_H.tolist(),
                "omega_L_rpm": rad_s_to_rpm(self.omega_L).tolist(),
                "omega_H_rpm": rad_s_to_rpm(self.omega_H).tolist(),
                "phase_convention": PHASE_CONVENTION, "series": series}


#: the phase convention, as answers state it
PHASE_CONVENTION = ("phase lag [deg, 0-360) from the exciting rotor's keyphasor event (its phase-0 "
                    "imbalance along +x) to the next positive peak of the synchronous (1X) response, "
                    "in that rotor's sense of rotation (as Bently Nevada ADRE / System 1)")


#: why a sweep needs a turning LP rotor at the operating point
OMEGA_L_ZERO = "must be non-zero: it sets eta = omega_H / omega_L of the sweep"


def speed_ratio(model: RotorModel) -> float:
    """eta = omega_H / omega_L of the model's operating point [-]."""
    omega_L = model.speeds.get("LP", 0.0)
    if omega_L == 0.0:
        raise ScenarioError([("operating.omega_L", OMEGA_L_ZERO)])
    return model.speeds.get("HP", 0.0) / omega_L


def unbalance_response(model: RotorModel, omega_L: np.ndarray, eta: float,
                       stations: Sequence[str] | None = None) -> UnbalanceResponse:
    """Steady response to each rotor's imbalances along ``omega_H = eta omega_L``.

    ``omega_L`` [rad/s] are the LP speeds; ``stations`` the probe stations (default
    :func:`probe_stations`), each read in x and y.
    """
    names = list(probe_stations(model) if stations is None else stations)
    unknown = [n for n in names if n not in model.structure.stations]
    if unknown:
        raise ValueError(f"stations: unknown station(s) {', '.join(unknown)}")
    st = model.structure.stations
    channels = [f"{n}.{d}" for n in names for d in ("x", "y")]
    rows = np.array([getattr(st[n], d) for n in names for d in ("x", "y")], dtype=int)
    omega_L = np.asarray(omega_L, dtype=float)
    with single_threaded():      # 160-DOF solves: BLAS threads cost 7x here (sim_core.blas)
        lin = linearize(model)
        response = _solve(model, lin, omega_L, eta, rows)
    return UnbalanceResponse(eta=float(eta), omega_L=omega_L, channels=channels, response=response)


def _solve(model: RotorModel, lin: LinearizedSystem, omega_L: np.ndarray, eta: float,
           rows: np.ndarray) -> dict[str, np.ndarray]:
    """Complex amplitudes X[speed, row] of each rotor's imbalance response."""
    rotors = list(dict.fromkeys(imb.rotor for imb in model.imbalances))   # LP, then HP
    unit_force = {}
    for rotor in rotors:
        F = np.zeros(lin.M.shape[0], complex)
        for imb in model.imbalances:
            if imb.rotor == rotor:
                amp = imb.mass_eccentricity * np.exp(1j * imb.phase)
                F[imb.disc.x] += amp
                F[imb.disc.y] += -1j * amp
        unit_force[rotor] = F                # times omega_r^2
    response = {rotor: np.zeros((omega_L.size, rows.size), complex) for rotor in rotors}
    for i, wL in enumerate(omega_L):
        speeds = {"LP": wL, "HP": eta * wL}
        D = lin.velocity_matrix(speeds)
        for rotor in rotors:
            w = speeds[rotor]
            if w == 0.0:
                continue
            X = sla.solve(lin.K - w * w * lin.M + 1j * w * D, w * w * unit_force[rotor])
            response[rotor][i] = X[rows]
    return response
