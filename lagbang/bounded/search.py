r"""Minimum time with state bounds: held arcs where a bang arc would cross a bound.

Starts, tried in turn until one is certified (the best is kept,
:func:`lagbang.bounded.rounds.better`: certified, then reaching the target within
the bounds and the torque limits, then the shorter :math:`t_f`):

* **Continuation** from the torque-only optimum (:func:`lagbang.minimum_time`)
  or a given schedule: the bounds are lowered from just below the
  trajectory's peaks to their values in steps of at most
  :data:`CONTINUATION_STEP`, each step repaired and re-solved (below).
* **Synchronised trapezoids** (robots, rest to rest,
  :mod:`lagbang.bounded.starts`), first when a joint's bang-bang peak speed
  would exceed its bound more than :data:`CONTINUATION_LIMIT` times (the
  torque-only optimum is then solved only if it fails).

Each start goes through the repair rounds of :mod:`lagbang.bounded.rounds`; the
result is certified by :func:`lagbang.bounded.certify_bounded`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._budget import DEFAULT_MAX_TIME, time_budget
from .._budget import seconds_left as _left
from .._validation import as_vector, optional_duration
from ..exceptions import InvalidInputError, OutOfTime
from ..robot import Robot
from ..schedule import Schedule
from ..search import MinimumTimeResult, minimum_time
from ..search.effort import Extremal, add_extremal
from ..status import Status
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem
from .bounds import StateBounds
from .certificate import BoundedCertificate, certify_bounded
from .rounds import (
    CROSSING_SAMPLES,
    SEARCH_RTOL,
    BoundedSearch,
    better,
    describe_kinds,
    reshaped,
    run_rounds,
)
from .sampling import sample_bounded
from .starts import bang_bang_peak_ratio, synchronised_start

Vector = NDArray[np.float64]

#: Largest ratio by which one continuation step lowers a bound.
CONTINUATION_STEP = 1.1
#: Above this ratio of the torque-only optimum's peak to a bound, the synchronised
#: start (:mod:`lagbang.bounded.starts`, robots) is tried before the continuation.
CONTINUATION_LIMIT = 2.0


def minimum_time_bounded(
    system: ControlAffineSystem,
    x0: ArrayLike,
    target: ArrayLike,
    bounds: StateBounds,
    guess: Schedule | None = None,
    *,
    max_time: float | None = DEFAULT_MAX_TIME,
    max_rounds: int = 12,
    progress: Callable[[str], None] | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> MinimumTimeResult[BoundedCertificate]:
    r"""Minimum :math:`t_f` from ``x0`` to ``target`` subject to :math:`|x_i| \le c_i`.

    The state-bounded counterpart of :func:`lagbang.minimum_time` (module
    docstring: how the held arcs are found).

    Parameters
    ----------
    system
        Any control-affine system (a :class:`lagbang.Robot` included).
    x0, target : array_like, shape (n,)
        Initial and final state, both within ``bounds``.
    bounds
        The state bounds and the controls that hold them.
    guess
        A schedule to start from (kinds allowed); default the torque-only optimum.
    max_time
        Wall-time budget [s] of the whole search (checked before every simulation);
        default :data:`DEFAULT_MAX_TIME` (60 s), None: no budget.
    max_rounds
        Limit on insert-and-solve rounds per continuation step.
    progress
        Called with a one-line status after each continuation step (e.g. to print).
    rtol, atol
        Integrator tolerances of the polish and certificate.

    Returns
    -------
    MinimumTimeResult
        ``certificate`` is a :class:`BoundedCertificate`; ``status``
        ``"certified"``, ``"not_certified"`` or ``"unreachable"``.

    Raises
    ------
    InvalidInputError
        On bad states, bounds out of range or ``x0``/``target`` outside the bounds.
    """
    x0 = as_vector(x0, "x0", system.n_states)
    target = as_vector(target, "target", system.n_states)
    if not isinstance(bounds, StateBounds):
        raise InvalidInputError("bounds", "must be a lagbang.StateBounds")
    optional_duration(max_time, "max_time")
    bounds.check(system)
    bounds.check_state(x0, "x0")
    bounds.check_state(target, "target")
    started = time.perf_counter()
    deadline = math.inf if max_time is None else started + max_time
    search = BoundedSearch(system, bounds, x0, target, deadline, rtol, atol)
    starts: list[tuple[Schedule, bool, bool]] = []  # (schedule, by continuation, solved)
    synchronised = (
        synchronised_start(system, bounds, x0, target)
        if guess is None and isinstance(system, Robot)
        else None
    )
    # far beyond its limits (a robot): the synchronised start first, the torque-only
    # optimum only if it fails
    deferred = (
        synchronised is not None
        and isinstance(system, Robot)
        and bang_bang_peak_ratio(system, bounds, x0, target) > CONTINUATION_LIMIT
    )
    if deferred and synchronised is not None:
        starts.append((synchronised, False, False))
    elif guess is None:
        unbounded = minimum_time(system, x0, target, max_time=max_time, rtol=rtol, atol=atol)
        search.iterations += unbounded.iterations
        if unbounded.status == Status.AT_TARGET:  # no motion holds every bound x0 is within
            stay: MinimumTimeResult[BoundedCertificate] = MinimumTimeResult(
                unbounded.schedule, 0.0, None, True, Status.AT_TARGET, unbounded.message,
                unbounded.terminal_error, 0, 0, time.perf_counter() - started, [],
            )  # fmt: skip
            return stay
        reached = bool(np.isfinite(unbounded.terminal_error).all())
        if reached:
            starts.append((unbounded.schedule, True, True))
        if synchronised is not None:
            far = (
                reached
                and _peak_ratio(system, bounds, x0, unbounded.schedule) > CONTINUATION_LIMIT
            )
            starts.insert(0 if far else len(starts), (synchronised, False, False))
        if not starts:
            return _failed(unbounded, started, search, Status.UNREACHABLE, unbounded.message)
    else:
        starts.append((guess, True, False))
    best: tuple[Schedule, BoundedCertificate, str] | None = None
    extremals: list[Extremal] = []
    tried = 0
    for start, continued, solved in starts:
        schedule, message = start, ""
        try:
            with time_budget(None if max_time is None else _left(deadline)):  # in simulations
                steps = _continuation(system, bounds, x0, start) if continued else [bounds]
                for scaled in steps:
                    search.bounds = scaled
                    schedule, message = run_rounds(search, schedule, max_rounds, solved)
                    solved = True
                    if progress is not None:
                        progress(
                            f"speed limits x{float((scaled.limits / bounds.limits).max()):.3g}: "
                            f"t_f {schedule.final_time:.6g} s"
                        )
                    if message:
                        break
                schedule, message = reshaped(search, schedule, message, max_rounds)
        except OutOfTime:
            message = f"max_time={max_time} s spent; raise it"
        certificate = certify_bounded(
            system, bounds, x0, schedule, target=target, rtol=rtol, atol=atol
        )
        if message.startswith("max_time") and search.last is not None:  # the latest solve
            latest = certify_bounded(
                system, bounds, x0, search.last, target=target, rtol=rtol, atol=atol
            )
            if better(search.last, latest, message, schedule, certificate, message):
                schedule, certificate = search.last, latest
        tried += 1
        if certificate.ok and not message:
            add_extremal(
                extremals, Extremal(schedule.final_time, describe_kinds(schedule), schedule)
            )
        if best is None or better(schedule, certificate, message, *best):
            best = (schedule, certificate, message)
        if (certificate.ok and not message) or message.startswith("max_time"):
            break
        if deferred:  # the torque-only optimum, continued, after the synchronised start
            deferred = False
            left = _left(deadline)
            if left is not None and left <= 0.0:
                break
            unbounded = minimum_time(system, x0, target, max_time=left, rtol=rtol, atol=atol)
            search.iterations += unbounded.iterations
            if np.isfinite(unbounded.terminal_error).all():
                starts.append((unbounded.schedule, True, True))
    assert best is not None
    schedule, certificate, message = best
    error = certificate.terminal_error
    reached = error is not None and float(abs(error).max()) <= 1e-6
    ok = certificate.ok and reached and not message
    status = Status.CERTIFIED if ok else (Status.NOT_CERTIFIED if reached else Status.UNREACHABLE)
    text = message or certificate.message
    result: MinimumTimeResult[BoundedCertificate] = MinimumTimeResult(
        schedule,
        schedule.final_time,
        certificate,
        ok,
        status,
        text,
        error if error is not None else np.full(x0.size, np.inf),
        search.iterations,
        len(search.structures),
        time.perf_counter() - started,
        search.structures,
        extremals,
        tried,
    )
    return result


def _peak_ratio(
    system: ControlAffineSystem, bounds: StateBounds, x0: Vector, schedule: Schedule
) -> float:
    """The largest :math:`\\max_t |x_i|/c_i` along ``schedule``'s trajectory."""
    times = np.linspace(0.0, schedule.final_time, CROSSING_SAMPLES)
    states, _ = sample_bounded(system, bounds, x0, schedule, times, SEARCH_RTOL)
    return float((np.abs(states[:, bounds.states]).max(axis=0) / bounds.limits).max(initial=0.0))


