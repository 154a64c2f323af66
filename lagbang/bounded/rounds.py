r"""One bounded minimum-time search's rounds: solve a structure, repair it against the
bounds, reshape the coasts that are no extremal (:func:`lagbang.minimum_time_bounded`).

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
arcs of zero length are dropped), until nothing is left to repair. A solve
that undoes its repair is solved again keeping the event margins
(:mod:`lagbang.bounded.margins`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..optimize._final_time import minimise_final_time
from ..optimize._gauss_newton import solve_gauss_newton
from ..schedule import KIND_NAMES, Schedule
from ..search.problem import SEARCH_RTOL
from ..simulate import Arcs
from ..system import ControlAffineSystem
from .bounds import StateBounds
from .certificate import BoundedCertificate, certify_bounded
from .problem import BoundedProblem
from .repairs import crossings, reshaped_coasts, saturations, with_arc
from .sampling import sample_bounded

Vector = NDArray[np.float64]

#: Relative excess :math:`|x_i|/c_i - 1` above which a bang arc crosses its bound.
CROSSING_TOL = 1e-6
#: Samples of the trajectory per round when looking for crossings.
CROSSING_SAMPLES = 2001
#: Switches of different controls closer than this fraction of :math:`t_f` are one instant
#: (:func:`_coincident`).
COINCIDENT = 1e-8
#: Reshapes of failing coasts tried per start (:func:`reshaped`).
MAX_RESHAPES = 4
#: Relative size of a coasting control's switching function above which it is reshaped.
RESHAPE_TOL = 1e-3
#: Length of the bang arcs a reshape puts at a coast's ends, relative to the coast.
RESHAPE_FRACTION = 0.01
#: A round whose solve moves no instant by more than this fraction of t_f, in the
#: structure it had, made no progress (:func:`_undone`).
NO_PROGRESS = 1e-3


@dataclass
class BoundedSearch:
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


def run_rounds(
    search: BoundedSearch, schedule: Schedule, max_rounds: int, solved: bool = True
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


def reshaped(
    search: BoundedSearch, schedule: Schedule, message: str, max_rounds: int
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
        candidate, why = run_rounds(search, solved, max_rounds)
        checked = search.certify(candidate)
        if not better(candidate, checked, why, schedule, certificate, message):
            break
        schedule, certificate, message = candidate, checked, why
    return schedule, message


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


def better(
    a: Schedule,
    cert_a: BoundedCertificate,
    message_a: str,
    b: Schedule,
    cert_b: BoundedCertificate,
    message_b: str,
) -> bool:
    """Whether ``a`` beats ``b``: certified first, then reaching the target within the
    bounds and the holding controls within theirs, then reaching it within the bounds
    only, then the rest; the shorter :math:`t_f` among equals."""

    def rank(schedule: Schedule, cert: BoundedCertificate, message: str) -> tuple[int, float]:
        error = cert.terminal_error
        reached = error is not None and float(abs(error).max()) <= 1e-6
        failed = set(cert.failed_checks)
        if cert.ok and not message:
            level = 0
        elif reached and not {"state_bound", "holding_control"} & failed:
            level = 1
        else:  # the target missed or a bound crossed last
            level = 2 if reached and "state_bound" not in failed else 3
        return level, schedule.final_time

    return rank(a, cert_a, message_a) < rank(b, cert_b, message_b)


def describe_kinds(schedule: Schedule) -> str:
    """The arc kinds per control, e.g. ``"u1: + V+ - | u2: -+"``."""
    return " | ".join(
        f"u{j + 1}: " + " ".join(KIND_NAMES[int(k)] for k in schedule.arc_kinds(j))
        for j in range(schedule.n_controls)
    )
