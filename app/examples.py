"""Worked examples of the OpenAPI document: a request and an answer for every endpoint.

Request examples are real requests (the schema tests send them); answers are shortened
(a few channels, points and fingerprint keys) but have the full shape.
"""

from __future__ import annotations

import copy
from typing import Any

from sim_core.presets import preset_dict

from .common import job_links

JOB_ID = "3f2a9c0d5b6e4f718293a4b5c6d7e8f9"
SWEEP_ID = "8d1e2f3a4b5c6d7e8f9a0b1c2d3e4f50"
STUDY_ID = "c0ffee00c0ffee00c0ffee00c0ffee00"
SHORT = {"simulation.duration": 0.3, "simulation.discard": 0.1, "simulation.sample_rate": 5000}


def _scenario() -> dict[str, Any]:
    data = copy.deepcopy(preset_dict("paper"))
    data["name"] = "paper, 250 rad/s"
    data["operating"]["omega_L"] = 250.0
    data["simulation"].update(duration=0.5, discard=0.2)
    return data


def examples(**named: tuple[str, Any]) -> dict[str, dict[str, Any]]:
    """``openapi_examples`` from name=(summary, value) pairs."""
    return {name: {"summary": summary, "value": value} for name, (summary, value) in named.items()}


def answer(example: Any, description: str = "Successful Response") -> dict[str, Any]:
    return {"description": description, "content": {"application/json": {"example": example}}}


# ------------------------------------------------------------------ requests
SIMULATION_REQUEST = examples(
    preset=("Rub preset at 250 rad/s with a 0.01 mm LP gap",
            {"preset": "rub", "overrides": {"operating.omega_L": 250, "faults.rub.gap_L": 1e-5}}),
    short=("Healthy rotor, a short run (0.2 s kept at 5 kHz), named",
           {"preset": "paper", "name": "healthy, short", "overrides": SHORT}),
    scenario=("A full scenario (any field of the format)", {"scenario": _scenario()}),
)

SWEEP_REQUEST = examples(
    speed=("Impact force versus LP speed",
           {"name": "rub vs LP speed", "preset": "rub",
            "overrides": {"simulation.duration": 0.5, "simulation.discard": 0.2},
            "axes": [{"path": "operating.omega_L", "values": [150, 200, 250, 300]}]}),
    map=("Impact map over LP speed and LP gap",
         {"name": "speed x gap", "preset": "rub", "overrides": SHORT,
          "axes": [{"path": "operating.omega_L", "values": [180, 220]},
                   {"path": "faults.rub.gap_L", "values": [1e-5, 2e-5]}]}),
)

STUDY_REQUEST = examples(
    overnight=("A fault simulation and a gap sweep on the batch queue",
               {"name": "gap study", "items": [
                   {"kind": "simulation", "preset": "loose_rub", "overrides": SHORT},
                   {"kind": "sweep", "name": "LP gap", "preset": "rub", "overrides": SHORT,
                    "axes": [{"path": "faults.rub.gap_L", "values": [1e-5, 2e-5, 3e-5]}]}]}),
)

MODES_REQUEST = examples(
    paper=("Modes of the paper rotor at its operating speeds", {"preset": "paper", "n_modes": 8}),
    faster=("Modes at 400 rad/s LP, co-rotating HP at 1.5 x",
            {"preset": "paper", "overrides": {"operating.omega_L": 400, "operating.eta": 1.5}, "n_modes": 6}),
)

CAMPBELL_REQUEST = examples(
    paper=("Campbell diagram along omega_H = 1.2 omega_L up to 600 rad/s",
           {"preset": "paper", "eta": 1.2, "max_speed": 600, "n_speeds": 40, "n_modes": 8}),
    counter=("Counter-rotating HP spool", {"preset": "paper", "eta": -1.5, "max_speed": 500, "n_speeds": 30}),
)

# ------------------------------------------------------------------ answers
_TIMES = {"created_at": "2025-01-07T09:30:00Z", "queued_at": "2025-01-07T09:30:00Z",
          "started_at": "2025-01-07T09:30:01Z", "heartbeat_at": "2025-01-07T09:30:03Z",
          "finished_at": "2025-01-07T09:30:03Z"}
JOB = {"id": JOB_ID, "name": "rub", "status": "succeeded", "progress": 1.0, "queue": "interactive", "attempts": 1,
       "worker": "dualrotor-1234@host/pid 1240", "error": None,
       "scenario_hash": "5c1f0e6b2d9a8c7f6e5d4c3b2a19087f6e5d4c3b2a19087f6e5d4c3b2a190870", **_TIMES,
       "duration_s": 1.84, "links": job_links(JOB_ID)}
