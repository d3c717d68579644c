"""Threads and cores: one BLAS thread for work on many small matrices, and the number of
cores this process may use (process pools, thread pools).

SDM and the time-domain loops multiply and factor small matrices thousands of times; BLAS
threads only add synchronisation there (measured 10–50× slower with two threads on a busy
2-core machine, benchmarks/ACCURACY.md). threadpoolctl is the standard way to limit them
for a call without touching the user's environment.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from typing import Any, TypeVar

from threadpoolctl import threadpool_limits

F = TypeVar("F", bound=Callable[..., Any])

__all__ = ["single_blas_thread", "usable_cores"]


def single_blas_thread(func: F) -> F:
    """Run ``func`` with BLAS limited to one thread, then restore the previous limits."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with threadpool_limits(limits=1, user_api="blas"):
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def usable_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1
