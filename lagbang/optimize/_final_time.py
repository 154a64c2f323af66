"""The SLSQP stage of the minimum-time search: minimise :math:`t_f` subject to the terminal
conditions and the ordering constraints (eq. 3.3), stopping where the search's integration
tolerance can resolve no more."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from ..exceptions import OutOfTime
from ._kkt import kkt_multipliers
from ._problem import SwitchingTimeProblem

Vector = NDArray[np.float64]
#: Terminal error (n,) and terminal Jacobian (n, p) at a T vector, at the search's tolerances.
Evaluation = tuple[Vector, NDArray[np.float64]]

#: SLSQP has stalled when t_f changed by less than STALL_TF (relative) in
#: STALL_ITERATIONS iterations within STALL_ERROR [state units, max norm] of the
#: target (see :func:`minimise_final_time`; docs/tuning.md).
STALL_ITERATIONS, STALL_TF, STALL_ERROR = 3, 1e-8, 1e-6
#: SLSQP also stops within STALL_ERROR of the target at a KKT point to KKT_TOL
#: (:func:`exact_kkt_point`; docs/tuning.md).
KKT_TOL = 1e-9
#: SLSQP minimises t_f min(1, OBJECTIVE_SCALE / t_f0), t_f0 [s] its start's (docs/tuning.md).
OBJECTIVE_SCALE = 3.0


@dataclass
class _Progress:
    """What :func:`minimise_final_time`'s callbacks know of the run so far."""

    #: the latest iterate, kept if a trial point diverges
    last: Vector
    #: t_f of every iterate [s]
    final_times: list[float] = field(default_factory=list)
    #: the latest iterate is within STALL_ERROR and moved t_f by at most STALL_TF
    resolved: bool = False
    #: evaluations of the line search from the latest iterate
    trials: int = 0
    #: a stall rule ended the run
    stalled: bool = False
    #: the problem has event margins (inequalities besides the ordering)
    bounded: bool = False


class _BelowResolution(Exception):
    """Raised in :func:`minimise_final_time` when SLSQP line-searches below the
    search's resolution."""


