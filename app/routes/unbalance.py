"""``POST /unbalance-response``: the linear unbalance response (Bode data), synchronous like
``/modes`` and ``/campbell`` (same size bound, same refusal of scenarios the linear algebra
cannot handle), computed by :mod:`sim_core.unbalance`."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from fastapi import APIRouter, Body, Depends, Request
from pydantic import BaseModel, Field

from sim_core.unbalance import OMEGA_L_ZERO, PHASE_CONVENTION, speed_ratio, unbalance_response

from .. import examples as ex
from ..auth import require_token
from ..common import API, settings_of
from ..errors import validation_error
from ..schemas import ScenarioSource, Station
from .analysis import _analyse, _scenario
from .responses import COMMON

router = APIRouter(prefix=API, tags=["analysis"], dependencies=[Depends(require_token)], responses=COMMON)

#: speed points of one answer (each is two 160-DOF complex solves for the paper rotor)
MAX_POINTS = 1000


class UnbalanceRequest(ScenarioSource):
    min_speed: float = Field(10.0, ge=0.0, le=5000.0, description="lowest LP speed omega_L [rad/s]")
    max_speed: float = Field(600.0, gt=0.0, le=5000.0, description="highest LP speed omega_L [rad/s]; "
                             "omega_H = eta omega_L with eta = omega_H / omega_L of the scenario's operating point")
    points: int = Field(120, ge=2, le=MAX_POINTS, description="speed points from min_speed to max_speed [-]")
    stations: list[Station] | None = Field(
        None, min_length=1, max_length=12,
        description="probe stations, each read in x and y (default: all twelve stations of a result)")


class UnbalanceSeries(BaseModel):
    channel: str = Field(..., description="probe channel '{station}.{x|y}'")
    rotor: str = Field(..., description="exciting rotor, 'LP' or 'HP': the response to its imbalance, "
                                        "synchronous with its speed and phased against its keyphasor")
    order: int = Field(..., description="order of the exciting rotor's speed (1: synchronous) [-]")
    amplitude_m_peak: list[float] = Field(..., description="amplitude per speed point [m peak]")
    amplitude_um_pk_pk: list[float] = Field(..., description="the same amplitude [um pk-pk]")
    phase_lag_deg: list[float] = Field(..., description="phase lag per speed point [deg, 0-360), see phase_convention")


class UnbalanceResponseOut(BaseModel):
    eta: float = Field(..., description="speed ratio omega_H / omega_L along the sweep [-]")
    omega_L_rad_s: list[float] = Field(..., description="LP speed per point [rad/s]")
    omega_H_rad_s: list[float] = Field(..., description="HP speed per point [rad/s]")
    omega_L_rpm: list[float] = Field(..., description="LP speed per point [rpm]")
    omega_H_rpm: list[float] = Field(..., description="HP speed per point [rpm]")
    phase_convention: str
    series: list[UnbalanceSeries]


REQUEST_EXAMPLES = ex.examples(
    paper=("Bode data of the paper rotor through its first forward critical, at the turbine discs",
           {"preset": "paper", "min_speed": 150, "max_speed": 400, "points": 26,
            "stations": ["LP_turbine_disc", "HP_turbine_disc"]}),
    counter=("Counter-rotating HP spool at -1.5 x, all stations",
             {"preset": "paper", "overrides": {"operating.eta": -1.5}, "max_speed": 500, "points": 50}),
)
ANSWER = {"eta": 1.2, "omega_L_rad_s": [150.0, 270.0, 400.0], "omega_H_rad_s": [180.0, 324.0, 480.0],
          "omega_L_rpm": [1432.4, 2578.3, 3819.7], "omega_H_rpm": [1718.9, 3094.0, 4583.7],
          "phase_convention": PHASE_CONVENTION,
          "series": [{"channel": "LP_turbine_disc.x", "rotor": "LP", "order": 1,
                      "amplitude_m_peak": [1.05e-06, 4.1e-05, 3.53e-06], "amplitude_um_pk_pk": [2.1, 82.09, 7.07],
                      "phase_lag_deg": [2.3, 93.4, 175.5]}]}


@router.post("/unbalance-response", response_model=UnbalanceResponseOut, summary="Linear unbalance response (Bode)",
             responses={200: ex.answer(ANSWER)})
def unbalance(request: Request, body: Annotated[UnbalanceRequest, Body(openapi_examples=REQUEST_EXAMPLES)]) -> dict:
    """Steady response of the linearised model (the bearings linearised as for `/modes`) to
    the LP imbalance at omega_L and the HP imbalance at omega_H = eta omega_L, from
    `min_speed` to `max_speed`: per probe channel and exciting rotor, the amplitude (m peak
    and um pk-pk) and the phase lag in the keyphasor convention of the condition-monitoring
    tools (synchronous; the quasi-static reference of a slow run-up)."""
    if body.min_speed >= body.max_speed:
        raise validation_error([(("body", "min_speed"), f"must be below max_speed ({body.max_speed:g} rad/s)",
                                 "value_error")])
    scenario = _scenario(body, settings_of(request))
    if scenario.operating.omega_L == 0.0:
        path = ("body", "overrides", "operating.omega_L") if body.preset is not None else \
            ("body", "scenario", "operating", "omega_L")
        raise validation_error([(path, OMEGA_L_ZERO, "value_error")])
    speeds = np.linspace(body.min_speed, body.max_speed, body.points)
    return _analyse("unbalance response", scenario, lambda model: unbalance_response(
        model, speeds, speed_ratio(model), stations=body.stations))
