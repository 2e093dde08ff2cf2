"""``/presets``: the named scenarios, each as a full scenario."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path

from sim_core.presets import PRESETS

from .. import examples as ex
from ..common import preset_or_404
from ..schemas import PresetList, PresetOut
from .responses import NOT_FOUND

router = APIRouter(prefix="/presets", tags=["presets"])


def _summary(name: str) -> dict:
    description, overrides = PRESETS[name]
    return {"name": name, "description": description, "overrides": dict(overrides)}


@router.get("", response_model=PresetList, summary="List the presets", responses={200: ex.answer(ex.PRESET_LIST)})
def list_presets() -> dict:
    """The presets (`paper`, `loose`, `rub`, `loose_rub`), each as its changes of `paper`."""
    return {"items": [_summary(name) for name in PRESETS]}


@router.get("/{name}", response_model=PresetOut, summary="A preset's full scenario",
            responses={200: ex.answer(ex.PRESET), **NOT_FOUND})
def get_preset(name: Annotated[str, Path(description="preset name", examples=["rub"])]) -> dict:
    """The full scenario of a preset, every default filled in: a starting point for
    `{"scenario": ...}` requests."""
    scenario = preset_or_404(name)
    return {**_summary(name), "scenario": scenario}