def minimise_final_time(
    problem: SwitchingTimeProblem,
    T0: Vector,
    maxiter: int,
    evaluated: Evaluation | None = None,
) -> tuple[Vector, int, bool, Evaluation | None]:
    """Minimise t_f = T[-1] s.t. X(t_f) = X_d and N T <= b (eq. 3.3) with SciPy's SLSQP.

    The objective is :math:`t_f` scaled by min(1, :data:`OBJECTIVE_SCALE` / t_f0)
    (t_f0 the start's, in seconds): its scale sets the length of SLSQP's first steps.

    ``evaluated``, the residual and Jacobian at ``T0`` (unit weights, the
    problem's tolerances), spares that first simulation.

    Besides SLSQP's own tests, it stops at the first iterate that misses the
    target by at most :data:`STALL_ERROR` where :math:`t_f` has changed by less
    than :data:`STALL_TF` (relative) over the last :data:`STALL_ITERATIONS`
    iterations: SLSQP's tolerance is tighter than the search integration can
    resolve, and at the optimum it could line search for hundreds of
    iterations (seen on UR5: 200 iterations, 1217 simulations, 11 s). For the
    same reason it also stops at an iterate within :data:`STALL_ERROR` that
    moved :math:`t_f` by at most :data:`STALL_TF` (relative) when the line
    search from it takes :data:`STALL_ITERATIONS` evaluations: it backtracks
    below the integration's resolution (seen on Ex. 5.2: 15 evaluations at
    :math:`t_f` = 1.964415 s for one iteration). And it stops at the first
    iterate within :data:`STALL_ERROR` that is a KKT point to round-off
    (:func:`exact_kkt_point`): on Ex. 5.2 from its guess, the iterate that misses by
    4e-7 where SLSQP took two more iterations to reach 3e-15.

    A trial point whose dynamics diverge, or the problem's deadline, ends the
    minimisation at the last iterate.

    Returns
    -------
    T : ndarray
        The last iterate.
    iterations : int
    converged : bool
        Whether SLSQP ended at an optimum (its own test, a stall rule or a KKT point).
    evaluation : tuple or None
        The residual and Jacobian at ``T`` when SLSQP simulated it there.
    """
    cache: dict[bytes, Evaluation] = {} if evaluated is None else {T0.tobytes(): evaluated}
    progress = _Progress(T0)

    def evaluate(T: Vector) -> tuple[Vector, NDArray[np.float64]]:
        key = T.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.residual_and_jacobian(T)
            progress.trials += 1
            if progress.resolved and progress.trials >= STALL_ITERATIONS:
                raise _BelowResolution
        return cache[key]

    def stop_early(T: Vector) -> None:
        final_time = float(T[-1])
        settled = abs(final_time - float(progress.last[-1])) <= STALL_TF * final_time
        progress.last = np.array(T)
        final_times = progress.final_times
        final_times.append(final_time)
        window = len(final_times) > STALL_ITERATIONS and (
            abs(final_time - final_times[-1 - STALL_ITERATIONS]) <= STALL_TF * final_time
        )
        # the iterate's residual: SciPy has simulated it (the constraint Jacobian of the
        # next iteration) before the callback; else simulated only when a stall test needs it
        known = settled or window or T.tobytes() in cache
        near = known and float(abs(evaluate(T)[0]).max()) <= STALL_ERROR
        if near and progress.bounded:  # the stall rules know only the ordering: margins kept first
            near = float(margins(T)[0].min(initial=0.0)) >= -STALL_ERROR
        progress.resolved, progress.trials = settled and near, 0
        if near and (window or exact_kkt_point(T, evaluate(T)[1], N, b)):
            progress.stalled = True
            raise StopIteration  # SciPy ends SLSQP at this iterate

    gradient = np.zeros(T0.size)  # of the objective t_f min(1, OBJECTIVE_SCALE / t_f0)
    gradient[-1] = min(1.0, OBJECTIVE_SCALE / float(T0[-1]))
    N, b = problem.normals, problem.offsets
    constraints = [
        {"type": "eq", "fun": lambda T: evaluate(T)[0], "jac": lambda T: evaluate(T)[1]},
        {"type": "ineq", "fun": lambda T: b - N @ T, "jac": lambda T: -N},
    ]

    def margins(T: Vector) -> tuple[Vector, NDArray[np.float64]]:
        evaluate(T)  # one simulation per point for the equalities and the margins
        found = problem.margins(T)
        assert found is not None
        return found

    try:
        evaluate(T0)
        if problem.margins(T0) is not None:
            progress.bounded = True
            constraints.append(
                {"type": "ineq", "fun": lambda T: margins(T)[0], "jac": lambda T: margins(T)[1]}
            )
        solution = minimize(
            lambda T: gradient[-1] * T[-1],
            T0,
            jac=lambda T: gradient,
            method="SLSQP",
            constraints=constraints,
            callback=stop_early,
            options={"maxiter": maxiter, "ftol": 1e-12},
        )
    except (FloatingPointError, OutOfTime):  # diverged, or out of time: the last iterate
        last = progress.last
        return last, len(progress.final_times), False, cache.get(last.tobytes())
    except _BelowResolution:
        last = progress.last
        return last, len(progress.final_times), True, cache.get(last.tobytes())
    T = solution.x
    converged = bool(solution.success or progress.stalled)
    return T, int(solution.nit), converged, cache.get(T.tobytes())


def exact_kkt_point(T: Vector, J: NDArray[np.float64], N: NDArray[np.float64], b: Vector) -> bool:
    r"""Whether T is a KKT point of min :math:`t_f` s.t. :math:`X(t_f) = X_d`, N T <= b.

    The gradient :math:`e_p` of :math:`t_f = T_p` must lie in the span of the
    terminal Jacobian's rows ``J`` (n, p) and the normals of the active
    constraints, :math:`e_p + J^T \nu + N_a^T \mu = 0`, with :math:`\mu \ge 0`
    (each active constraint holds :math:`t_f` down), all to :data:`KKT_TOL`.
    Where it lies in their span the linearisation has no direction that lowers
    :math:`t_f` and keeps the conditions and the active constraints:
    the rest of SLSQP's iterations would only shrink the terminal error, which
    the polish does at the caller's tolerances. Where a direction stays free
    (more unknowns than conditions, Ex. 5.1) the projected gradient only
    vanishes to the integration's noise, which is far above the tolerance.
    """
    multipliers, stationarity, _ = kkt_multipliers(T, J, N, b, KKT_TOL)
    return float(np.linalg.norm(stationarity)) <= KKT_TOL and bool(
        (multipliers[J.shape[0] :] >= -KKT_TOL).all()
    )
