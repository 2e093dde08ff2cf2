"""Blade-casing rub indicators of one rotor: impact force, contact share, rub class."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..json_safe import JsonRecord
from ..result import SimulationResult
from .channels import ROTOR_STRUCTURE
from .spectrum import _as_signal

#: rub class ``none`` below this contact fraction or this peak force [N]
RUB_NONE_CONTACT_FRACTION = 1e-3
RUB_NONE_PEAK_FORCE = 1e-6
#: rub class ``full_annular`` from this contact fraction on; ``partial`` in between
RUB_FULL_ANNULAR_CONTACT_FRACTION = 0.95


@dataclass(frozen=True, eq=False)
class RubIndicators(JsonRecord):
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


def blade_count(scenario: Mapping[str, Any], rotor: str) -> int:
    """Blades on the turbine disc of ``rotor`` ('L' or 'H')."""
    return int(scenario["structure"][ROTOR_STRUCTURE[rotor]]["turbine_disc"]["blades"]["count"])


def rotor_speed(result: SimulationResult, rotor: str) -> float:
    """Signed speed [rad/s] of ``rotor`` ('L' or 'H')."""
    return result.omega_L if rotor == "L" else result.omega_H
