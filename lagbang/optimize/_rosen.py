r"""The thesis's algorithm (Fig. 3.3): Rosen's gradient projection with an active
set, Davidon-Fletcher-Powell directions (eq. 2.20) restarted whenever the active
set changes, and a golden-section line search limited by the nearest inactive
constraint (eqs. 3.12-3.15). With ``quasi_newton=False`` the direction is the
projected steepest descent (Ex. 2.1 a).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize_scalar

from ._active_set import (
    active_constraints,
    independent,
    multipliers,
    projection,
    step_limit,
)
from ._problem import Outcome, SwitchingTimeProblem

Vector = NDArray[np.float64]


def solve_rosen(
    problem: SwitchingTimeProblem,
    T0: Vector,
    quasi_newton: bool,
    tol: float,
    gtol: float,
    maxiter: int,
    active_tol: float,
) -> Outcome:
    """Run constrained switching-time iteration from ``T0``; see the module docstring."""
    N, b = problem.normals, problem.offsets
    T = T0.copy()
    history = [T.copy()]
    r, J = problem.residual_and_jacobian(T)
    g = J.T @ r
    cost = 0.5 * float(r @ r)
    active = independent(N, active_constraints(N, b, T, active_tol))
    H = np.eye(T.size)
    previous: tuple[list[int], Vector, Vector] | None = None  # (active, T, Pg) of last step
    pinned: set[int] = set()  # constraints that blocked a zero-length step: not dropped
    iteration = 0
    while iteration <= maxiter:
        if np.linalg.norm(r) <= tol:
            return Outcome(T, r, "converged", "terminal error below tolerance", iteration, history)
        # Constraint-drop test (Kirk; eq. 3.11 and the beta test).
        while True:
            P, gram_inv = projection(N, active)
            Pg = P @ g
            R = multipliers(N, active, gram_inv, g)
            R[[k for k, i in enumerate(active) if i in pinned]] = -np.inf
            if R.size == 0 or R.max() <= 0.0:
                break
            beta = float(np.abs(gram_inv).sum(axis=1).max())
            if np.linalg.norm(Pg) > gtol and R.max() <= beta:
                break
            del active[int(np.argmax(R))]
        if np.linalg.norm(Pg) <= gtol:
            return Outcome(
                T,
                r,
                "stationary",
                "constrained stationary point: the projected gradient vanishes but the "
                "terminal error does not; change the initial signs or add switches",
                iteration,
                history,
            )
        if iteration == maxiter:
            break
        if quasi_newton and previous is not None and previous[0] == active:
            s, y = T - previous[1], Pg - previous[2]
            Hy = H @ y
            if s @ y > 0.0 and y @ Hy > 0.0:
                H = H + np.outer(s, s) / (s @ y) - np.outer(Hy, Hy) / (y @ Hy)  # eq. 2.20
            else:
                H = np.eye(T.size)
        else:
            H = np.eye(T.size)
        direction = -H @ Pg
        if direction @ g >= 0.0:
            H = np.eye(T.size)
            direction = -Pg
        previous = (list(active), T.copy(), Pg)
        inactive = [i for i in range(N.shape[0]) if i not in active]
        delta_max, blocking = step_limit(N, b, T, direction, inactive)
        if blocking is not None and delta_max <= 1e-14 * (1.0 + np.linalg.norm(T)):
            # A constraint with zero slack blocks the direction: make it active, retry.
            active, previous = independent(N, active + [blocking]), None
            pinned.add(blocking)
            continue
        delta, at_limit = _line_search(
            _cost_along(problem, T, direction), cost, delta_max, T, direction, problem, g
        )
        if delta <= 0.0 and not np.allclose(direction, -Pg):
            # The quasi-Newton direction failed: restart DFP from steepest descent.
            H, direction = np.eye(T.size), -Pg
            delta_max, blocking = step_limit(N, b, T, direction, inactive)
            delta, at_limit = _line_search(
                _cost_along(problem, T, direction), cost, delta_max, T, direction, problem, g
            )
        if delta <= 0.0:
            return Outcome(T, r, "stalled", "line search found no decrease", iteration, history)
        T = problem.feasible(T + delta * direction)
        history.append(T.copy())
        r, J = problem.residual_and_jacobian(T)
        g, cost = J.T @ r, 0.5 * float(r @ r)
        active = independent(N, active_constraints(N, b, T, active_tol))
        if at_limit and blocking is not None and blocking not in active:
            active = independent(N, active + [blocking])
        pinned.clear()
        iteration += 1
    return Outcome(
        T, r, "iteration_limit", f"no convergence in {maxiter} iterations", maxiter, history
    )


def _cost_along(
    problem: SwitchingTimeProblem, T: Vector, direction: Vector
) -> Callable[[float], float]:
    """The cost as a function of the step length along ``direction`` from ``T``."""

    def phi(step: float) -> float:
        return problem.cost(problem.feasible(T + step * direction))

    return phi


def _line_search(
    phi: Callable[[float], float],
    cost: float,
    delta_max: float,
    T: Vector,
    direction: Vector,
    problem: SwitchingTimeProblem,
    gradient: Vector,
) -> tuple[float, bool]:
    """Step length along ``direction``; second value: the constraint was reached.

    Follows Fig. 3.3: try the full step to the nearest constraint; keep it when
    the cost still decreases there (eq. 3.15), else bracket by halving and refine
    by golden section. Without a constraint ahead, bracket by doubling from a
    small step (the thesis's doubling rule) and refine by golden section.
    """
    if np.isfinite(delta_max):
        at_max = phi(delta_max)
        if at_max < cost:
            T_max = problem.feasible(T + delta_max * direction)
            r, J = problem.residual_and_jacobian(T_max)
            if direction @ (J.T @ r) <= 0.0:
                return delta_max, True
        return _golden(phi, 0.0, delta_max, cost, at_max), False
    scale = max(float(np.linalg.norm(T)), 1.0) / max(float(np.linalg.norm(direction)), 1e-300)
    delta = 1e-3 * scale
    value = phi(delta)
    if value >= cost:
        return _golden(phi, 0.0, delta, cost, value), False
    lo, mid, f_mid = 0.0, delta, value
    for _ in range(200):
        hi = 2.0 * mid
        f_hi = phi(hi)
        if f_hi >= f_mid:
            return _refine(phi, lo, mid, hi), False
        lo, mid, f_mid = mid, hi, f_hi
    return mid, False


def _golden(
    phi: Callable[[float], float], lo: float, hi: float, f_lo: float, f_hi: float
) -> float:
    """Minimise ``phi`` on ``[lo, hi]``: bisect towards the lower end until a point
    lies below both ends, then refine that bracket by golden section."""
    start, f_start = lo, f_lo
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = phi(mid)
        if f_mid < min(f_lo, f_hi):
            return _refine(phi, lo, mid, hi)
        if f_lo <= f_hi:
            hi, f_hi = mid, f_mid
        else:
            lo, f_lo = mid, f_mid
    return hi if f_hi < f_start else start


def _refine(phi: Callable[[float], float], lo: float, mid: float, hi: float) -> float:
    """Golden-section search (SciPy) inside the bracket ``lo < mid < hi``."""
    try:
        result = minimize_scalar(phi, bracket=(lo, mid, hi), method="golden")
    except ValueError:  # bracket lost to integration round-off: the middle is good enough
        return mid
    return float(np.clip(result.x, lo, hi))
