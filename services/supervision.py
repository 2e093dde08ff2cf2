"""What ``dualrotor serve`` knows about the worker it supervises, for the health route (the
launcher sits above the API, so it writes here and the API reads; both run in one process)."""

from __future__ import annotations

import threading
import time
from dataclasses import asdict, dataclass

#: the environment variable by which ``serve`` names itself to the worker it starts
SUPERVISOR_ENV = "DUALROTOR_SUPERVISOR_PID"


@dataclass
class WorkerSupervision:
    pid: int | None = None
    running: bool = False
    restarts: int = 0
    last_exit_code: int | None = None
    last_exit_at: float | None = None      # Unix time [s]
    next_start_in_s: float | None = None   # backoff before the next start [s]


_state: WorkerSupervision | None = None
_lock = threading.Lock()


def update(**values) -> None:
    global _state
    with _lock:
        _state = WorkerSupervision(**{**asdict(_state or WorkerSupervision()), **values})


def snapshot() -> dict | None:
    """The supervised worker's state, or None when this process supervises none."""
    with _lock:
        if _state is None:
            return None
        out = asdict(_state)
    if out["last_exit_at"] is not None:
        out["last_exit_s_ago"] = round(time.time() - out.pop("last_exit_at"), 1)
    else:
        out.pop("last_exit_at")
    return out
