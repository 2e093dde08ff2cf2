"""``/stations``: the stations a result reports, named once by the model."""

from __future__ import annotations

from fastapi import APIRouter

from sim_core.stations import STATION_KINDS

from .. import examples as ex
from ..schemas import StationList

router = APIRouter(prefix="/stations", tags=["presets"])


@router.get("", response_model=StationList, summary="List the output stations",
            responses={200: ex.answer(ex.STATION_LIST)})
def list_stations() -> dict:
    """Every station of a result, in channel order, with its kind (`disc`, `bearing_ring`,
    `pedestal`, `casing`) and its two displacement channels [m] (x vertical, y lateral)."""
    return {"items": [{"name": name, "kind": kind, "channels": [f"{name}.x", f"{name}.y"]}
                      for name, kind in STATION_KINDS.items()]}
