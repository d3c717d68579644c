"""Threads, cores and processes: one BLAS thread for work on many small matrices, the number
of cores this process may use, and the process pool shared by SDM sweeps and design searches.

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

__all__ = ["end_process_pool", "process_pool", "single_blas_thread", "usable_cores"]

# Idle workers stay this long [s] for the next call (joblib's choice for the same pool).
_IDLE_TIMEOUT = 300
_pool: Any = None  # the pool handed out last, for end_process_pool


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


def process_pool(workers: int) -> Any:
    """loky's reusable pool of ``workers`` processes (the executor behind joblib; the
    ``concurrent.futures`` interface: ``submit``, ``map``).

    Its workers are fresh interpreters, not forks (forking a process that has BLAS threads
    can deadlock), and unlike ``multiprocessing``'s spawn they do not re-run the caller's
    ``__main__``, so a plain script needs no ``if __name__ == "__main__":`` guard. They are
    kept between calls, and ignore SIGINT: Ctrl-C is this process's to handle, and it ends
    them (:func:`end_process_pool`).
    """
    global _pool
    from joblib.externals.loky import get_reusable_executor

    _pool = get_reusable_executor(
        max_workers=workers, timeout=_IDLE_TIMEOUT, initializer=_ignore_sigint
    )
    return _pool


def end_process_pool() -> None:
    """Kill the pool's workers, if there is a pool, without waiting for their tasks: on
    Ctrl-C or an error, and at the end of a command (the interpreter's exit would wait for
    idle workers to shut down in turn)."""
    global _pool
    if _pool is not None:
        _pool.shutdown(wait=False, kill_workers=True)
        _pool = None


def _ignore_sigint() -> None:
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
