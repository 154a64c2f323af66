"""The wall-time budget of a computation: one deadline that every simulation inside it checks.

:func:`time_budget` scopes a deadline as :class:`numpy.errstate` scopes error
handling: within the ``with`` block every simulation, compiled or SciPy's, reads
:func:`remaining` and raises :class:`~lagbang.exceptions.OutOfTime` at its first
step past the deadline, so a budget holds *inside* a long simulation, not only
between simulations. Nested budgets keep the earliest deadline; threads start
without one (a :class:`contextvars.ContextVar`).
"""

from __future__ import annotations

import contextlib
import math
import numbers
import time
from collections.abc import Callable, Iterator
from contextvars import ContextVar
from typing import TypeVar

from .exceptions import InvalidInputError, OutOfTime

#: The clock of the deadlines [s]: a reference of our own, so that a test faking
#: :func:`time.perf_counter` (the solvers' between-simulation checks) leaves it alone.
_clock: Callable[[], float] = time.monotonic
#: Wall-time budget [s] of :func:`lagbang.plan`, :func:`lagbang.minimum_time` and
#: :func:`lagbang.minimum_time_bounded` (and the CLI's ``--max-time``) when none is given.
DEFAULT_MAX_TIME = 60.0
_deadline: ContextVar[float] = ContextVar("lagbang_deadline", default=math.inf)
_Rhs = TypeVar("_Rhs", bound=Callable[..., object])


@contextlib.contextmanager
def time_budget(max_time: float | None) -> Iterator[None]:
    """Within the block, simulations stop with :class:`OutOfTime` after ``max_time`` [s].

    ``None`` adds no budget (an enclosing one still holds).

    Raises
    ------
    InvalidInputError
        If ``max_time`` is not a duration >= 0 s.
    """
    if max_time is None:
        yield
        return
    if not (isinstance(max_time, numbers.Real) and math.isfinite(max_time) and max_time >= 0.0):
        raise InvalidInputError("max_time", f"must be a duration >= 0 s or None, got {max_time!r}")
    token = _deadline.set(min(_deadline.get(), _clock() + float(max_time)))
    try:
        yield
    finally:
        _deadline.reset(token)


def remaining() -> float:
    """Seconds [s] left to the innermost deadline, 0 once it has passed, inf without one."""
    deadline = _deadline.get()
    return math.inf if deadline == math.inf else max(deadline - _clock(), 0.0)


def expired() -> bool:
    """Whether the innermost deadline has passed."""
    return _clock() > _deadline.get()


def out_of_time(max_time: float) -> OutOfTime:
    """The error of a simulation stopped at the deadline, ``max_time`` [s] after it started
    (the wording of the compiled integrator's, ``src/integration_errors.hpp``)."""
    return OutOfTime(
        f"a simulation ran past its wall-time budget ({max_time:.3g} s left when it "
        "started); raise max_time",
        max_time,
    )


def checked(rhs: _Rhs) -> _Rhs:
    """``rhs`` (a right-hand side for :func:`scipy.integrate.solve_ivp`, which lets it
    raise) raising :class:`OutOfTime` when called past the deadline; ``rhs`` itself when
    there is none. (Hairer's DOP853 of :class:`scipy.integrate.ode` must not raise in its
    right-hand side: see :meth:`lagbang.ControlAffineSystem.propagate`.)"""
    budget = remaining()
    if budget == math.inf:
        return rhs

    def within(*args: object) -> object:
        if expired():
            raise out_of_time(budget)
        return rhs(*args)

    return within  # type: ignore[return-value]


def seconds_left(deadline: float) -> float | None:
    """Seconds to ``deadline`` (a :func:`time.perf_counter` value), ``None`` for no deadline."""
    return None if deadline == math.inf else max(deadline - time.perf_counter(), 0.0)
