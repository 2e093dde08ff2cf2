"""numba flags in one place: every kernel is compiled with these.

numba's on-disk cache keys a kernel on its own source file only, not on the kernels it
calls from other modules; editing ``forces.py`` would leave a stale ``integrator.advance``
in the cache.  The cache therefore lives in a folder named by a hash of every kernel
module's source (under ``NUMBA_CACHE_DIR`` when set, else the user cache folder).
"""

from __future__ import annotations

import hashlib
import os
import pathlib

import numba

_KERNEL_MODULES = ("jit.py", "forces.py", "angles.py", "crossings.py", "linear_part.py", "integrator.py")


def _source_hash() -> str:
    here = pathlib.Path(__file__).parent
    digest = hashlib.sha256()
    for name in _KERNEL_MODULES:
        digest.update((here / name).read_bytes())
    return digest.hexdigest()[:16]


_base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
    os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "dualrotor", "numba")
numba.config.CACHE_DIR = os.path.join(_base, _source_hash())

#: cache compiled kernels on disk; no fastmath, so NaN and Inf checks in the integrator stay
#: meaningful and results reproducible.
kernel = numba.njit(cache=True, fastmath=False, nogil=True)
#: a kernel that allocates no array and hands none back (it only reads and writes its caller's
#: arrays), compiled without numba's reference counting (``_nrt=False``).  With it, every array
#: argument is counted up on entry and down on exit by atomic operations: 22 arrays, 0.2 us per
#: call of the blade bookkeeping, which itself takes 0.02 us (docs/model.md section 13).  An
#: inner kernel can only be called with arrays its caller holds, and returns views (``_member``)
#: only to other inner kernels: an array it returned to a counting caller would be counted down
#: once too often.
inner_kernel = numba.njit(cache=True, fastmath=False, nogil=True, _nrt=False)
#: an inner kernel that numba inlines into each caller (its IR, before LLVM): a call between
#: kernels passes every array of its records as separate arguments, which the state
#: derivative, called four times per RK4 step, pays for each time (docs/model.md section 13).
#: Only inner kernels may inline it: inlined into a kernel with reference counting, the views
#: its inner calls return (``integrator._member``) would be counted down once too often
inlined_kernel = numba.njit(cache=True, fastmath=False, nogil=True, _nrt=False, inline="always")
