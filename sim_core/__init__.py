"""The numerics of dualrotor: scenario -> model -> integrator -> result -> signatures."""

from __future__ import annotations

import functools
import hashlib
import pathlib

VERSION = "0.1.0"
#: modules that read results but never shape a stored result (the diagnosis library)
_NOT_IN_RESULTS = frozenset({"diagnosis.py", "diagnosis_driver.py"})


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """Release plus a hash of the numerics' sources: part of every result's cache key, so a
    changed model or integrator never serves a result computed by the old one."""
    digest = hashlib.sha256()
    for path in sorted(pathlib.Path(__file__).parent.glob("*.py")):
        if path.name in _NOT_IN_RESULTS:
            continue
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return f"{VERSION}+{digest.hexdigest()[:12]}"
