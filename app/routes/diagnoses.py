"""``/diagnoses``: rank fault hypotheses simulated at a measurement's operating point.

A POST records the diagnosis and queues its first calibration run (:mod:`services.diagnosis`);
the worker's ``diagnose`` task advances it and stores the ranking as the library runs, so the
GETs only read the stored state.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Query, Request, Response

from services.diagnosis import diagnosis_state, submit_diagnosis as submit
from services.runup import RunupRefused, submit_runup_simulation
from services.store import Diagnosis
from services.submission import limit_errors
from sim_core import diagnosis as dg
from sim_core.scenario import ScenarioError, parse_scenario

from ..common import API, Limit, Offset, StoreDep, job_out, jsonable, settings_of, utc
from ..errors import ApiError, not_found, validation_error
from ..schemas import SubmittedJob
from ..schemas_diagnosis import (DiagnosisId, DiagnosisList, DiagnosisOut, DiagnosisRequest, MeasurementId,
                                RunupSimulationRequest)
from .measurements import measured_station, measurement_or_404, spectral_channel
from .responses import NOT_FOUND, RUNUP_CONFLICT

router = APIRouter(tags=["diagnosis"])


def diagnosis_links(did: str) -> dict[str, str]:
    return {"self": f"{API}/diagnoses/{did}"}


def diagnosis_out(st, d: Diagnosis) -> dict[str, Any]:
    state = diagnosis_state(st, d)
    measurement = st.get_measurement(d.measurement_id, with_arrays=False)
    overlay = None
    ranking = state.get("ranking")
    if ranking and ranking.get("ranking"):
        for entry in ranking["ranking"]:
            if entry.get("job_id"):
                sim = f"{API}/simulations/{entry['job_id']}"
                entry["links"] = {"result": f"{sim}/result", "orbit": f"{sim}/orbit", "spectrum": f"{sim}/spectrum"}
        ranking["ranking"] = ranking["ranking"][:state.get("top", 5)]
        for key in ("best", "runner_up"):
            if ranking.get(key) and ranking[key].get("job_id"):
                sim = f"{API}/simulations/{ranking[key]['job_id']}"
                ranking[key]["links"] = {"result": f"{sim}/result", "orbit": f"{sim}/orbit",
                                         "spectrum": f"{sim}/spectrum"}
        best = ranking.get("best") or {}
        station = measured_station(measurement, None)
        channel = spectral_channel(measurement, f"{station}.x")
        mbase = f"{API}/measurements/{d.measurement_id}"
        overlay = {"station": station, "channel": channel,
                   "measured": {"orbit": f"{mbase}/orbit?station={station}",
                                "spectrum": f"{mbase}/spectrum?channel={channel}"}}
        if best.get("job_id"):
            sim = f"{API}/simulations/{best['job_id']}"
            overlay["best"] = {"job_id": best["job_id"], "label": best["label"],
                               "orbit": f"{sim}/orbit?station={station}",
                               "spectrum": f"{sim}/spectrum?channel={channel}"}
    state.pop("top", None)
    state.update(created_at=utc(d.created_at), updated_at=utc(d.updated_at), overlay=overlay,
                 links=dict(diagnosis_links(d.id), measurement=f"{API}/measurements/{d.measurement_id}",
                            **({"study": f"{API}/studies/{d.study_id}"} if d.study_id else {})))
    state.setdefault("failed_hypotheses", [])
    return jsonable(state)


SIMULATION_KEYS = ("duration", "discard", "sample_rate")


def _diagnosis_loc(path: str) -> tuple[str | int, ...]:
    head, _, rest = path.partition(".")
    if head == "grid":
        return ("body", "grid", *rest.split(".")) if rest else ("body", "grid")
    if head == "simulation":
        return ("body", "simulation", rest) if rest else ("body", "simulation")
    if head == "channels":
        return ("body", "measurement_id")
    return ("body",)


@router.post("/diagnoses", status_code=202, response_model=DiagnosisOut, summary="Diagnose a measurement",
             responses={**NOT_FOUND, 422: {"description": "Invalid grid or simulation settings"}})
def submit_diagnosis(st: StoreDep, request: Request, response: Response,
                     body: Annotated[DiagnosisRequest, Body(openapi_examples={"small": {
                         "summary": "a small library", "value": {"measurement_id": "5e1d" * 8, "grid": {
                             "loose": {"k_p1_ratio": [0.0, 0.1], "delta_1": [3e-5, 5e-5]},
                             "rub": {"gap": [1.2e-5, 2e-5, 3e-5]}}}}})]) -> dict:
    """Fit the imbalance to the measured 1X lines (healthy runs on the batch queue), then
    simulate the hypothesis library at the measured speeds as a study on the batch queue
    (equal scenarios are cached jobs).  Poll the diagnosis: its ranking fills in as the
    library runs."""
    measurement = measurement_or_404(st, body.measurement_id, with_arrays=False)
    if measurement.source.get("speed") == "varying":
        raise validation_error([(("body", "measurement_id"), "a varying-speed measurement (a run-up or coast-down) has "
                                 "no single operating point to simulate; upload it with speed=constant (its longest "
                                 "constant-speed segment) to diagnose it", "value_error")])
    unknown = sorted(set(body.simulation or {}) - set(SIMULATION_KEYS))
    if unknown:
        raise validation_error([(("body", "simulation", k), f"unknown setting (known: {', '.join(SIMULATION_KEYS)})",
                                 "extra_forbidden") for k in unknown])
    try:
        grid = dg.parse_grid(body.grid)
        base = parse_scenario(dg.base_scenario(measurement.omega_L, measurement.omega_H, body.simulation))
        limits = limit_errors(base, settings_of(request), prefix="simulation")
        if limits:
            raise validation_error([(("body", "simulation"), m, "limit_exceeded") for _, m in limits])
        n = len(dg.hypotheses(grid)) + dg.CALIBRATION_RUNS
        if n > settings_of(request).max_study_items:
            raise validation_error([(("body", "grid"), f"{n} simulations; must be <= "
                                     f"{settings_of(request).max_study_items} (limit DUALROTOR_MAX_STUDY_ITEMS)",
                                     "limit_exceeded")])
        d = submit(st, measurement, grid, body.simulation)
    except ScenarioError as exc:
        raise validation_error([(_diagnosis_loc(p), m, "value_error") for p, m in exc.errors]) from None
    response.headers["Location"] = f"{API}/diagnoses/{d.id}"
    return diagnosis_out(st, d)


@router.get("/diagnoses", response_model=DiagnosisList, summary="List diagnoses")
def list_diagnoses(st: StoreDep, limit: Limit = 50, offset: Offset = 0,
                   measurement_id: Annotated[str | None, Query(max_length=64)] = None) -> dict:
    rows, total = st.list_diagnoses(limit, offset, measurement_id)
    return {"items": [diagnosis_out(st, d) for d in rows], "total": total, "limit": limit, "offset": offset}


@router.get("/diagnoses/{diagnosis_id}", response_model=DiagnosisOut, summary="A diagnosis", responses=NOT_FOUND)
def get_diagnosis(st: StoreDep, diagnosis_id: DiagnosisId) -> dict:
    """Status and progress; once the library runs, the ranking of the finished hypotheses:
    family, parameters, distance, confidence, whether the best two families can be told
    apart, the deciding features, the recovered severity, and overlay URLs (measured and
    best-matching simulated orbit and spectrum)."""
    d = st.get_diagnosis(diagnosis_id)
    if d is None:
        raise not_found("diagnosis", diagnosis_id)
    return diagnosis_out(st, d)


@router.post("/measurements/{measurement_id}/runup-simulation", status_code=202, response_model=SubmittedJob,
             summary="Simulate a diagnosis candidate through a measured run-up",
             responses={**NOT_FOUND, **RUNUP_CONFLICT,
                        422: {"description": "Invalid body field (at the field), or the measured speeds, span or "
                                             "sample rate break a profile rule or a service limit (at "
                                             "path.measurement_id, naming the record's channel and the rule)"}})
def submit_runup_simulation_of(st: StoreDep, request: Request, response: Response, measurement_id: MeasurementId,
                               body: RunupSimulationRequest) -> dict:
    """The candidate's scenario (faults and imbalance kept) driven through this measurement's
    speeds (a `table` profile from its speed channels, else its keyphasor events; at most
    1000 knots over the record, `discard` 0, its sample rate when the limits allow) as an
    ordinary simulation job; the scenario comes back with the job.  The diagnosis may be of
    another (constant-speed) measurement of the same machine.  Overlay the job's `/bode` and
    `/polar` on the measurement's."""
    measurement = measurement_or_404(st, measurement_id)
    d = st.get_diagnosis(body.diagnosis_id)
    if d is None:
        raise not_found("diagnosis", body.diagnosis_id)
    try:
        job, created = submit_runup_simulation(st, settings_of(request), measurement, d, body.candidate)
    except RunupRefused as exc:
        raise ApiError(409, str(exc)) from None
    except ScenarioError as exc:
        # a rank beyond the ranking is the body's candidate; the rest the measured record made
        # (services.runup.MEASURED): the measurement named by the path is what to correct
        raise validation_error([(("body", "candidate") if p == "candidate" else ("path", "measurement_id"), m,
                                 "value_error") for p, m in exc.errors]) from None
    response.headers["Location"] = f"{API}/simulations/{job.id}"
    return {**job_out(job, detail=True), "cached": not created}
