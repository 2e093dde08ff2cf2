"""Named scenarios: Table 1 of the paper with the assumed defaults (docs/model.md 16.4), and its faults.

Layout (the paper prints no axial positions; this one is assumed, every value is a
parameter).  z is measured from the LP front end:

  LP shaft   0 .. 706 mm, 20 elements of 35.3 mm
    bearing 1 (node 0, z = 0)         LP compressor disc (node 2, z = 70.6 mm)
    inter-shaft bearing 2 (node 16, z = 564.8 mm)
    LP turbine disc (node 18, z = 635.4 mm)   bearing 4 (node 20, z = 706 mm)
  HP shaft   99.6 .. 600.6 mm, 14 elements of 35.8 mm, around the LP shaft
    bearing 3 (node 0, z = 99.6 mm)  HP compressor disc (node 3, z = 207.0 mm)
    HP turbine disc and inter-shaft bearing 2 (node 13, z = 564.8 mm: the LP node 16's
    axial position, docs/model.md section 16.2)

Pedestals of bearings 1 and 4 stand on the outer casing, that of bearing 3 on the inner
casing (eq. 23).  The HP spool thus sits between the LP compressor and LP turbine.
"""

from __future__ import annotations

from typing import Any

from .scenario import Scenario, ScenarioError, apply_overrides, parse_scenario

_PAPER: dict[str, Any] = {
    "name": "paper",
    "structure": {
        "LP": {
            "shaft": {"length": 0.706, "outer_radius": 0.0125, "inner_radius": 0.0075,
                      "n_elements": 20, "axial_offset": 0.0},
            "compressor_disc": {"node": 2},
            "turbine_disc": {"node": 18},
        },
        "HP": {
            "shaft": {"length": 0.501, "outer_radius": 0.020, "inner_radius": 0.015,
                      "n_elements": 14, "axial_offset": 0.0996},
            "compressor_disc": {"node": 3},
            "turbine_disc": {"node": 13},
        },
    },
    "operating": {"omega_L": 200.0, "omega_H": 240.0},
}

PRESETS: dict[str, tuple[str, dict[str, Any]]] = {
    "paper": ("Table 1 with the assumed defaults, healthy: no looseness, rub disabled", {}),
    "loose": ("pedestal looseness k_p1 = 0 on the bearing-3 (HP support) pedestal",
              {"faults.looseness.enabled": True, "faults.looseness.k_p1": 0.0}),
    "rub": ("blade-casing rub enabled on both turbine discs, gaps 0.02 mm",
            {"faults.rub.enabled": True, "faults.rub.gap_L": 2e-5, "faults.rub.gap_H": 2e-5}),
    "loose_rub": ("looseness k_p1 = 0 at bearing 3 and blade-casing rub with 0.02 mm gaps",
                  {"faults.looseness.enabled": True, "faults.looseness.k_p1": 0.0,
                   "faults.rub.enabled": True, "faults.rub.gap_L": 2e-5, "faults.rub.gap_H": 2e-5}),
}


def preset_names() -> list[str]:
    return list(PRESETS)


def preset_dict(name: str) -> dict[str, Any]:
    """The full scenario of a preset as a JSON-able dict (all defaults filled in)."""
    if name not in PRESETS:
        raise ScenarioError([("preset", f"unknown preset '{name}' (known: {', '.join(PRESETS)})")])
    base = Scenario.model_validate(_PAPER).model_dump(mode="json")
    data = apply_overrides(base, PRESETS[name][1])
    data["name"] = name
    return Scenario.model_validate(data).model_dump(mode="json")


def build_scenario(preset: str | None = None, scenario: dict[str, Any] | None = None,
                   overrides: dict[str, Any] | None = None) -> Scenario:
    """A validated scenario from a preset or a full dict, with dotted-path overrides
    (:func:`~sim_core.scenario.parse_scenario`, strict)."""
    if (preset is None) == (scenario is None):
        raise ScenarioError([("preset", "give exactly one of a preset name or a scenario")])
    return parse_scenario(preset_dict(preset) if preset is not None else scenario, overrides)
