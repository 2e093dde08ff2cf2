"""``/sweeps``: one scenario swept over one or two dotted paths; progress per point and the
aggregates of the points finished so far (impact map, waterfall, max displacement)."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Body, Query, Request, Response

from services.store import Store, Sweep
from services import aggregate
from services.retention import delete_sweep
from services.submission import submit_sweep

from .. import examples as ex
from ..common import (API, DELETE_RESPONSES, Limit, Offset, StatusFilter, StoreDep, checked_sweep, deleted, jsonable,
                      page_by_status, scenario_from, settings_of, storage_of, sweep_out)
from ..errors import not_found
from ..schemas import Channel, SweepId, SweepList, SweepOut, SweepRequest
from ..schemas_sweeps import ImpactMapOut, MaxDisplacementOut, WaterfallOut
from .responses import NOT_FOUND

router = APIRouter(prefix="/sweeps", tags=["sweeps"])


def _sweep_or_404(st: Store, sweep_id: str) -> Sweep:
    sweep = st.get_sweep(sweep_id)
    if sweep is None:
        raise not_found("sweep", sweep_id)
    return sweep


@router.post("", status_code=202, response_model=SweepOut, summary="Submit a sweep",
             responses={202: ex.answer({**ex.SWEEP, "status": "queued", "points": []}, "Sweep accepted")})
def submit(st: StoreDep, request: Request, response: Response,
           body: Annotated[SweepRequest, Body(openapi_examples=ex.SWEEP_REQUEST)]) -> dict:
    """Validate the base scenario and every point (each within the service limits), record
    the sweep and queue one simulation per point (points already computed are reused).
    Points appear in `GET /sweeps/{id}` once the sweep is expanded, a moment later."""
    settings = settings_of(request)
    base = scenario_from(body, settings)
    axes, _ = checked_sweep(base, body.axes, settings, ("body",))
    sweep = submit_sweep(st, body.name, base, axes, body.queue, storage_of(body.storage, [base]))
    response.headers["Location"] = f"{API}/sweeps/{sweep.id}"
    return sweep_out(aggregate.sweep_state(st, sweep), with_points=True)


@router.get("", response_model=SweepList, summary="List sweeps", responses={200: ex.answer(ex.SWEEP_LIST)})
def list_sweeps(st: StoreDep, status: StatusFilter = None, limit: Limit = 50, offset: Offset = 0) -> dict:
    """Sweeps, newest first, with their status and point counts (no points)."""
    counts = st.sweep_status_counts() if status is not None else {}

    def status_of(sweep: Sweep) -> str:
        return aggregate.sweep_status(sweep, counts.get(sweep.id, {}))

    def summary(sweep: Sweep) -> dict:
        return sweep_out(aggregate.sweep_state(st, sweep), with_points=False)

    items, total = page_by_status(st.list_sweeps, summary, status_of, status, limit, offset)
    return {"items": items, "total": total, "limit": limit, "offset": offset}


@router.get("/{sweep_id}", response_model=SweepOut, summary="A sweep and its points",
            responses={200: ex.answer(ex.SWEEP), **NOT_FOUND})
def get_sweep(st: StoreDep, sweep_id: SweepId) -> dict:
    """Status, progress and counts of the sweep, and status and job of every point."""
    return sweep_out(aggregate.sweep_state(st, _sweep_or_404(st, sweep_id)), with_points=True)


@router.get("/{sweep_id}/impact-map", response_model=ImpactMapOut, summary="Rub impact force over the sweep",
            responses={200: ex.answer(ex.IMPACT), **NOT_FOUND})
def impact_map(st: StoreDep, sweep_id: SweepId) -> dict:
    """RMS blade-casing force, contact fraction, peak force and rub class per rotor at every
    finished point, with each point's validity warnings; a two-axis sweep also gets them as
    grids (`None` where a point is not done)."""
    sweep = _sweep_or_404(st, sweep_id)
    out = aggregate.impact(st, sweep)
    out.setdefault("grid", None)
    return jsonable({"id": sweep.id, "units": {"rms_force_N": "N", "contact_fraction": "-", "peak_force_N": "N",
                                              "rub_class": "-"},
                     **out})


@router.get("/{sweep_id}/waterfall", response_model=WaterfallOut, summary="Spectra along the sweep",
            responses={200: ex.answer(ex.WATERFALL), **NOT_FOUND})
def waterfall(st: StoreDep, sweep_id: SweepId,
              channel: Annotated[Channel, Query(description="channel name")] = "LP_turbine_disc.x",
              max_frequency_hz: Annotated[float, Query(gt=0.0, le=1e6, description="highest frequency [Hz]")] = 500.0,
              ) -> dict:
    """Amplitude spectra of one channel at every finished point, on one frequency grid."""
    sweep = _sweep_or_404(st, sweep_id)
    out = aggregate.sweep_waterfall(st, sweep, channel, max_frequency_hz)
    out.setdefault("window", None)
    return jsonable({"id": sweep.id, **out})


@router.get("/{sweep_id}/max-displacement", response_model=MaxDisplacementOut, summary="Max displacement per station",
            responses={200: ex.answer(ex.MAX_DISPLACEMENT), **NOT_FOUND})
def max_displacement(st: StoreDep, sweep_id: SweepId,
                     direction: Annotated[Literal["x", "y"], Query(description="x (vertical) or y")] = "x") -> dict:
    """Max |x| (or |y|) of every station at every finished point [m]."""
    sweep = _sweep_or_404(st, sweep_id)
    return jsonable({"id": sweep.id, **aggregate.max_displacements(st, sweep, direction)})


@router.delete("/{sweep_id}", status_code=204, summary="Delete a sweep", response_class=Response,
               responses=DELETE_RESPONSES)
def delete(sweep_id: SweepId) -> Response:
    """Delete a sweep, its points, and the simulations (results, stored arrays) that no other
    sweep or study holds; a running point stays as a plain simulation.  A study's sweep is
    deleted with its study."""
    return deleted("sweep", sweep_id, delete_sweep)
