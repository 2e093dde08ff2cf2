"""JSON-safe copies of numerics: numpy scalars and arrays to Python, NaN and Infinity to None.

Used by the signature records and by the API's answers.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import Any, Mapping

import numpy as np


def jsonable(value: Any) -> Any:
    """JSON-safe copy: signature objects to dicts, numpy scalars and arrays to Python, NaN
    and Infinity to None (the API's answers use it too)."""
    if isinstance(value, JsonRecord):
        return value.to_dict()
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            return jsonable(value.tolist())
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return finite_or_none(value)
    return value


def finite_or_none(value: Any) -> float | None:
    """A finite float, or None for None/NaN/inf."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


class JsonRecord:
    """Mixin for result dataclasses: ``to_dict()`` gives their JSON-safe form."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-safe dict (arrays as lists, NaN as None)."""
        return {f.name: jsonable(getattr(self, f.name)) for f in fields(self)}
