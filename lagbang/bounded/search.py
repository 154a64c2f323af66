r"""Minimum time with state bounds: held arcs where a bang arc would cross a bound.

Starts, tried in turn until one is certified (the best is kept: certified,
then reaching the target within the bounds, then the shorter :math:`t_f`):

* **Continuation** from the torque-only optimum (:func:`lagbang.minimum_time`)
  or a given schedule: the bounds are lowered from just below the
  trajectory's peaks to their values in steps of at most
  :data:`CONTINUATION_STEP`, each step repaired and re-solved (below).
* **Synchronised trapezoids** (robots, rest to rest,
  :mod:`lagbang.bounded.starts`), first when the torque-only optimum exceeds a
  bound more than :data:`CONTINUATION_LIMIT` times.

A round samples the trajectory and repairs it:

1. where a bounded component :math:`x_i` leaves :math:`[-c_i, c_i]` on an arc
   of its control ``j`` (the first such stretch per control), the arcs of
   ``j`` over that stretch become one arc holding the bound (the arc after it
   turned towards the other bound);
2. where a holding control leaves its bounds, the stretch becomes a bang arc
   at the bound it exceeds (the held arc then ends tangentially, a condition
   of the problem);

then reaches the target with the junction conditions (Gauss-Newton),
minimises :math:`t_f` (SLSQP) and polishes at the caller's tolerance (held
arcs of zero length are dropped), until nothing is left to repair. The
result is certified by :func:`lagbang.bounded.certify_bounded`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._budget import DEFAULT_MAX_TIME, time_budget
from .._budget import seconds_left as _left
from .._validation import as_vector, optional_duration
from ..exceptions import InvalidInputError, OutOfTime
from ..optimize._final_time import minimise_final_time
from ..optimize._gauss_newton import solve_gauss_newton
from ..robot import Robot
from ..schedule import KIND_NAMES, Schedule
from ..search import MinimumTimeResult, minimum_time
from ..search.effort import Extremal, add_extremal
from ..simulate import Arcs
from ..status import Status
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem
from .bounds import StateBounds
from .certificate import BoundedCertificate, certify_bounded
from .problem import BoundedProblem
from .repairs import crossings, reshaped_coasts, saturations, with_arc
from .sampling import sample_bounded
from .starts import bang_bang_peak_ratio, synchronised_start

Vector = NDArray[np.float64]

#: Relative excess :math:`|x_i|/c_i - 1` above which a bang arc crosses its bound.
CROSSING_TOL = 1e-6
#: Samples of the trajectory per round when looking for crossings.
CROSSING_SAMPLES = 2001
#: Relative tolerance of the search's integrations (as :func:`lagbang.minimum_time`'s).
SEARCH_RTOL = 1e-6
#: Largest ratio by which one continuation step lowers a bound.
CONTINUATION_STEP = 1.1
#: Switches of different controls closer than this fraction of :math:`t_f` are one instant
#: (:func:`_coincident`).
COINCIDENT = 1e-8
#: Reshapes of failing coasts tried per start (:func:`_reshaped`).
MAX_RESHAPES = 4
#: Relative size of a coasting control's switching function above which it is reshaped.
RESHAPE_TOL = 1e-3
#: Length of the bang arcs a reshape puts at a coast's ends, relative to the coast.
RESHAPE_FRACTION = 0.01
#: A round whose solve moves no instant by more than this fraction of t_f, in the
#: structure it had, made no progress (:func:`_undone`).
NO_PROGRESS = 1e-3
#: Above this ratio of the torque-only optimum's peak to a bound, the synchronised
#: start (:mod:`lagbang.bounded.starts`, robots) is tried before the continuation.
CONTINUATION_LIMIT = 2.0


@dataclass
class _Search:
    """One bounded minimum-time search: the problem's data and what it has spent."""

    system: ControlAffineSystem
    bounds: StateBounds
    x0: Vector
    target: Vector
    deadline: float
    rtol: float
    atol: float
    iterations: int = 0
    #: the latest schedule a solve returned (it reaches the target)
    last: Schedule | None = None
    structures: list[tuple[tuple[int, ...], tuple[int, ...], float]] = field(default_factory=list)

    def problem(
        self, schedule: Schedule, rtol: float, atol: float, margins: bool = False
    ) -> BoundedProblem:
        return BoundedProblem(
            self.system,
            self.x0,
            self.target,
            schedule,
            np.ones(self.x0.size),
            rtol=rtol,
            atol=atol,
            deadline=self.deadline,
            bounds=self.bounds,
            with_margins=margins,
        )

    def certify(self, schedule: Schedule) -> BoundedCertificate:
        return certify_bounded(
            self.system,
            self.bounds,
            self.x0,
            schedule,
            target=self.target,
            rtol=self.rtol,
            atol=self.atol,
        )

    def solve(self, schedule: Schedule, margins: bool = False) -> Schedule | None:
        """Reach the target, minimise t_f (keeping the event margins,
        :mod:`lagbang.bounded.margins`, if ``margins``) and polish; None if the target is
        not reached."""
        search_atol = self.atol * SEARCH_RTOL / self.rtol
        problem = self.problem(schedule, SEARCH_RTOL, search_atol, margins)
        T = schedule.to_vector()
        reach = solve_gauss_newton(problem, T, 1e-8, 1e-14, 60, step_memory=True)
        self.iterations += reach.iterations
        if not np.isfinite(reach.residual).all() or abs(reach.residual).max() > 1e-4:
            return None
        T, nit, _, _ = minimise_final_time(problem, reach.T, 100)
        self.iterations += nit
        polished = problem.schedule(T).without_void_switches(1e-9)[0]
        tight = self.problem(polished, self.rtol, self.atol)
        final = solve_gauss_newton(tight, polished.to_vector(), 1e-10, 1e-16, 30)
        self.iterations += final.iterations
        if not np.isfinite(final.residual).all() or abs(final.residual).max() > 1e-8:
            return None
        result = self.last = _coincident(tight.schedule(final.T).without_void_switches(1e-9)[0])
        self.structures.append(
            (tuple(int(s) for s in result.initial), result.switch_counts, result.final_time)
        )
        return result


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
    search = _Search(system, bounds, x0, target, deadline, rtol, atol)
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
                    schedule, message = _rounds(search, schedule, max_rounds, solved)
                    solved = True
                    if progress is not None:
                        progress(
                            f"speed limits x{float((scaled.limits / bounds.limits).max()):.3g}: "
                            f"t_f {schedule.final_time:.6g} s"
                        )
                    if message:
                        break
                schedule, message = _reshaped(search, schedule, message, max_rounds)
        except OutOfTime:
            message = f"max_time={max_time} s spent; raise it"
        certificate = certify_bounded(
            system, bounds, x0, schedule, target=target, rtol=rtol, atol=atol
        )
        if message.startswith("max_time") and search.last is not None:  # the latest solve
            latest = certify_bounded(
                system, bounds, x0, search.last, target=target, rtol=rtol, atol=atol
            )
            if _better(search.last, latest, message, schedule, certificate, message):
                schedule, certificate = search.last, latest
        tried += 1
        if certificate.ok and not message:
            add_extremal(
                extremals, Extremal(schedule.final_time, describe_kinds(schedule), schedule)
            )
        if best is None or _better(schedule, certificate, message, *best):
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


