"""BLAS threads of the planners and the verifier: one.

Their linear algebra is many small problems (a grasp-posture Jacobian is ~2400 x 27, AICO's blocks 2n x 2n),
where a threaded BLAS loses twice:

- Speed. A second OpenBLAS thread made a Shadow plan slower even on an idle 2-core machine (4.3-4.8 s on one
  thread, 6.0-6.8 s on two), and on a loaded one its spinning threads contend with the other processes: an SVD of
  that Jacobian took 0.36 s instead of 2 ms, a plan 11-28 s instead of 8-9 s (two busy processes on 2 cores).
- Reproducibility. A threaded reduction sums in an order that depends on the thread count, so the same plan on two
  machines differed in its last bits (and a trial's outcome can follow them): on one thread everywhere, the
  command line, the demo's workers and any core count give the same plan.

The charge solve holds its own limit for the same reason (:mod:`.electrostatics.solve`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TypeVar

from threadpoolctl import threadpool_limits

__all__ = ["PLANNING_BLAS_THREADS", "blas_threads", "single_blas_thread"]

#: BLAS threads while planning or verifying (see the module docstring).
PLANNING_BLAS_THREADS = 1

F = TypeVar("F", bound=Callable)


def blas_threads(n: int):
    """A context manager that holds every loaded BLAS (OpenBLAS, MKL, ...) at ``n`` threads and restores it
    (threadpoolctl; ~1 ms to enter, so for entry points, not inner loops)."""
    return threadpool_limits(limits=n, user_api="blas")


def single_blas_thread(fn: F) -> F:
    """``fn`` run with :data:`PLANNING_BLAS_THREADS` BLAS threads (nested calls keep the limit)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with blas_threads(PLANNING_BLAS_THREADS):
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
