"""Single-threaded BLAS for the engine's many tiny matrix operations.

OpenBLAS spreads even a 3x3 product over its thread pool, which on a loaded
machine makes such products many times slower; the public entry points run
with one BLAS thread. The measurements behind this are in ``docs/tuning.md``.

OpenBLAS's thread count is one setting for the whole process, and its
threadpool gives results that differ in the last bits from a single thread's,
enough to send a structure search to another extremal. So the limit is counted
across threads: the first entry point to start (in any thread) sets it, the
last to finish restores it, and plans made in a thread pool are the plans made
one after the other. Finding the loaded BLAS libraries is slow, so it is done
once, by a :class:`threadpoolctl.ThreadpoolController` made at the first call;
no limit is set when every BLAS pool already runs one thread
(``OPENBLAS_NUM_THREADS=1``, as the benchmarks set it).
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import Any, ParamSpec, TypeVar

import threadpoolctl
from threadpoolctl import LibController, ThreadpoolController

P = ParamSpec("P")
R = TypeVar("R")

_lock = threading.Lock()
#: Entry points running now, in all threads (guarded by ``_lock``).
_running = 0
#: The limit the first of them set, restored by the last (guarded by ``_lock``).
_limiter: Any = None


@functools.cache
def _controller() -> ThreadpoolController:
    """The thread pools of the libraries loaded by the first limited call."""
    return ThreadpoolController()


@functools.cache
def _blas_pools() -> list[LibController]:
    """The BLAS thread pools of :func:`_controller`."""
    return list(_controller().select(user_api="blas").lib_controllers)


def _release_control() -> None:
    """Let any thread set OpenBLAS's limit next: recent threadpoolctl (3.8 here) lets only the
    thread that last set it change it, and the last thread out may be another one."""
    clear = getattr(threadpoolctl.OpenBLASController, "clear_controlling_thread", None)
    if clear is not None:
        clear(force=True)


def _enter() -> None:
    global _running, _limiter
    with _lock:
        if _running == 0 and any(pool.num_threads != 1 for pool in _blas_pools()):
            _limiter = _controller().limit(limits=1, user_api="blas")
            _release_control()
        _running += 1


def _leave() -> None:
    global _running, _limiter
    with _lock:
        _running -= 1
        if _running == 0 and _limiter is not None:
            _limiter.restore_original_limits()
            _release_control()
            _limiter = None


def single_threaded_blas(func: Callable[P, R]) -> Callable[P, R]:
    """Run ``func`` with BLAS limited to one thread while it (or any other such
    call, in any thread) runs."""

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        _enter()
        try:
            return func(*args, **kwargs)
        finally:
            _leave()

    return wrapper
