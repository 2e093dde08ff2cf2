"""numba flags in one place: every kernel is compiled with these."""

from __future__ import annotations

import numba

#: cache compiled kernels on disk (NUMBA_CACHE_DIR moves the cache); no fastmath, so NaN
#: and Inf checks in the integrator stay meaningful and results reproducible.
kernel = numba.njit(cache=True, fastmath=False, nogil=True)
