"""Step 5 of :func:`lagbang.minimum_time`: what a failed certificate asks to change.

A certificate that fails by little is refined by Newton's method on the optimality
conditions (:func:`near_extremal`, :func:`refine`); else every failing control takes
the bang-bang control its switching function asks for (:func:`costate_schedule`), or
a coincident switch pair is inserted where a control should flip (:func:`grow`).
"""

from __future__ import annotations

import logging

import numpy as np

from ..certificate import Certificate
from ..optimize._kkt import solve_kkt
from ..schedule import Schedule
from .problem import Search

logger = logging.getLogger(__name__)

#: A failed certificate is refined when its stationarity residual and sign
#: violations are at most this and the structure is right (docs/tuning.md).
NEAR_EXTREMAL = 1e-3


def near_extremal(certificate: Certificate) -> bool:
    """Whether a failed certificate fails by little: the structure is right (sigma
    changes sign at every switch, no missing switch, no singular arc) and the
    stationarity residual and sign violations are at most :data:`NEAR_EXTREMAL`."""
    return (
        set(certificate.failed_checks) <= {"multipliers", "sign", "switches", "hamiltonian"}
        and certificate.multiplier_residual <= NEAR_EXTREMAL
        and certificate.worst_violation <= NEAR_EXTREMAL
        and all(check.switch_sign_changes.all() for check in certificate.control_checks)
    )


def refine(search: Search, schedule: Schedule) -> Schedule | None:
    """``schedule`` after Newton's method on its optimality conditions
    (:func:`~lagbang.optimize._kkt.solve_kkt`) at ``search.final_options``; None where
    it does not apply."""
    tolerances = search.final_options
    problem = search.problem(schedule, tolerances)
    T = schedule.to_vector()
    try:
        r, J = problem.residual_and_jacobian(T)
        outcome = solve_kkt(problem, T, r, J, tolerances["tol"])
    except FloatingPointError:
        return None
    logger.debug("KKT refinement: %s", "not applicable" if outcome is None else outcome.status)
    return None if outcome is None else schedule.with_vector(outcome.T)


def costate_schedule(certificate: Certificate, limit: int) -> Schedule | None:
    r"""Step 5, first try: every failing control replaced by the bang-bang control
    its switching function asks for (eq. 2.10): the lower bound where
    :math:`\sigma_j > 0`, the upper where :math:`\sigma_j < 0`, switching at its
    zero crossings. ``None`` when no control fails or the switches exceed ``limit``.

    This moves the trajectory (the target must be reached again), but it
    corrects a control that is on the wrong bound for a whole arc in one go,
    e.g. a wrong initial sign, which inserting switch pairs cannot.
    """
    schedule = certificate.schedule
    initial = schedule.initial.copy()
    switches = list(schedule.switch_times)
    changed = False
    for j, check in enumerate(certificate.control_checks):
        if not check.violation_intervals and not check.missing_switches.size:
            continue
        sigma = certificate.switching_functions[:, j]
        significant = np.flatnonzero(np.abs(sigma) > 1e-6 * check.scale)
        crossings = check.zero_crossings[
            (check.zero_crossings > 0.0) & (check.zero_crossings < schedule.final_time)
        ]
        if not significant.size or crossings.size > limit:
            continue
        initial[j] = -1 if sigma[significant[0]] > 0.0 else 1
        switches[j] = np.sort(crossings)
        changed = True
    return Schedule(initial, switches, schedule.final_time) if changed else None


def grow(schedule: Schedule, certificate: Certificate, limit: int) -> Schedule | None:
    """Step 5: insert a coincident switch pair where the certificate says a control
    should flip; ``None`` when nothing can be added."""
    switches = [list(t) for t in schedule.switch_times]
    grown = False
    for j, check in enumerate(certificate.control_checks):
        at = list(check.missing_switches)
        if check.sign_violation > 0.0 and not at:
            at = [check.worst_time]
        for t in at[:1]:
            if len(switches[j]) + 2 > limit or not 0.0 < t < schedule.final_time:
                continue
            switches[j] = sorted(switches[j] + [float(t), float(t)])
            grown = True
    if not grown:
        return None
    return Schedule(schedule.initial, switches, schedule.final_time)
