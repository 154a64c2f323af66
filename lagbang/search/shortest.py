"""Steps 3-4 of :func:`lagbang.minimum_time`: minimise :math:`t_f` on one structure by
SLSQP, remove the void switches, and polish the result at the caller's tolerances."""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import NDArray

from ..optimize import GaussNewtonOptions, solve_switching_times
from ..optimize._final_time import Evaluation, minimise_final_time
from ..schedule import Schedule
from ..system import ControlAffineSystem
from .problem import Search, evaluation

logger = logging.getLogger(__name__)

Vector = NDArray[np.float64]


def shortest(
    search: Search, schedule: Schedule, evaluated: Evaluation | None = None
) -> tuple[Schedule, int]:
    """Steps 3-4: minimise t_f on this structure, simplify, repeat while it shrinks.

    The schedule returned reaches the target at ``search.final_options``; SLSQP and
    the repairs run at ``search.search_options``. Past the deadline the search stops;
    the polish still runs. ``evaluated``
    is the terminal error and Jacobian at ``schedule`` from the solve that
    reached it at the search's tolerances: SLSQP starts from them instead of
    simulating that point again.

    Where SLSQP converged, the simplified schedule is polished at once: void
    switches change neither the trajectory nor the optimality conditions of the
    other switch times (a switch at 0 or :math:`t_f`, or a coincident pair,
    sits on an active constraint of its own), so the point is a KKT point of
    the smaller structure too, where a new SLSQP would stop at its first
    iterate.

    A structure with no more unknowns (switch times and t_f) than states is not
    minimised: where it reaches the target with a full-rank terminal Jacobian
    the reached point is isolated, and SLSQP could only confirm it (on Ex. 2.1,
    5.2-5.4 the optimum has exactly n - 1 switches). The certificate still
    judges it.
    """
    system, x0, target = search.system, search.x0, search.target
    merge_tol, final = search.merge_tol, search.final_options
    iterations = 0
    while True:
        T = schedule.to_vector()
        minimised = schedule  # the SLSQP point, when SLSQP runs
        converged = False
        last = evaluated  # the search's residual and Jacobian at ``minimised``, if known
        if T.size > x0.size:  # else no more unknowns than terminal conditions: nothing to move
            problem = search.problem(schedule, search.search_options, search.deadline)
            T, its, converged, last = minimise_final_time(problem, T, search.maxiter, evaluated)
            iterations += its
            minimised = schedule.with_vector(problem.feasible(T))
        simplified, removed = minimised.without_void_switches(merge_tol)
        jacobian = None if last is None else last[1]
        if removed and converged:  # the same KKT point, on the smaller structure
            if last is not None:
                jacobian = without_void_columns(
                    system, last, target, minimised, simplified, merge_tol
                )
            minimised = simplified
        elif removed:  # a smaller structure: reach the target again and minimise anew
            repaired = solve_switching_times(
                system, x0, target, simplified, max_time=search.left(), **search.search_options
            )
            iterations += repaired.iterations
            if repaired.success:
                schedule, evaluated = repaired.schedule, evaluation(repaired)
                continue
            logger.debug("the smaller structure does not reach the target; keeping this one")
        polished = solve_switching_times(
            system,
            x0,
            target,
            minimised,
            options=GaussNewtonOptions(final_jacobian=False, jacobian=jacobian),
            **final,
        )
        iterations += polished.iterations
        if polished.success:
            return polished.schedule, iterations
        logger.debug("SLSQP point does not polish (%s); polishing the start", polished.message)
        start = solve_switching_times(
            system, x0, target, schedule, options=GaussNewtonOptions(final_jacobian=False), **final
        )
        return start.schedule, iterations + start.iterations


def without_void_columns(
    system: ControlAffineSystem,
    evaluation: Evaluation,
    target: Vector,
    schedule: Schedule,
    simplified: Schedule,
    merge_tol: float,
) -> NDArray[np.float64]:
    """The terminal Jacobian of ``simplified``, ``schedule.without_void_switches(merge_tol)``,
    from the residual and Jacobian of ``schedule``: a void switch moves nothing, so the
    other columns hold, except that of t_f after a switch at t_f, where x'(t_f) takes
    the control before it: recomputed at x(t_f) = target + residual."""
    residual, jacobian = evaluation
    kept = jacobian[:, ~schedule.void_switches(merge_tol)]
    final_time = schedule.final_time
    if any(t.size and t[-1] >= final_time - merge_tol for t in schedule.switch_times):
        control = simplified.controls(final_time, system.lower, system.upper)
        kept[:, -1] = system.velocities((target + residual)[None, :], control[None, :])[0]
    return kept
