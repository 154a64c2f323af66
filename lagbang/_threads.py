"""Single-threaded BLAS for the engine's many tiny matrix operations.

OpenBLAS spreads even a 3x3 product over its thread pool, which on a loaded
machine makes such products many times slower; the public entry points run
with one BLAS thread. Finding the loaded BLAS libraries is slow, so it is done
once, by a :class:`threadpoolctl.ThreadpoolController` made at the first call;
nested entry points skip the limit, and so does a call when every BLAS pool
already runs one thread (``OPENBLAS_NUM_THREADS=1``, as the benchmarks set it).
The measurements behind this are in ``docs/tuning.md``."""

from __future__ import annotations

import contextvars
import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

from threadpoolctl import LibController, ThreadpoolController

P = ParamSpec("P")
R = TypeVar("R")

_limited: contextvars.ContextVar[bool] = contextvars.ContextVar("lagbang_blas", default=False)


@functools.cache
def _controller() -> ThreadpoolController:
    """The thread pools of the libraries loaded by the first limited call."""
    return ThreadpoolController()


@functools.cache
def _blas_pools() -> list[LibController]:
    """The BLAS thread pools of :func:`_controller`."""
    return list(_controller().select(user_api="blas").lib_controllers)


def single_threaded_blas(func: Callable[P, R]) -> Callable[P, R]:
    """Run ``func`` with BLAS limited to one thread (once, however deeply nested)."""

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        if _limited.get():
            return func(*args, **kwargs)
        token = _limited.set(True)
        try:
            if all(pool.num_threads == 1 for pool in _blas_pools()):
                return func(*args, **kwargs)
            with _controller().limit(limits=1, user_api="blas"):
                return func(*args, **kwargs)
        finally:
            _limited.reset(token)

    return wrapper