JOB_QUEUED = {**JOB, "status": "queued", "progress": 0.0, "attempts": 0, "worker": None, "started_at": None,
              "heartbeat_at": None, "finished_at": None, "duration_s": None}
SUBMITTED = {**JOB_QUEUED, "scenario": {"name": "rub", "...": "the full validated scenario"}, "cached": False}
JOB_DETAIL = {**JOB, "scenario": {"name": "rub", "...": "the full validated scenario"}}
JOB_LIST = {"items": [JOB], "total": 1, "limit": 50, "offset": 0}

HEALTH = {"status": "ok", "version": "0.1.0", "deployment": "redis", "auth": False,
          "api": {"status": "ok", "detail": None, "latency_ms": None},
          "database": {"status": "ok", "detail": None, "latency_ms": 1.2},
          "broker": {"status": "ok", "detail": "redis", "latency_ms": 0.8},
          "workers": {"status": "ok", "detail": None, "latency_ms": 1003.1, "count": 1,
                      "processes": 2, "names": ["celery@host"], "method": "celery stats"}}

PRESET_LIST = {"items": [{"name": "rub", "description": "blade-casing rub enabled on both turbine discs, gaps 0.02 mm",
                          "overrides": {"faults.rub.enabled": True, "faults.rub.gap_L": 2e-5,
                                        "faults.rub.gap_H": 2e-5}}]}
PRESET = {**PRESET_LIST["items"][0], "scenario": preset_dict("rub")}
STATION_LIST = {"items": [{"name": "LP_turbine_disc", "kind": "disc",
                           "channels": ["LP_turbine_disc.x", "LP_turbine_disc.y"]}]}

RESULT = {"id": JOB_ID, "status": "succeeded", "size_bytes": 197423,
          "summary": {"scenario": "rub",
                      "channels": {"LP_turbine_disc.x": {"peak": 3.1e-05, "rms": 1.9e-05, "unit": "m"},
                                   "rub_H.force": {"peak": 102.9, "rms": 11.2, "unit": "N"}},
                      "rub": {"rub_L": {"rms_force_N": 0.0, "contact_fraction": 0.0, "peak_force_N": 0.0},
                              "rub_H": {"rms_force_N": 11.2, "contact_fraction": 0.0525, "peak_force_N": 102.9}},
                      "wall_time_s": 2.3, "steps": 39000, "step_s": 3.33e-05, "method": "classical RK4, ...",
                      "transient": {"discarded_s": 0.6}, "reduction": {"enabled": True, "modes": 20},
                      "warnings": []},
          "fingerprint": {
              "rub_H.peak_force": {"value": 102.9, "unit": "N",
                                   "description": "peak resultant blade-casing normal force, H turbine disc"},
              "rub_H.class": {"value": "partial", "unit": "-",
                              "description": "rub class: none / partial / full_annular (rub_class)"},
              "LP_turbine_disc.x.1X_L_amp": {"value": 2.4e-05, "unit": "m", "description": "amplitude of ..."}}}

CHANNELS = {"id": JOB_ID, "sample_rate": 10000.0, "n_samples": 7000, "downsampled": True, "bucket_size": 7,
            "t": [0.3, 0.3006, 0.3007, 0.3013],
            "channels": {"LP_turbine_disc.x": {"unit": "m", "values": [-1.2e-05, 2.9e-05, 3.0e-05, -1.1e-05]},
                         "rub_H.force": {"unit": "N", "values": [0.0, 88.1, 102.9, 0.0]}},
            "keyphasor": {"LP": {"source": "constant speed",
                                 "phase_reference": "the L imbalance along +x (the scenario's constant speed, angle 0 "
                                                    "at t = 0)", "times_s": [0.3142], "truncated": False, "x": None,
                                 "y": None}, "HP": None}}

SPECTRUM = {"id": JOB_ID, "channel": "LP_turbine_disc.x", "unit": "m", "window": "hann", "sample_rate": 10000.0,
            "n_samples": 7000, "mean": -1.2e-07, "omega_L": 200.0, "omega_H": 240.0, "downsampled": False,
            "frequency_hz": [0.0, 1.43, 2.86], "amplitude": [0.0, 1.1e-09, 1.3e-09],
            "peaks": [{"frequency_hz": 31.83, "omega": 200.0, "amplitude": 2.4e-05, "label": "1X_L", "m": 1, "n": 0,
                       "line_omega": 200.0, "deviation": 0.0, "tolerance": 1.8}],
            "noise_floor": 2.0e-10, "amplitude_threshold": 2.4e-08}

