"""A worker started by ``dualrotor serve`` ends with it, however ``serve`` ends.

``serve`` names itself in ``DUALROTOR_SUPERVISOR_PID``.  The worker's main process asks the
kernel for SIGTERM (a warm shutdown) when its parent dies (``PR_SET_PDEATHSIG``, Linux), and a
watchdog thread also polls the parent pid (any system; and it escalates: a cold shutdown after
:data:`GRACE_S`, then SIGKILL of the process group).  Pool processes get SIGKILL when the main
process dies, so a lost main process leaves no orphan running (and heart-beating) a job.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import logging
import os
import signal
import sys
import threading
import time

from services.supervision import SUPERVISOR_ENV

log = logging.getLogger(__name__)

#: seconds between looks at the parent pid, and from warm to cold shutdown to SIGKILL
POLL_S = 0.5
GRACE_S = 3.0
_PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int) -> bool:
    """Have the kernel send ``sig`` to this process when its parent dies; False where the
    system has no such call (the watchdog still works)."""
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    return libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0


def supervisor_pid() -> int | None:
    value = os.environ.get(SUPERVISOR_ENV, "")
    return int(value) if value.isdigit() else None


def _stop_self() -> None:
    for sig, wait in ((signal.SIGTERM, GRACE_S), (signal.SIGQUIT, GRACE_S)):
        os.kill(os.getpid(), sig)
        time.sleep(wait)
    os.killpg(os.getpgid(0), signal.SIGKILL)


def watch_supervisor() -> None:
    """In the worker's main process: end with ``serve`` (no-op for a worker started alone)."""
    parent = supervisor_pid()
    if parent is None:
        return
    die_with_parent(signal.SIGTERM)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(POLL_S)
        log.warning("serve (pid %d) is gone; this worker stops", parent)
        _stop_self()

    threading.Thread(target=watch, daemon=True, name="supervisor-watchdog").start()