def _continuation(
    system: ControlAffineSystem, bounds: StateBounds, x0: Vector, schedule: Schedule
) -> list[StateBounds]:
    """Bounds from just below the peaks of ``schedule``'s trajectory down to ``bounds``.

    Each step lowers every limit by at most :data:`CONTINUATION_STEP` (a
    ratio), so that the held arcs of one step start the next one near its
    solution; the last step is ``bounds`` itself.
    """
    times = np.linspace(0.0, schedule.final_time, CROSSING_SAMPLES)
    states, _ = sample_bounded(system, bounds, x0, schedule, times, SEARCH_RTOL)
    peaks = np.abs(states[:, bounds.states]).max(axis=0) / bounds.limits
    ratio = float(peaks.max(initial=1.0))
    if ratio <= 1.0:
        return [bounds]
    steps = int(np.ceil(np.log(ratio) / np.log(CONTINUATION_STEP)))
    return [
        StateBounds(
            bounds.states,
            bounds.limits * np.maximum(1.0, peaks ** (1.0 - k / steps) / CONTINUATION_STEP**0.5)
            if k < steps
            else bounds.limits,
            bounds.controls,
        )
        for k in range(1, steps + 1)
    ]


def _failed(
    unbounded: MinimumTimeResult[Any],
    started: float,
    search: BoundedSearch,
    status: str,
    message: str,
) -> MinimumTimeResult[BoundedCertificate]:
    return MinimumTimeResult(
        unbounded.schedule,
        unbounded.final_time,
        None,
        False,
        status,
        message,
        unbounded.terminal_error,
        search.iterations,
        0,
        time.perf_counter() - started,
        search.structures,
    )
