r"""Newton's method on the optimality conditions of one switching structure.

At a schedule that reaches the target, a minimum of :math:`t_f = T_p` over the
switching-time vector subject to :math:`X(t_f) = X_d` and the active ordering
constraints :math:`N_a T = b_a` (eq. 3.3) satisfies

.. math:: e_p + J^T \nu + N_a^T \mu = 0 ,

the certificate's conditions that every :math:`\sigma_j` vanish at its switches
and :math:`H(t_f) = 0` (:mod:`lagbang.certificate`). With :math:`Z` an
orthonormal basis of the null space of :math:`A = [J; N_a]` they reduce to
:math:`g = Z^T e_p = 0`. One iteration:

1. the multipliers :math:`(\nu, \mu)`, least squares of :math:`A^T \lambda = -e_p`;
2. the reduced Hessian of the Lagrangian, :math:`H = Z^T \nabla^2(\nu^T X(t_f)) Z`,
   by forward differences of its gradient :math:`J^T \nu` along each column of
   :math:`Z` (one simulation with sensitivities each);
3. the tangent Newton step :math:`-Z H^{-1} g`, then Gauss-Newton back onto
   :math:`X(t_f) = X_d` (its minimum-norm correction is normal to the tangent).

Near a strict local minimum (:math:`H` positive definite) it converges
quadratically. :func:`lagbang.minimum_time` runs it at the caller's tolerances
on a schedule whose certificate fails by little: SLSQP stops at the resolution
of the search's loose tolerances, where the switches can sit a few 1e-6 (of
:math:`\sigma`'s scale) off the zeros of :math:`\sigma`, just above the
certificate's tolerance.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from ._active_set import active_constraints, step_limit
from ._gauss_newton import solve_gauss_newton
from ._problem import Outcome, SwitchingTimeProblem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

#: Newton iterations at most.
KKT_ITERATIONS = 3
#: Stationarity :math:`\|e_p + J^T \nu + N_a^T \mu\|_\infty` (dimensionless: jumps of H)
#: at which the iterations stop.
KKT_STATIONARITY = 1e-11
#: Gauss-Newton iterations allowed to restore the terminal condition after a step.
RESTORATION_ITERATIONS = 5
#: A constraint counts as active when its slack is below this times t_f.
ACTIVE_SLACK = 1e-9


def kkt_multipliers(
    T: Vector, jacobian: Matrix, normals: Matrix, offsets: Vector, slack_tol: float
) -> tuple[Vector, Vector, list[int]]:
    r"""Least-squares multipliers of :math:`e_p + J^T \nu + N_a^T \mu = 0`.

    Parameters
    ----------
    T : ndarray, shape (p,)
    jacobian : ndarray, shape (n, p)
        Terminal Jacobian at ``T``.
    normals, offsets
        The constraints :math:`N T \le b`.
    slack_tol
        Constraints with slack below ``slack_tol`` :math:`t_f` are active (:math:`N_a`).

    Returns
    -------
    multipliers : ndarray, shape (n + a,)
        :math:`\nu`, then :math:`\mu` of the active constraints.
    residual : ndarray, shape (p,)
        :math:`e_p + J^T \nu + N_a^T \mu` (zero at a KKT point).
    active : list of int
        The active constraints.
    """
    active = active_constraints(normals, offsets, T, slack_tol * float(T[-1]))
    A = np.vstack([jacobian, normals[active]])
    objective = np.zeros(T.size)
    objective[-1] = 1.0
    multipliers = cast(Vector, np.linalg.lstsq(A.T, -objective, rcond=None)[0])  # stubs
    return multipliers, objective + A.T @ multipliers, active


def solve_kkt(
    problem: SwitchingTimeProblem,
    T: Vector,
    residual: Vector,
    jacobian: Matrix,
    tol: float,
    iterations: int = KKT_ITERATIONS,
) -> Outcome | None:
    """Newton iterations on the optimality conditions from ``T``, which reaches the target.

    Parameters
    ----------
    problem
        The switching-time problem (unit weights) at the tolerances wanted.
    T : ndarray, shape (p,)
        Switch times and :math:`t_f` [s], within ``tol`` of the target.
    residual : ndarray, shape (n,)
    jacobian : ndarray, shape (n, p)
        Terminal error and Jacobian at ``T``.
    tol
        Terminal-error norm every iterate is brought back to.
    iterations
        Newton iterations at most.

    Returns
    -------
    Outcome or None
        The last iterate with its residual and Jacobian (status ``"converged"``
        when stationary to :data:`KKT_STATIONARITY`, else ``"iteration_limit"``),
        or None where Newton does not apply: no free direction (an isolated
        point), a reduced Hessian that is not positive definite (no strict
        minimum), or a step whose terminal error cannot be restored.
    """
    N, b = problem.normals, problem.offsets
    history = [T.copy()]
    r, J = residual, jacobian
    for iteration in range(iterations):
        multipliers, stationarity, active = kkt_multipliers(T, J, N, b, ACTIVE_SLACK)
        if float(abs(stationarity).max()) <= KKT_STATIONARITY:
            return Outcome(T, r, "converged", "stationary", iteration, history, J)
        Z = scipy.linalg.null_space(np.vstack([J, N[active]]))
        if Z.shape[1] == 0:
            return None
        inactive = [i for i in range(N.shape[0]) if i not in active]
        nu = multipliers[: J.shape[0]]
        hessian = np.empty((Z.shape[1], Z.shape[1]))
        for i, z in enumerate(Z.T):
            h = _difference_step(T, z, N, b, inactive, problem.rtol)
            if h is None:
                return None
            _, J_h = problem.residual_and_jacobian(T + h * z)
            hessian[:, i] = Z.T @ ((J_h - J).T @ nu) / h
        try:
            factor = scipy.linalg.cho_factor(0.5 * (hessian + hessian.T))
        except np.linalg.LinAlgError:
            return None
        step = -Z @ scipy.linalg.cho_solve(factor, Z[-1])  # Z[-1] = Z^T e_p
        limit, _ = step_limit(N, b, T, step, inactive)
        step *= min(1.0, 0.99 * limit)  # keep 1 % of the nearest inactive constraint's slack
        restored = solve_gauss_newton(
            problem, problem.feasible(T + step), tol, 1e-14, RESTORATION_ITERATIONS
        )
        if restored.status != "converged" or restored.jacobian is None:
            return None
        T, r, J = restored.T, restored.residual, restored.jacobian
        history.append(T.copy())
    return Outcome(T, r, "iteration_limit", "not yet stationary", iterations, history, J)


def _difference_step(
    T: Vector, z: Vector, N: Matrix, b: Vector, inactive: list[int], rtol: float
) -> float | None:
    """Signed difference step [s] along ``z``: ``sqrt(rtol) t_f`` (the Jacobian's
    relative noise is about ``rtol``), shortened to half the room to the nearest
    inactive constraint on the side with more room; None when there is none."""
    ahead, _ = step_limit(N, b, T, z, inactive)
    behind, _ = step_limit(N, b, T, -z, inactive)
    h = math.sqrt(rtol) * float(T[-1])
    if max(ahead, behind) < 1e-3 * h:
        return None
    return min(h, 0.5 * ahead) if ahead >= behind else -min(h, 0.5 * behind)