FULL_SPECTRUM = {"id": JOB_ID, "station": "LP_turbine_disc", "unit": "m", "window": "hann", "sample_rate": 10000.0,
                 "n_samples": 7000, "downsampled": True, "frequency_hz": [-38.2, 0.0, 31.8],
                 "amplitude": [1.0e-06, 0.0, 2.4e-05], "mean_x": -1.2e-07, "mean_y": 3.0e-09,
                 "forward_share": 0.97, "backward_share": 0.03}

ORBIT = {"id": JOB_ID, "station": "LP_turbine_disc", "filter": "1X_L", "unit": "m", "n_samples": 4,
         "t_start": 0.9996, "x": [2.4e-05, 0.0, -2.4e-05, 0.0], "y": [0.0, 2.3e-05, 0.0, -2.3e-05],
         "major": 2.4e-05, "minor": 2.3e-05, "inclination": 0.01, "whirl": "forward", "whirl_vs_rotor": "forward",
         "forward_radius": 2.35e-05, "backward_radius": 5.0e-07, "omega": 200.0,
         "keyphasor": {"LP": {"source": "constant speed", "phase_reference": "the L imbalance along +x (...)",
                              "times_s": [0.9996], "truncated": False, "x": [2.4e-05], "y": [0.0]}, "HP": None}}

_AXES = [{"path": "operating.omega_L", "values": [150, 200, 250]}]
_POINTS = [{"index": i, "values": [v], "job_id": f"{i:032x}"} for i, v in enumerate([150, 200, 250])]
_NOT_STATIONARY = {"code": "not_stationary", "message": "RMS of HP_turbine_disc.x grows 11.2 -> 14.9 -> 18.3 um "
                   "over the thirds of the kept window (flagged above +25%): still a transient",
                   "time_s": 1.0, "channel": "HP_turbine_disc.x"}
#: finished points of an aggregate, the last one flagged; all run as 4-member ensembles
_FINISHED = [{**p, "warnings": [_NOT_STATIONARY] if p["index"] == 2 else [], "ensemble_size": 4} for p in _POINTS]


def _spread(values: list[float], share: float) -> list[dict[str, float]]:
    """Example ensemble spreads around ``values`` (the plotted member-1 values)."""
    return [{"mean": v, "std": share * v, "min": (1 - 2 * share) * v, "max": (1 + 2 * share) * v} for v in values]


SWEEP_SUMMARY = {"id": SWEEP_ID, "name": "rub vs LP speed", "status": "running", "error": None,
                 "created_at": "2025-01-07T09:30:00Z", "study_id": None, "queue": "interactive", "axes": _AXES,
                 "n_points": 3, "counts": {"queued": 1, "running": 1, "succeeded": 1, "failed": 0},
                 "progress": 0.55, "links": {"self": f"/api/v1/sweeps/{SWEEP_ID}",
                                             "impact_map": f"/api/v1/sweeps/{SWEEP_ID}/impact-map",
                                             "waterfall": f"/api/v1/sweeps/{SWEEP_ID}/waterfall",
                                             "max_displacement": f"/api/v1/sweeps/{SWEEP_ID}/max-displacement"}}
SWEEP = {**SWEEP_SUMMARY, "points": [
    {**_POINTS[0], "status": "succeeded", "progress": 1.0, "error": None},
    {**_POINTS[1], "status": "running", "progress": 0.65, "error": None},
    {**_POINTS[2], "status": "queued", "progress": 0.0, "error": None}]}
SWEEP_LIST = {"items": [SWEEP_SUMMARY], "total": 1, "limit": 50, "offset": 0}
IMPACT = {"id": SWEEP_ID, "axes": _AXES, "n_points": 3, "n_finished": 3, "points": _FINISHED,
          "units": {"rms_force_N": "N", "contact_fraction": "-", "peak_force_N": "N", "rub_class": "-"},
          "rms_force_N": {"L": [0.0, 1.1, 9.4], "H": [0.0, 11.2, 17.5]},
          "contact_fraction": {"L": [0.0, 0.01, 0.08], "H": [0.0, 0.05, 0.11]},
          "peak_force_N": {"L": [0.0, 12.5, 80.2], "H": [0.0, 102.9, 140.3]},
          "rub_class": {"L": ["none", "partial", "partial"], "H": ["none", "partial", "partial"]}, "grid": None}
