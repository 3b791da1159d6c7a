"""BLAS threads: one per process, set by the entry points (the command line, the dashboard's
processes, the tests) with :func:`limit_blas_threads`.

Every matrix here is small (at most a few dozen rows): a threaded BLAS only adds hand-off cost,
and on a loaded 2-core machine OpenBLAS's spinning threads made a design family 5x slower (1.1 s
against 0.25 s, measured). A library user who wants the same calls it before importing numpy;
importing ``core`` changes nothing in the process.

This module imports nothing heavy, so that an entry point can call it first.
"""

from __future__ import annotations

import os
import sys

__all__ = ["BLAS_THREAD_VARIABLES", "limit_blas_threads"]

#: the variables OpenBLAS, OpenMP and MKL read when they load
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def limit_blas_threads(threads: int = 1) -> bool:
    """Set each of :data:`BLAS_THREAD_VARIABLES` to ``threads`` unless it is set already (the user's
    choice wins); child processes inherit them. True when it took effect in this process too (numpy was
    not imported yet: BLAS reads them once, when it loads)."""
    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, str(int(threads)))
    return "numpy" not in sys.modules
