"""``/studies``: a named batch of simulations and sweeps for the batch queue."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, Request, Response

from services.settings import Settings
from sim_core.scenario import Scenario
from services.store import Study
from services import aggregate
from services.retention import delete_study
from services.submission import submit_study

from .. import examples as ex
from ..common import (API, DELETE_RESPONSES, Limit, Offset, StatusFilter, StoreDep, checked_sweep, deleted,
                      page_by_status, scenario_from, settings_of, storage_of, study_out)
from ..errors import not_found, validation_error
from ..schemas import StudyId, StudyList, StudyOut, StudyRequest, StudySweep
from .responses import NOT_FOUND

router = APIRouter(prefix="/studies", tags=["studies"])


def _items(body: StudyRequest, settings: Settings) -> tuple[list[dict[str, Any]], list[Scenario]]:
    """Validated items as the worker takes them, and their scenarios (sweeps: the base)."""
    items, n, scenarios = [], 0, []
    for i, item in enumerate(body.items):
        loc = ("body", "items", i)
        scenario = scenario_from(item, settings, loc)
        scenarios.append(scenario)
        if isinstance(item, StudySweep):
            axes, points = checked_sweep(scenario, item.axes, settings, loc)
            n += points
            name = item.name or f"{body.name[:180]} #{i}"      # a name that fits the store's 200 characters
            items.append({"kind": "sweep", "name": name, "base": scenario.model_dump(mode="json"), "axes": axes})
        else:
            n += 1
            items.append({"kind": "simulation", "scenario": scenario.model_dump(mode="json")})
        if n > settings.max_study_items:
            raise validation_error([(("body", "items"), f"{n} simulations or more; must be <= "
                                     f"{settings.max_study_items} (limit DUALROTOR_MAX_STUDY_ITEMS)",
                                     "limit_exceeded")])
    return items, scenarios


@router.post("", status_code=202, response_model=StudyOut, summary="Submit a study",
             responses={202: ex.answer({**ex.STUDY, "status": "queued", "n_jobs": 0, "jobs": [], "sweeps": [],
                                        "flagged": {}}, "Study accepted")})
def submit(st: StoreDep, request: Request, response: Response,
           body: Annotated[StudyRequest, Body(openapi_examples=ex.STUDY_REQUEST)]) -> dict:
    """Validate every item (each scenario and sweep point within the service limits, all of
    them together within DUALROTOR_MAX_STUDY_ITEMS), record the study and queue it on the
    batch queue, where interactive work goes first."""
    items, scenarios = _items(body, settings_of(request))
    study = submit_study(st, body.name, items, storage_of(body.storage, scenarios))
    response.headers["Location"] = f"{API}/studies/{study.id}"
    return study_out(aggregate.study_state(st, study), with_jobs=True)


@router.get("", response_model=StudyList, summary="List studies", responses={200: ex.answer(ex.STUDY_LIST)})
def list_studies(st: StoreDep, status: StatusFilter = None, limit: Limit = 50, offset: Offset = 0) -> dict:
    """Studies, newest first, with their status and job counts."""

    counts = st.study_status_counts() if status is not None else {}

    def status_of(study: Study) -> str:
        return aggregate.study_status(study, counts.get(study.id, {}))

    items, total = page_by_status(st.list_studies, lambda s: study_out(aggregate.study_state(st, s), with_jobs=False),
                                  status_of, status, limit, offset)
    return {"items": items, "total": total, "limit": limit, "offset": offset}


@router.get("/{study_id}", response_model=StudyOut, summary="A study",
            responses={200: ex.answer(ex.STUDY), **NOT_FOUND})
def get_study(st: StoreDep, study_id: StudyId) -> dict:
    """Status, progress and counts over every job of the study, its sweeps and its jobs."""

    study = st.get_study(study_id)
    if study is None:
        raise not_found("study", study_id)
    return study_out(aggregate.study_state(st, study), with_jobs=True)


@router.delete("/{study_id}", status_code=204, summary="Delete a study", response_class=Response,
               responses=DELETE_RESPONSES)
def delete(study_id: StudyId) -> Response:
    """Delete a study, its sweeps and the simulations (results, stored arrays) that nothing
    else holds; running ones stay as plain simulations.  A diagnosis' library is not deleted."""
    return deleted("study", study_id, delete_study)
