r"""Default method: constrained Gauss-Newton on the full terminal Jacobian.

Each iteration solves, exactly, the linearised problem on the same constraint
set as the thesis (eq. 3.3):

.. math::

    \min_d \tfrac12 |r + J d|^2 + \tfrac12 \mu |d|^2
    \quad \text{s.t.} \quad N (T + d) \le b ,

a least-squares problem with linear inequality constraints (LSI). When the
unconstrained minimiser (LAPACK's QR least squares, ``dgels``) is admissible,
as it usually is, it is the solution; otherwise the problem is reduced to a
least-distance problem and solved by non-negative least squares
(:func:`scipy.optimize.nnls`), following Lawson & Hanson, *Solving Least
Squares Problems* (1974), ch. 23. The tiny damping :math:`\mu` makes the step
the minimum-norm Gauss-Newton step when there are more unknowns than states
(the usual case: a solution set, not a point). The step is then shortened by
backtracking until the cost decreases sufficiently (Armijo); only when no
shortening helps is :math:`\mu` raised, Levenberg-Marquardt style. With
``step_memory`` the backtracking of each iteration starts at the length
accepted in the previous one (doubled, up to the full step, when that was its
first trial): far from the target, where the linearisation holds over a
fraction of the step for iteration after iteration, this spares the rejected
full steps, each a simulation with sensitivities. The active
set is found by the subproblem in one go, and near a solution convergence is
quadratic. One iteration costs one simulation with sensitivities, of the full
step (whose Jacobian the next iteration needs when the step is taken, as it
usually is), plus state-only simulations for backtracking and, when a shorter
step is taken, one more with sensitivities there. When the caller does not
need the Jacobian at the solution and the linearisation predicts that the full
step converges, that step is simulated without sensitivities: where it
converges, the solve ends there (the polish of :func:`lagbang.minimum_time`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dgels
from scipy.optimize import nnls

from ._problem import Outcome, SwitchingTimeProblem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

#: Relative damping of the Gauss-Newton subproblem (scaled by max column norm of J squared).
BASE_DAMPING = 1e-10
#: Armijo sufficient-decrease factor.
ARMIJO = 1e-4
#: Longest change of any switch time in one step, relative to t_f.
MAX_STEP = 1.0
#: Step halvings tried before the damping is raised.
HALVINGS = 12
#: A step whose predicted decrease is below this fraction of the cost means a
#: stationary point (above the cost's integration noise; docs/tuning.md).
NEGLIGIBLE_DECREASE = 1e-7
#: Stop when the cost has not fallen below CREEP_FACTOR times its value
#: CREEP_ITERATIONS iterations ago (Gauss-Newton near a solution is much faster).
CREEP_ITERATIONS, CREEP_FACTOR = 5, 0.5
#: Without ``final_jacobian``, a full step whose linearised terminal error is at most
#: this fraction of ``tol`` is tried by a state-only simulation (it converges: the
#: linearisation's error is second order in the step).
PREDICTED_CONVERGENCE = 0.1
CONVERGED = "terminal error below tolerance"
STATIONARY = (
    "constrained stationary point: no admissible change of the switch times "
    "reduces the terminal error; change the initial signs or add switches"
)


def constrained_least_squares(E: Matrix, f: Vector, G: Matrix, h: Vector) -> Vector | None:
    """Solve ``min |E d - f|`` subject to ``G d >= h``, ``E`` of full column rank.

    Returns ``None`` when the constraints are infeasible.
    """
    # The unconstrained minimiser (LAPACK's QR least squares, no Python wrapper)
    # solves the problem when it is admissible, as it usually is: the reduction
    # below gives the same point (h_hat <= 0) at ten times the cost.
    _, solution, info = dgels(E, f)
    if info == 0 and (G @ solution[: E.shape[1]] >= h).all():
        return solution[: E.shape[1]]
    Q, R = np.linalg.qr(E)
    Rinv = np.linalg.solve(R, np.eye(R.shape[0]))
    q = Q.T @ f
    G_hat = G @ Rinv
    h_hat = h - G_hat @ q
    if h_hat.size == 0 or np.all(h_hat <= 0.0):
        y = np.zeros(R.shape[0])
    else:
        A = np.vstack([G_hat.T, h_hat[None, :]])
        rhs = np.zeros(A.shape[0])
        rhs[-1] = 1.0
        u, _ = nnls(A, rhs, maxiter=50 * A.shape[1])
        residual = A @ u - rhs
        if abs(residual[-1]) < 1e-14:
            return None
        y = -residual[:-1] / residual[-1]
    return Rinv @ (y + q)


def solve_gauss_newton(
    problem: SwitchingTimeProblem,
    T0: Vector,
    tol: float,
    gtol: float,
    maxiter: int,
    final_jacobian: bool = True,
    step_memory: bool = False,
    jacobian: Matrix | None = None,
) -> Outcome:
    """Constrained Gauss-Newton with backtracking from ``T0``; see the module docstring.

    With ``final_jacobian`` False the outcome may carry no Jacobian (a last step
    confirmed by a state-only simulation). With ``step_memory`` an iteration's
    first trial step length is the previous iteration's accepted one (doubled
    when that was its first trial, at most 1). A given ``jacobian`` (weighted, at
    ``T0``) takes the first step, and ``T0`` is simulated state only; a start that
    converges at once then returns no Jacobian.
    """
    N, b = problem.normals, problem.offsets
    T = T0.copy()
    history = [T.copy()]
    try:
        if jacobian is not None:  # the first step from the given Jacobian
            r, J = problem.residual(T), jacobian
        if jacobian is None or not np.isfinite(r).all():  # (a diverging start: simulate it)
            r, J = problem.residual_and_jacobian(T)
            jacobian = None
    except FloatingPointError as error:
        return Outcome(T, np.full(problem.target.size, np.inf), "stalled", str(error), 0, history)
    n, p = r.size, T.size
    # the subproblem's matrix [J; sqrt(mu) I] and right-hand side [-r; 0], filled in place
    E, f = np.zeros((n + p, p)), np.zeros(n + p)
    diagonal, G = (np.arange(n, n + p), np.arange(p)), -N
    costs: list[float] = []
    first_alpha = 1.0  # first trial step length (below 1 only with step_memory)
    for iteration in range(maxiter):
        cost = 0.5 * float(r @ r)
        if math.sqrt(2.0 * cost) <= tol:
            simulated = iteration > 0 or jacobian is None  # J from a simulation at T
            return Outcome(
                T, r, "converged", CONVERGED, iteration, history, J if simulated else None
            )
        costs.append(cost)
        if len(costs) > CREEP_ITERATIONS and cost > CREEP_FACTOR * costs[-1 - CREEP_ITERATIONS]:
            return Outcome(
                T,
                r,
                "stalled",
                f"the cost (half the squared terminal error) fell by less than "
                f"{1 - CREEP_FACTOR:.0%} in {CREEP_ITERATIONS} iterations: this structure "
                "creeps towards a point "
                "that does not reach the target; change the initial signs or add switches",
                iteration,
                history,
            )
        with np.errstate(over="ignore"):  # a huge J gives mu = inf: no step, 'stalled'
            mu = BASE_DAMPING * max(float((J * J).sum(axis=0).max()), 1e-12)
        step = None
        while step is None and mu < 1e20:
            E[:n], E[diagonal], f[:n] = J, math.sqrt(mu), -r
            d = constrained_least_squares(E, f, G, N @ T - b)
            if d is None:
                return Outcome(
                    T, r, "stalled", "linearised constraints became infeasible", iteration, history
                )
            if math.sqrt(float(d @ d)) <= gtol * (math.sqrt(float(T @ T)) + gtol):
                return Outcome(T, r, "stationary", STATIONARY, iteration, history)
            longest = float(abs(d).max())
            if longest > MAX_STEP * T[-1]:  # a near-singular J: stay where it is valid
                d = d * (MAX_STEP * T[-1] / longest)
            linear = r + J @ d
            predicted = cost - 0.5 * float(linear @ linear)
            if predicted <= NEGLIGIBLE_DECREASE * cost:
                return Outcome(T, r, "stationary", STATIONARY, iteration, history)
            # the full step is usually taken: simulate it with its Jacobian, unless it is
            # predicted to converge where no Jacobian is wanted
            confirm = not final_jacobian and (
                math.sqrt(float(linear @ linear)) <= PREDICTED_CONVERGENCE * tol
            )
            alpha = 1.0 if confirm else first_alpha
            for halving in range(HALVINGS):
                trial = problem.feasible(T + alpha * d)
                J_trial = None
                if halving == 0 and not confirm:
                    try:
                        r_trial, J_trial = problem.residual_and_jacobian(trial)
                    except FloatingPointError:  # diverging dynamics: reject the step
                        r_trial = np.full(problem.target.size, np.inf)
                else:
                    r_trial = problem.residual(trial)
                if halving == 0 and confirm and math.sqrt(float(r_trial @ r_trial)) <= tol:
                    history.append(trial.copy())
                    return Outcome(trial, r_trial, "converged", CONVERGED, iteration + 1, history)
                if 0.5 * float(r_trial @ r_trial) <= cost - ARMIJO * alpha * predicted:
                    step = trial
                    if step_memory:
                        first_alpha = min(1.0, 2.0 * alpha) if halving == 0 else alpha
                    break
                alpha *= 0.5
            mu *= 100.0
        if step is None:
            return Outcome(
                T, r, "stalled", "no step reduces the terminal error", iteration, history
            )
        T = step
        history.append(T.copy())
        if J_trial is not None:
            r, J = r_trial, J_trial
            continue
        try:
            r, J = problem.residual_and_jacobian(T)
        except FloatingPointError as error:  # its state was finite, its sensitivities are not
            return Outcome(T, r_trial, "stalled", str(error), iteration + 1, history)
    return Outcome(
        T, r, "iteration_limit", f"no convergence in {maxiter} iterations", maxiter, history
    )