def _coincident(schedule: Schedule) -> Schedule:
    """``schedule`` with switches of different controls closer than
    :data:`COINCIDENT` (relative to :math:`t_f`) moved to their mean.

    At an optimum where a bound is entered the instant another control switches, the
    solve leaves the two switches nanoseconds apart: an arc on which the holding
    control need not be feasible (and is not, e.g. on Ex. 5.4's arm). The terminal
    error this makes is of the order of the gap.
    """
    owners = [(t, j, i) for j, s in enumerate(schedule.switch_times) for i, t in enumerate(s)]
    if len(owners) < 2:
        return schedule
    owners.sort()
    switches = [s.copy() for s in schedule.switch_times]
    gap = COINCIDENT * schedule.final_time
    group = [owners[0]]
    for owner in [*owners[1:], (math.inf, -1, -1)]:
        if owner[0] - group[-1][0] < gap:
            group.append(owner)
            continue
        if len({j for _, j, _ in group}) > 1:
            mean = float(np.mean([t for t, _, _ in group]))
            for _, j, i in group:
                switches[j][i] = mean
        group = [owner]
    return Schedule(schedule.initial, switches, schedule.final_time, schedule.kinds)


def _better(
    a: Schedule,
    cert_a: BoundedCertificate,
    message_a: str,
    b: Schedule,
    cert_b: BoundedCertificate,
    message_b: str,
) -> bool:
    """Whether ``a`` beats ``b``: certified first, then reaching the target within the
    bounds, then the shorter :math:`t_f`."""

    def rank(schedule: Schedule, cert: BoundedCertificate, message: str) -> tuple[int, float]:
        error = cert.terminal_error
        reached = error is not None and float(abs(error).max()) <= 1e-6
        feasible = reached and "state_bound" not in cert.failed_checks
        level = 0 if cert.ok and not message else (1 if feasible else 2)
        return level, schedule.final_time

    return rank(a, cert_a, message_a) < rank(b, cert_b, message_b)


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