IMPACT["spread"] = {q: {r: _spread(IMPACT[q][r], 0.05) for r in ("L", "H")}
                    for q in ("rms_force_N", "contact_fraction", "peak_force_N")}
WATERFALL = {"id": SWEEP_ID, "axes": _AXES, "n_points": 3, "n_finished": 3, "points": _FINISHED,
             "channel": "LP_turbine_disc.x", "unit": "m", "window": "hann", "frequency_hz": [0.0, 1.43, 2.86],
             "amplitude": [[0.0, 1e-09, 1e-09], [0.0, 2e-09, 1e-09], [0.0, 1e-09, 3e-09]]}
MAX_DISPLACEMENT = {"id": SWEEP_ID, "axes": _AXES, "n_points": 3, "n_finished": 3, "points": _FINISHED,
                    "direction": "x", "unit": "m",
                    "values": {"LP_turbine_disc": [2.1e-05, 3.0e-05, 4.2e-05],
                               "HP_turbine_disc": [1.8e-05, 2.2e-05, 2.9e-05]}}
MAX_DISPLACEMENT["spread"] = {s: _spread(v, 0.02) for s, v in MAX_DISPLACEMENT["values"].items()}

STUDY_SUMMARY = {"id": STUDY_ID, "name": "gap study", "status": "running", "error": None,
                 "created_at": "2025-01-07T21:00:00Z", "n_items": 4, "n_jobs": 4,
                 "counts": {"queued": 2, "running": 1, "succeeded": 1, "failed": 0}, "progress": 0.4,
                 "links": {"self": f"/api/v1/studies/{STUDY_ID}"}}
STUDY = {**STUDY_SUMMARY, "sweeps": [SWEEP_ID], "jobs": [JOB_ID], "flagged": {JOB_ID: [_NOT_STATIONARY]}}
STUDY_LIST = {"items": [STUDY_SUMMARY], "total": 1, "limit": 50, "offset": 0}

MODES = {"speeds": {"LP": 200.0, "HP": 240.0}, "highest_frequency_hz": 21500.0, "modes": [
    {"frequency_hz": 52.1, "frequency_rad_s": 327.4, "damping_ratio": 0.012, "log_decrement": 0.075,
     "whirl": "backward", "forward_share": 0.1, "energy_share": {"LP": 0.7, "HP": 0.1, "support": 0.15,
                                                                 "casing": 0.05}, "dominant": "LP"}]}
CAMPBELL = {"eta": 1.2, "omega_L": [0.0, 300.0, 600.0], "frequencies_hz": [[52.0, 80.1], [51.2, 81.0], [50.3, None]],
            "whirl": [["backward", "forward"], ["backward", "forward"], ["backward", ""]],
            "excitation_hz": {"1X_L": [0.0, 47.7, 95.5], "1X_H": [0.0, 57.3, 114.6]},
            "critical_speeds": [{"omega_L": 322.5, "omega_H": 387.0, "frequency_hz": 51.3, "excitation": "1X_L",
                                 "mode_index": 0, "whirl": "backward"}],
            "reduction_cutoff_hz": 20000.0}

COMPARE = {"ids": [JOB_ID, "9" * 32], "names": ["paper", "rub"], "kinds": ["simulation", "simulation"], "rtol": 0.01, "atol": 1e-12, "keys": [
    {"key": "rub_H.peak_force", "unit": "N", "description": "peak resultant blade-casing normal force, H turbine disc",
     "values": [0.0, 102.9], "differs": True},
    {"key": "omega_L", "unit": "rad/s", "description": "LP speed (signed)", "values": [200.0, 200.0],
     "differs": False}], "differing": ["rub_H.peak_force"]}

# ------------------------------------------------------------------ error answers
NOT_FOUND = {"detail": f"no simulation '{JOB_ID}'"}
NOT_READY = {"detail": f"simulation {JOB_ID} is running; its result is not available", "status": "running",
             "progress": 0.4, "error": None}
INVALID = {"detail": [{"loc": ["body", "overrides", "operating.omega_L"],
                       "msg": "Input should be less than or equal to 5000", "type": "value_error"}]}
UNAUTHORIZED = {"detail": "this server needs 'Authorization: Bearer <token>'"}
TOO_LARGE = {"detail": "request body over 1000000 bytes (limit DUALROTOR_MAX_BODY_BYTES)"}
UNAVAILABLE = {"detail": "the database is not reachable; try again later", "part": "database"}


