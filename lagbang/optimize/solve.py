"""Public entry point of the switching-time engine: :func:`solve_switching_times`."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._budget import time_budget
from .._threads import single_threaded_blas
from .._validation import as_array, as_vector, count, optional_duration, positive_number
from ..exceptions import InvalidInputError, OutOfTime
from ..schedule import Schedule
from ..simulate import check_schedule
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem
from ._gauss_newton import solve_gauss_newton
from ._problem import Outcome, SwitchingTimeProblem
from ._rosen import solve_rosen
from .options import GaussNewtonOptions, ProjectionOptions

Vector = NDArray[np.float64]

#: Names accepted by ``method``.
METHODS = ("gauss-newton", "seed", "steepest")


@dataclass(frozen=True)
class SwitchingTimeResult:
    """Outcome of :func:`solve_switching_times`.

    Attributes
    ----------
    schedule : Schedule
        The final schedule (the best one found, even when ``success`` is False).
    success : bool
        True only when the terminal error is below ``tol``.
    status : str
        ``"converged"``, ``"stationary"`` (a constrained stationary point that
        misses the target), ``"stalled"``, ``"iteration_limit"`` or
        ``"time_limit"`` (``max_time`` spent).
    message : str
        Human-readable reason, with what to change when it failed.
    cost : float
        :math:`C = \\tfrac12 |X(t_f) - X_d|^2` (eq. 2.11), weighted.
    terminal_error : ndarray, shape (n,)
        :math:`X(t_f) - X_d`, unweighted.
    iterations : int
        Outer iterations (one search direction each).
    history : list of ndarray
        The T vector (eq. 3.1) at the start and after every iteration.
    simulations : int
        Number of system simulations, the main cost.
    wall_time : float
        Seconds spent in the solve.
    method : str
        The method used.
    terminal_jacobian : ndarray, shape (n, p), or None
        :math:`\\partial X(t_f)/\\partial T` at ``schedule`` (eqs. 2.14-2.16,
        unweighted, at the solve's ``rtol``/``atol``) when Gauss-Newton converged
        there, from its last simulation (always, unless
        ``GaussNewtonOptions.final_jacobian`` was False); else None.
    """

    schedule: Schedule
    success: bool
    status: str
    message: str
    cost: float
    terminal_error: Vector
    iterations: int
    history: list[Vector] = field(repr=False)
    simulations: int
    wall_time: float
    method: str
    terminal_jacobian: NDArray[np.float64] | None = field(default=None, repr=False)


@single_threaded_blas
def solve_switching_times(
    system: ControlAffineSystem,
    x0: ArrayLike,
    target: ArrayLike,
    guess: Schedule,
    *,
    method: str = "gauss-newton",
    tol: float = 1e-9,
    gtol: float = 1e-12,
    maxiter: int | None = None,
    weights: ArrayLike | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    max_time: float | None = None,
    options: GaussNewtonOptions | ProjectionOptions | None = None,
) -> SwitchingTimeResult:
    r"""Drive the terminal error to zero by adjusting the switch times and :math:`t_f`.

    Minimises :math:`C(T) = \tfrac12 |X(t_f) - X_d|^2` (eq. 2.11) over the
    switching-time vector T (eq. 3.1) subject to the ordering constraints
    :math:`0 \le t_{r1} \le \dots \le t_{r,ns_r} \le t_f` of every control
    (eq. 3.3). The initial signs and the number of switches of ``guess`` are
    kept; switches may slide to 0, to :math:`t_f` or onto each other.

    Parameters
    ----------
    system
        The system; ``guess`` must have ``system.n_controls`` controls.
    x0, target : array_like, shape (n,)
        Initial and desired final state.
    guess
        Starting schedule (it must satisfy the constraints; any
        :class:`Schedule` does).
    method
        ``"gauss-newton"`` (default): constrained Gauss-Newton on the full
        terminal Jacobian, each step an exact LSI subproblem, with backtracking.
        ``"seed"``: the thesis's algorithm (gradient projection, DFP, golden
        section). ``"steepest"``: the same with steepest-descent directions.
    tol
        Success when :math:`|X(t_f) - X_d|` (weighted) is below ``tol``.
    gtol
        Stationarity tolerance: projected-gradient norm (seed, steepest) or
        relative step length (Gauss-Newton).
    maxiter
        Iteration limit; default 100 for Gauss-Newton, 2000 otherwise.
    weights : array_like, shape (n,), optional
        Residual weights (e.g. to balance positions and velocities); default 1.
    rtol, atol
        Integrator tolerances.
    max_time
        Wall-time budget [s], checked before every simulation and at every
        integrator step: when it is spent the solve stops with status
        ``"time_limit"`` and the best schedule evaluated. Default: no budget.
    options
        The method's own options: a :class:`GaussNewtonOptions` for
        ``"gauss-newton"``, a :class:`ProjectionOptions` for ``"seed"`` and
        ``"steepest"``; default that class's defaults.

    Returns
    -------
    SwitchingTimeResult
        Non-convergence is reported through ``success``/``status``/``message``,
        never raised.
    """
    if method not in METHODS:
        raise InvalidInputError("method", f"unknown method {method!r}; choose one of {METHODS}")
    kind = GaussNewtonOptions if method == "gauss-newton" else ProjectionOptions
    if options is None:
        options = kind()
    elif not isinstance(options, kind):
        raise InvalidInputError(
            "options", f"method={method!r} takes lagbang.{kind.__name__}, got {options!r}"
        )
    check_schedule(system, guess, "guess", moving=True)
    x0v = as_vector(x0, "x0", system.n_states)
    target_v = as_vector(target, "target", system.n_states)
    w = (
        np.ones(system.n_states)
        if weights is None
        else as_vector(weights, "weights", system.n_states)
    )
    for name, value in (
        ("tol", tol),
        ("gtol", gtol),
        ("rtol", rtol),
        ("atol", atol),
    ):
        positive_number(value, name)
    optional_duration(max_time, "max_time", zero=True)
    if maxiter is not None:
        count(maxiter, "maxiter")
    start_jacobian = None
    if isinstance(options, GaussNewtonOptions) and options.jacobian is not None:
        start_jacobian = as_array(options.jacobian, "options.jacobian")
        shape = (system.n_states, guess.to_vector().size)
        if start_jacobian.shape != shape or not np.isfinite(start_jacobian).all():
            raise InvalidInputError(
                "options.jacobian",
                f"must be a finite array of shape {shape}, got {start_jacobian.shape}",
            )
        start_jacobian = w[:, None] * start_jacobian
    if isinstance(options, ProjectionOptions):
        positive_number(options.active_tol, "options.active_tol")
    start = time.perf_counter()
    deadline = math.inf if max_time is None else start + float(max_time)
    problem = SwitchingTimeProblem(
        system, x0v, target_v, guess, w, rtol=rtol, atol=atol, deadline=deadline
    )
    T0 = guess.to_vector()
    try:
        with time_budget(max_time):  # also inside each simulation
            if isinstance(options, GaussNewtonOptions):
                outcome = solve_gauss_newton(
                    problem,
                    T0,
                    tol,
                    gtol,
                    100 if maxiter is None else maxiter,
                    options.final_jacobian,
                    options.step_memory,
                    start_jacobian,
                )
            else:
                outcome = solve_rosen(
                    problem,
                    T0,
                    method == "seed",
                    tol,
                    gtol,
                    2000 if maxiter is None else maxiter,
                    options.active_tol,
                )
    except OutOfTime:
        T, r = problem.best[:2] if problem.best else (T0, np.full(target_v.size, np.inf))
        budget = "the caller's time budget" if max_time is None else f"max_time={max_time} s"
        outcome = Outcome(
            T,
            r,
            "time_limit",
            f"stopped at the time budget {budget} after {problem.simulations} "
            "simulations: raise it, or start nearer the target",
            max(problem.jacobians - 1, 0),  # one Jacobian per iteration, plus the start's
            [T0, T],
        )
    elapsed = time.perf_counter() - start
    return SwitchingTimeResult(
        schedule=problem.schedule(outcome.T),
        success=outcome.status == "converged",
        status=outcome.status,
        message=outcome.message,
        cost=0.5 * float(outcome.residual @ outcome.residual),
        terminal_error=outcome.residual / w,
        iterations=outcome.iterations,
        history=outcome.history,
        simulations=problem.simulations,
        wall_time=elapsed,
        method=method,
        terminal_jacobian=None if outcome.jacobian is None else outcome.jacobian / w[:, None],
    )