def _rounds(
    search: _Search, schedule: Schedule, max_rounds: int, solved: bool = True
) -> tuple[Schedule, str]:
    """Repair ``schedule`` against ``search.bounds`` and re-solve, until nothing is left
    to repair; the schedule and an empty message, or the last one and why not.

    A repair puts a held arc where a bang (or coasting) arc crosses a bound, and a
    bang arc of the exceeded bound where a holding control leaves its bounds.
    ``solved``: whether ``schedule`` is already a solution of its structure (if not and
    its repair cannot be solved, it is solved as it is, then repaired). When a
    solve undoes a repair (:func:`_undone`), the candidate is solved again keeping
    the event margins (:mod:`lagbang.bounded.margins`).
    """
    seen = {_structure(schedule)} if solved else set()
    for _ in range(max_rounds):
        times = _round_times(schedule)
        states, controls = sample_bounded(
            search.system, search.bounds, search.x0, schedule, times, SEARCH_RTOL
        )
        candidate = schedule
        found = crossings(search.bounds, schedule, times, states, CROSSING_TOL)
        for crossing in found:
            candidate = with_arc(
                candidate, crossing.control, crossing.start, crossing.end, 2 * crossing.sign
            )
        saturated = saturations(search.system, schedule, times, controls)
        for crossing in saturated:
            candidate = with_arc(
                candidate, crossing.control, crossing.start, crossing.end, crossing.sign
            )
        if not found and not saturated and (solved or not candidate.holds):
            return schedule, ""
        result = search.solve(candidate)
        if result is not None and _undone(schedule, candidate, result, seen):
            result = search.solve(candidate, margins=True)
        if result is None and not solved and candidate is not schedule:
            result = search.solve(schedule)  # a start whose repair fails: solved as it is
        if result is None:
            return schedule, (
                f"no schedule with held arcs of the structure {describe_kinds(candidate)} "
                "reaches the target; give a guess"
            )
        schedule, solved = result, True
        seen.add(_structure(result))
    return schedule, f"still crossing a bound after {max_rounds} rounds; raise max_rounds"


def _undone(previous: Schedule, candidate: Schedule, result: Schedule, seen: set[Any]) -> bool:
    """Whether the solve of ``candidate`` (``previous`` repaired) undid the repair: it
    dropped the repaired arcs for a structure already seen, or returned ``previous``'s
    structure with every instant within :data:`NO_PROGRESS` (relative to t_f) of it."""
    if _structure(result) != _structure(candidate):
        return _structure(result) in seen
    if _structure(result) != _structure(previous):
        return False
    moved = np.abs(result.to_vector() - previous.to_vector()).max()
    return bool(moved <= NO_PROGRESS * previous.final_time)


def _structure(schedule: Schedule) -> tuple[tuple[int, ...], ...]:
    """The kinds of every control's arcs."""
    return tuple(tuple(int(k) for k in schedule.arc_kinds(j)) for j in range(schedule.n_controls))


def _round_times(schedule: Schedule) -> Vector:
    """:data:`CROSSING_SAMPLES` instants over ``[0, t_f]`` and three inside every arc, so
    that an arc shorter than the grid's step is sampled too (a holding control can
    leave its bounds between two switches microseconds apart), but not the arcs between
    switches made one instant (:func:`_coincident`)."""
    nodes = Arcs.of(schedule).nodes
    lengths = np.diff(nodes)
    kept = lengths > COINCIDENT * schedule.final_time  # not the instants made one
    inner = nodes[:-1, None][kept] + lengths[kept, None] * np.array([0.25, 0.5, 0.75])
    grid = np.linspace(0.0, schedule.final_time, CROSSING_SAMPLES)
    return np.unique(np.concatenate([grid, inner.ravel()]))


def _reshaped(
    search: _Search, schedule: Schedule, message: str, max_rounds: int
) -> tuple[Schedule, str]:
    """``schedule`` after at most :data:`MAX_RESHAPES` reshapes of the coasts whose
    switching functions do not vanish (:func:`~lagbang.bounded.repairs.reshaped_coasts`),
    each repaired and re-solved, while the result is better (:func:`_better`)."""
    certificate = search.certify(schedule)
    for _ in range(MAX_RESHAPES):
        if message or certificate.ok or "coast" not in certificate.failed_checks:
            break
        reshaped = reshaped_coasts(
            schedule,
            certificate.times,
            certificate.switching_functions,
            RESHAPE_TOL,
            RESHAPE_FRACTION,
        )
        if reshaped is None:
            break
        solved = search.solve(reshaped)  # first near the old trajectory, then repaired
        if solved is None:
            break
        candidate, why = _rounds(search, solved, max_rounds)
        checked = search.certify(candidate)
        if not _better(candidate, checked, why, schedule, certificate, message):
            break
        schedule, certificate, message = candidate, checked, why
    return schedule, message


def describe_kinds(schedule: Schedule) -> str:
    """The arc kinds per control, e.g. ``"u1: + V+ - | u2: -+"``."""
    return " | ".join(
        f"u{j + 1}: " + " ".join(KIND_NAMES[int(k)] for k in schedule.arc_kinds(j))
        for j in range(schedule.n_controls)
    )


def _failed(
    unbounded: MinimumTimeResult[Any], started: float, search: _Search, status: str, message: str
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
