"""Synchronous linear analysis (``/modes``, ``/campbell``) and ``/compare`` of fingerprints.

The linear analyses run in FastAPI's thread pool (plain ``def`` routes), with BLAS on one
thread (the matrices are small; thread pools only compete on a shared machine), and are
bounded in size so that they answer in seconds: at most DUALROTOR_MAX_LINEAR_ELEMENTS shaft
elements and DUALROTOR_MAX_CAMPBELL_SPEEDS speed points.
"""

from __future__ import annotations

import logging
from typing import Annotated, Any, Callable

import numpy as np
from fastapi import APIRouter, Body, Query, Request

from services.settings import Settings
from services.store import SUCCEEDED
from sim_core.ensemble import PHASE_PERIOD_DEG, circular_difference
from sim_core.blas import single_threaded
from sim_core.linear import campbell as campbell_diagram
from sim_core.linear import modal_analysis
from sim_core.model import build_model
from sim_core.scenario import Scenario
from sim_core.signatures import FINGERPRINT_KEYS

from .. import examples as ex
from ..common import StoreDep, jsonable, job_or_404, scenario_from, settings_of
from ..errors import ApiError, validation_error
from ..schemas import CampbellOut, CampbellRequest, CompareOut, ModesOut, ModesRequest, ScenarioSource
from .responses import NOT_FOUND, NOT_READY

log = logging.getLogger("app")
router = APIRouter(tags=["analysis"])


def _scenario(body: ScenarioSource, settings: Settings) -> Scenario:
    """The request's scenario, within the size bound of synchronous analyses."""
    scenario = scenario_from(body, settings)
    n = scenario.structure.LP.shaft.n_elements + scenario.structure.HP.shaft.n_elements
    if n > settings.max_linear_elements:
        path = ("body", "overrides", "structure.LP.shaft.n_elements") if body.preset is not None else \
            ("body", "scenario", "structure", "LP", "shaft", "n_elements")
        raise validation_error([(path, f"LP + HP shaft elements = {n}; must be <= {settings.max_linear_elements} "
                                 "for a synchronous analysis (limit DUALROTOR_MAX_LINEAR_ELEMENTS)",
                                 "limit_exceeded")])
    return scenario


def _analyse(what: str, scenario: Scenario, run: Callable[[Any], Any]) -> dict[str, Any]:
    """Build the model and run ``run(model)``.  A scenario the model or its linear algebra
    cannot handle (a singular matrix, an underflowing element length, a static equilibrium
    that does not converge) is answered 422 with the reason, not as a server error."""
    try:
        with single_threaded(), np.errstate(all="ignore"):
            return jsonable(run(build_model(scenario)).to_dict())
    except (np.linalg.LinAlgError, ValueError, ArithmeticError, RuntimeError) as exc:
        # RuntimeError: sim_core's "did not converge"
        log.warning("%s analysis refused: %s: %s", what, type(exc).__name__, exc)
        raise validation_error([(("body",), f"the {what} analysis failed for this scenario: "
                                 f"{type(exc).__name__}: {exc}", "analysis_failed")]) from None


@router.post("/modes", response_model=ModesOut, summary="Damped natural frequencies",
             responses={200: ex.answer(ex.MODES)})
def modes(request: Request, body: Annotated[ModesRequest, Body(openapi_examples=ex.MODES_REQUEST)]) -> dict:
    """Damped natural frequencies, damping ratios, whirl and energy shares of the linearised
    system at the scenario's speeds (synchronous: the answer is the analysis)."""
    scenario = _scenario(body, settings_of(request))
    return _analyse("modal", scenario, lambda model: modal_analysis(model, n_modes=body.n_modes))


@router.post("/campbell", response_model=CampbellOut, summary="Campbell diagram and critical speeds",
             responses={200: ex.answer(ex.CAMPBELL)})
