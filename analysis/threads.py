"""One BLAS thread for the mixed models' many small dense factorisations.

On this 2-core machine, shared, OpenBLAS's threads spin-wait on each other: a 226-square
Cholesky took 0.26 s with its default threads at load average 16, and 1.5 ms on one thread.
"""
from __future__ import annotations

import functools

from threadpoolctl import threadpool_limits


def one_blas_thread(fn):
    """Run ``fn`` with BLAS limited to one thread (restored afterwards)."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with threadpool_limits(limits=1, user_api="blas"):
            return fn(*args, **kwargs)
    return wrapper
