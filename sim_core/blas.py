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
per thread.  The BLAS libraries are found once, at the first block (a search of the loaded
libraries takes ~2 ms, a tenth of a small ``prepare``): by then numpy's and scipy's copies
are loaded, since every caller imports ``scipy.linalg`` first.  A process whose whole work is
such algebra (the CLI, a worker) sets one thread for good with :func:`one_blas_thread` before
numpy and scipy load their BLAS: threadpoolctl only reaches the libraries already loaded, and
scipy loads its own copy later.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Iterator

from threadpoolctl import ThreadpoolController


#: the thread-count variables of OpenBLAS, OpenMP and MKL, read when the library loads
BLAS_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread() -> None:
    """One BLAS thread in this process and its children, unless the environment says
    otherwise; call before numpy is imported."""
    for variable in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")


@contextlib.contextmanager
def single_threaded() -> Iterator[None]:
    """Run the block with BLAS/LAPACK on one thread."""
    with _blas_libraries().limit(limits=1, user_api="blas"):
        yield


@functools.cache
def _blas_libraries() -> ThreadpoolController:
    return ThreadpoolController()