def _measured_csv(n: int = 1024, rate: float = 1000.0, omega_L: float = 200.0, omega_H: float = 240.0) -> str:
    """A CSV upload the server accepts: ``n`` samples of both speeds and an HP disc probe pair
    whirling at 1X_H with 12 um: the checks' least, 1024 samples and 20 LP revolutions."""
    import math

    rows = ["t [s],omega_L [rad/s],omega_H [rad/s],HP_turbine_disc.x [um],HP_turbine_disc.y [um]"]
    for i in range(n):
        t = i / rate
        rows.append(f"{t:.4f},{omega_L:g},{omega_H:g},{12 * math.cos(omega_H * t):.3f},"
                    f"{12 * math.sin(omega_H * t):.3f}")
    return "\n".join(rows) + "\n"


MEASURED_CSV = _measured_csv()

_SPEEDS = {"time_s": [1.02, 1.05, 1.08], "speed_rad_s": [201.3, 204.6, 207.9], "speed_rpm": [1922.3, 1953.8, 1985.3]}
_KEYPHASOR = {"source": "speed channel",
              "phase_reference": "the keyphasor_L pulses (the speed_L channel integrated between them)"}
BODE = {"id": JOB_ID, "plot": "bode", "channel": "LP_turbine_disc.x", "rotor": "LP", "order": 1.0, "unit": "m",
        "revolutions_per_window": 1, "n_points": 3, **_SPEEDS, "amplitude": [2.41e-05, 2.47e-05, 2.55e-05],
        "amplitude_um_pk_pk": [48.2, 49.4, 51.0], "amplitude_mils_pk_pk": [1.898, 1.945, 2.008],
        "phase_lag_deg": [31.2, 33.0, 35.1],
        "phase_convention": "phase lag [deg, 0-360): the angle, in degrees of the order's own cycle, from the "
                            "keyphasor event to the next positive peak of the order (ADRE / System 1 convention); ...",
        "keyphasor": _KEYPHASOR, "note": None,
        "units": {"time_s": "s", "speed_rad_s": "rad/s", "speed_rpm": "rpm", "amplitude": "m peak",
                  "amplitude_um_pk_pk": "um pk-pk", "amplitude_mils_pk_pk": "mils pk-pk", "phase_lag_deg": "deg"}}
CASCADE = {"id": JOB_ID, "channel": "LP_turbine_disc.x", "station": None, "rotor": "LP", "axis": "hz", "unit": "m",
           "window": "hann", "window_s": 0.5, "n_samples_per_window": 5000, "n_windows": 3, "downsampled": True,
           **_SPEEDS, "frequency_hz": [0.0, 32.0, 64.0], "order": None,
           "amplitude": [[0.0, 2.4e-05, 1.1e-07], [0.0, 2.5e-05, 1.2e-07], [0.0, 2.5e-05, 1.3e-07]],
           "keyphasor": _KEYPHASOR,
           "units": {"time_s": "s", "speed_rad_s": "rad/s", "speed_rpm": "rpm", "frequency_hz": "Hz", "order": "-",
                     "amplitude": "m peak"}}
FULL_CASCADE = {**CASCADE, "channel": None, "station": "LP_turbine_disc", "frequency_hz": [-32.0, 0.0, 32.0],
                "forward_share": [0.97, 0.97, 0.96], "backward_share": [0.03, 0.03, 0.04],
                "units": {**CASCADE["units"], "amplitude": "m whirl radius", "forward_share": "-",
                          "backward_share": "-"}}
CENTERLINE = {"id": JOB_ID, "station": "LP_turbine_disc", "rotor": "LP", "revolutions_per_point": 1, "n_points": 3,
              **_SPEEDS, "x_m": [-4.1e-05, -4.0e-05, -3.9e-05], "y_m": [2.0e-06, 2.2e-06, 2.4e-06],
              "x_um": [-41.0, -40.0, -39.0], "y_um": [2.0, 2.2, 2.4], "x_mils": [-1.614, -1.575, -1.535],
              "y_mils": [0.079, 0.087, 0.094], "gravity": True, "note": None, "keyphasor": _KEYPHASOR,
              "units": {"time_s": "s", "speed_rad_s": "rad/s", "speed_rpm": "rpm", "x_m": "m", "y_m": "m",
                        "x_um": "um", "y_um": "um", "x_mils": "mils", "y_mils": "mils"}}
