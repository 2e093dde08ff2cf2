"""BLAS/LAPACK thread count for the small dense algebra of model preparation.

The matrices of :func:`sim_core.simulate.prepare` are small (160 full DOFs, 48 reduced
coordinates for the presets).  OpenBLAS (numpy's and scipy's copies each keep their own
pool, one thread per core) spends more time waking and spinning its threads than computing
on them, and on a shared 2-core machine the spinning threads compete with other work:
``prepare`` takes ~0.03 s with one thread and 0.1-0.5 s with the default pool.

One thread also makes the prepared run independent of the machine's core count: the
threaded and unthreaded LAPACK paths round differently, and with the repeated (x/y)
eigenvalues of an axisymmetric rotor ``eigh`` then picks a different (equally valid)
basis of each repeated eigenspace for the Craig-Bampton modes.

The limit uses threadpoolctl and is undone when the block ends; it is process-wide, not
per thread.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from threadpoolctl import threadpool_limits


@contextlib.contextmanager
def single_threaded() -> Iterator[None]:
    """Run the block with BLAS/LAPACK on one thread."""
    with threadpool_limits(limits=1, user_api="blas"):
        yield
