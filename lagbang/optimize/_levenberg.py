r"""Default method: constrained Levenberg-Marquardt on the full terminal Jacobian.

Each iteration solves, exactly, the damped linearised problem on the same
constraint set as the thesis (eq. 3.3):

.. math::

    \min_d \tfrac12 |r + J d|^2 + \tfrac12 \mu |d|^2
    \quad \text{s.t.} \quad N (T + d) \le b ,

a least-squares problem with linear inequality constraints (LSI). It is
reduced to a least-distance problem and solved by non-negative least squares
(:func:`scipy.optimize.nnls`), following Lawson & Hanson, *Solving Least
Squares Problems*, ch. 23. Unlike gradient projection, the active set is found
by the subproblem in one go, and near a solution the step is Gauss-Newton's,
so convergence is quadratic. The damping :math:`\mu` follows the usual
gain-ratio rule (Nielsen).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import nnls

from ._problem import Outcome, SwitchingTimeProblem, feasible

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


def constrained_least_squares(E: Matrix, f: Vector, G: Matrix, h: Vector) -> Vector | None:
    """Solve ``min |E d - f|`` subject to ``G d >= h`` (``E`` of full column rank).

    Returns ``None`` when the constraints are infeasible.
    """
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


def solve_levenberg(
    problem: SwitchingTimeProblem,
    T0: Vector,
    tol: float,
    gtol: float,
    maxiter: int,
) -> Outcome:
    """Constrained Levenberg-Marquardt from ``T0``; see the module docstring."""
    N, b = problem.normals, problem.offsets
    T = T0.copy()
    history = [T.copy()]
    r, J = problem.residual_and_jacobian(T)
    mu = 1e-6 * max(float(np.max(np.sum(J * J, axis=0))), 1e-12)
    nu = 2.0
    for iteration in range(maxiter):
        cost = 0.5 * float(r @ r)
        if np.linalg.norm(r) <= tol:
            return Outcome(T, r, "converged", "terminal error below tolerance", iteration, history)
        p = T.size
        E = np.vstack([J, np.sqrt(mu) * np.eye(p)])
        f = np.concatenate([-r, np.zeros(p)])
        d = constrained_least_squares(E, f, -N, N @ T - b)
        if d is None:
            return Outcome(
                T, r, "stalled", "linearised constraints became infeasible", iteration, history
            )
        # Projected-gradient stationarity: the undamped step is (nearly) zero.
        if np.linalg.norm(d) <= gtol * (np.linalg.norm(T) + gtol) and mu < 1e-6:
            return Outcome(
                T,
                r,
                "stationary",
                "constrained stationary point: no admissible change of the switch times "
                "reduces the terminal error; change the initial signs or add switches",
                iteration,
                history,
            )
        trial = feasible(problem.template, T + d, problem.min_final_time)
        r_new, J_new = problem.residual_and_jacobian(trial)
        actual = cost - 0.5 * float(r_new @ r_new)
        linear = r + J @ d
        predicted = cost - 0.5 * float(linear @ linear) - 0.5 * mu * float(d @ d)
        rho = actual / predicted if predicted > 0.0 else -1.0
        if rho > 1e-4:
            T, r, J = trial, r_new, J_new
            history.append(T.copy())
            mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
        else:
            mu *= nu
            nu *= 2.0
            if mu > 1e20:
                return Outcome(
                    T, r, "stalled", "no step reduces the terminal error", iteration, history
                )
    return Outcome(
        T, r, "iteration_limit", f"no convergence in {maxiter} iterations", maxiter, history
    )