def campbell(request: Request, body: Annotated[CampbellRequest, Body(openapi_examples=ex.CAMPBELL_REQUEST)]) -> dict:
    """Natural frequencies along omega_H = eta omega_L from 0 to `max_speed`, the 1X lines of
    both rotors and the critical speeds where modes cross them (synchronous)."""
    settings = settings_of(request)
    if body.n_speeds > settings.max_campbell_speeds:
        raise validation_error([(("body", "n_speeds"), f"must be <= {settings.max_campbell_speeds} "
                                 "(limit DUALROTOR_MAX_CAMPBELL_SPEEDS)", "limit_exceeded")])
    scenario = _scenario(body, settings)
    return _analyse("Campbell", scenario, lambda model: campbell_diagram(
        model, eta=body.eta, max_speed=body.max_speed, n_speeds=body.n_speeds, n_modes=body.n_modes))


def _differs(values: list[Any], rtol: float, atol: float, period: float | None = None) -> bool:
    """Beyond ``atol + rtol * max|value|``; angles of ``period`` (phase lags, 360 deg) by their
    difference modulo the period, against ``atol + rtol * period / 2`` (359 and 1 deg are 2 apart)."""
    numbers = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if len(numbers) != len(values):             # strings or None: differ unless all equal
        return len({repr(v) for v in values}) > 1
    if period is not None:
        spread = max(abs(circular_difference(a, b, period)) for a in numbers for b in numbers)
        return spread > atol + rtol * 0.5 * period
    low, high = min(numbers), max(numbers)
    return high - low > atol + rtol * max(abs(low), abs(high))


@router.get("/compare", response_model=CompareOut, summary="Fingerprints side by side",
            responses={200: ex.answer(ex.COMPARE), **NOT_FOUND, **NOT_READY})
def compare(st: StoreDep, request: Request,
            ids: Annotated[str, Query(min_length=1, max_length=5000, description="comma-separated simulation or measurement ids",
                                      examples=[f"{ex.JOB_ID},{'9' * 32}"])],
            rtol: Annotated[float, Query(ge=0.0, le=1e3, description="relative tolerance of 'differs' [-]")] = 0.01,
            atol: Annotated[float, Query(ge=0.0, le=1e9, description="absolute tolerance of 'differs' "
                                         "(in each key's unit)")] = 1e-12) -> dict:
    """Every fingerprint key of the given results with its unit, the values side by side, and
    whether they differ (beyond `atol + rtol * max|value|`; phase lags [deg] by their difference
    modulo 360 deg, beyond `atol + rtol * 180`); `differing` lists those keys."""
    wanted = list(dict.fromkeys(i.strip() for i in ids.split(",") if i.strip()))
    settings = settings_of(request)
    if not wanted or len(wanted) > settings.max_compare_ids:
        raise validation_error([(("query", "ids"), f"give 1 to {settings.max_compare_ids} ids "
                                 "(limit DUALROTOR_MAX_COMPARE_IDS)", "value_error")])
    names, kinds, fingerprints = [], [], st.fingerprints(wanted)
    for i in wanted:
        # a measurement compares like a result: the same fingerprint code made its fingerprint
        measured = None if i in fingerprints or st.get_job(i) else st.get_measurement(i, with_arrays=False)
        if measured is not None:
            names.append(measured.name)
            kinds.append("measurement")
            fingerprints[i] = measured.fingerprint
            continue
        job = job_or_404(st, i)
        if job.status != SUCCEEDED:
            raise ApiError(409, f"simulation {job.id} is {job.status}; it cannot be compared yet",
                           status=job.status, progress=job.progress, error=job.error)
        names.append(job.name)
        kinds.append("simulation")
    keys = []
    for key, (unit, description) in FINGERPRINT_KEYS.items():
        values = [jsonable(fingerprints.get(i, {}).get(key)) for i in wanted]
        keys.append({"key": key, "unit": unit, "description": description, "values": values,
                     "differs": len(values) > 1 and _differs(values, rtol, atol,
                                                             PHASE_PERIOD_DEG if unit == "deg" else None)})
    return {"ids": wanted, "names": names, "kinds": kinds, "rtol": rtol, "atol": atol, "keys": keys,
            "differing": [k["key"] for k in keys if k["differs"]]}

