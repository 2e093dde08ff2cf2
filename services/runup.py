"""A measured run-up's simulated twin: a diagnosis candidate's scenario (its faults and
imbalance) driven through the measured speed profile, submitted as an ordinary job, so its
Bode and polar overlay the measurement's (issue 17, "Measured run-ups"; docs/diagnosis.md).

The profile is a ``table`` (docs/model.md section 17) resampled from the record's speed
channels, or from its keyphasor events when it has none, at most ``MAX_PROFILE_POINTS``
knots over the record's span, its time counted from the first sample.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim_core.scenario import MAX_PROFILE_POINTS, Scenario, ScenarioError, parse_scenario
from sim_core.signatures.runup import keyphasor_channel, keyphasor_inputs, rotor_keyphasor, speed_channel

from .diagnosis import diagnosis_state
from .measurements import record_of
from .settings import Settings
from .store import Diagnosis, Job, Measurement, Store
from .submission import limit_errors, submit_simulation


#: the path of a ScenarioError that the measured record caused (its speeds, span or sample rate
#: broke a profile rule or a service limit): the API places it at the measurement, whose record
#: is what a user can correct, not at the diagnosis or candidate of the request
MEASURED = "measurement"


class RunupRefused(Exception):
    """The measurement or diagnosis cannot give a simulated run-up (yet): a conflict, not a bad request."""


def measured_profile(record: Any) -> dict[str, Any]:
    """``operating.profile`` table of a varying-speed record: knots evenly over its span [s],
    each rotor's speed [rad/s] interpolated from its speed channel or, without one, from the
    mean speed between consecutive keyphasor events (placed at their mid-times)."""
    t = np.asarray(record.t, float)
    span = float(t[-1] - t[0])
    knots = np.linspace(0.0, span, min(MAX_PROFILE_POINTS, t.size))
    speeds = {}
    for rotor in ("L", "H"):
        if speed_channel(rotor) in record.channels:
            speeds[rotor] = np.interp(knots, t - t[0], np.asarray(record.channels[speed_channel(rotor)], float))
            continue
        events = rotor_keyphasor(record, rotor).events - t[0]     # ValueError "rotor: ..." without a keyphasor
        middles = 0.5 * (events[1:] + events[:-1])
        speeds[rotor] = np.interp(knots, middles, 2.0 * np.pi / np.diff(events))
    return {"kind": "table", "t": knots.tolist(), "omega_L": speeds["L"].tolist(), "omega_H": speeds["H"].tolist()}


def runup_scenario(candidate: dict[str, Any], record: Any, name: str, settings: Settings) -> Scenario:
    """``candidate`` (a scenario dict) with the speeds of ``record``'s run-up over its whole
    span (``discard`` 0: the simulated time axis is the measured one) and, when the service
    limits allow, its sample rate.  ScenarioError at :data:`MEASURED` when the record's speeds,
    span or sample rate break a rule of the scenario or a service limit (:func:`measured_errors`)."""
    profile = measured_profile(record)
    data = {**candidate, "name": name[:200]}
    data["operating"] = {"omega_L": profile["omega_L"][0], "omega_H": profile["omega_H"][0], "profile": profile}
    simulation = dict(candidate["simulation"], duration=profile["t"][-1], discard=0.0)
    measured_rate = dict(simulation, sample_rate=float(record.sample_rate))
    try:
        scenario = parse_scenario(dict(data, simulation=measured_rate))
        if limit_errors(scenario, settings):
            scenario = parse_scenario(dict(data, simulation=simulation))    # the candidate's own rate
        errors = limit_errors(scenario, settings)
        if errors:
            raise ScenarioError(errors)
    except ScenarioError as exc:
        raise measured_errors(exc.errors, profile, record) from None
    return scenario


def measured_errors(errors: list[tuple[str, str]], profile: dict[str, Any], record: Any) -> ScenarioError:
    """The run-up scenario's errors as the record's: each names the scenario field and rule it
    broke, and what of the record made that field (a rotor's speed channel, or its keyphasor
    events, with the record time of the offending knot; else its span and sample rate)."""
    out = []
    for path, message in errors:
        parts = path.split(".")
        rotor = next((p[-1] for p in parts if p in ("omega_L", "omega_H")), None)
        if rotor is None:
            # a service limit (its message names the DUALROTOR_ setting), or the sampling rule
            cause = (f"the record's span ({profile['t'][-1]:.6g} s) and sample rate ({record.sample_rate:g} Hz) "
                     f"give {path}")
            remedy = ("upload a shorter part of the run-up" if "DUALROTOR_" in message
                      else "upload the record sampled faster")
        else:
            source = (f"its speed channel {speed_channel(rotor)} [rad/s]" if speed_channel(rotor) in record.channels
                      else f"its {keyphasor_channel(rotor)} events")
            knot = int(parts[-1]) if parts[-1].isdigit() else 0
            cause = (f"the measured speed of rotor {rotor} ({source}) at t = {profile['t'][knot]:.6g} s from the "
                     f"record's start gives {path}")
            remedy = f"correct {source} and upload the record again"
        out.append((MEASURED, f"{cause}: {message}; the simulated run-up follows the measured speeds: {remedy}"))
    return ScenarioError(out)


def ranked_candidate(store: Store, diagnosis: Diagnosis, rank: int) -> dict[str, Any]:
    """The ranked entry ``rank`` (1 = best) of a diagnosis's final ranking.  RunupRefused
    while the ranking is not final; ScenarioError at ``candidate`` beyond the ranked ones."""
    state = diagnosis_state(store, diagnosis)
    ranking = (state.get("ranking") or {}).get("ranking") or []
    if state["status"] != "succeeded" or not ranking:
        raise RunupRefused(f"diagnosis {diagnosis.id} has no finished ranking (its status is {state['status']})")
    if rank > len(ranking):
        raise ScenarioError([("candidate", f"the diagnosis ranks {len(ranking)} candidate(s); must be <= "
                                           f"{len(ranking)}")])
    return ranking[rank - 1]


def submit_runup_simulation(store: Store, settings: Settings, measurement: Measurement, diagnosis: Diagnosis,
                            rank: int = 1) -> tuple[Job, bool]:
    """The job simulating the diagnosis candidate ``rank`` through ``measurement``'s run-up
    (an existing job when this scenario was submitted before).  The diagnosis may be of
    another, constant-speed measurement of the same machine.  RunupRefused for a
    constant-speed measurement or an unfinished ranking; ScenarioError for the rest."""
    if measurement.source.get("speed") != "varying":
        raise RunupRefused(f"measurement {measurement.id} is a constant-speed record; a simulated run-up "
                           "follows a varying-speed one (upload it with speed=varying)")
    entry = ranked_candidate(store, diagnosis, rank)
    job = store.get_job(entry["job_id"])
    if job is None:
        raise RunupRefused(f"the job {entry['job_id']} of candidate {rank} is gone (deleted)")
    names = [n for rotor in ("L", "H") for n in keyphasor_inputs(measurement.channels, rotor)]
    record = record_of(measurement, names)
    try:
        scenario = runup_scenario(job.scenario, record, f"run-up of {measurement.name} as {entry['label']}", settings)
    except ScenarioError:
        raise
    except ValueError as exc:         # a rotor without speed channel or keyphasor events
        raise RunupRefused(f"measurement {measurement.id}: {exc}") from None
    return submit_simulation(store, scenario)
