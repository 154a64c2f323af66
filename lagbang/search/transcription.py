r"""The global phase of :func:`lagbang.minimum_time`: coarse direct transcriptions.

Piecewise-constant controls on :data:`INTERVALS` equal intervals of :math:`t_f`,
:data:`SUBSTEPS` classical Runge-Kutta steps per interval, minimise :math:`t_f`
subject to the discrete terminal state equalling the target (single shooting,
SciPy's SLSQP). The controls are free inside their box, so one solve moves between
switching structures that the switching-time problem keeps apart; the bang-bang
schedule with the same mean control per interval (:func:`bang_pattern`) seeds the
switching-time search, which refines it to exact switch times and certifies it.

The gradient is exact for the discrete problem
(:meth:`lagbang.ControlAffineSystem.rk4_shooting`, one compiled call for robots and
generated equations).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from ..schedule import Schedule
from ..system import ControlAffineSystem
from .problem import Search

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

#: Intervals of the coarse transcription, and SLSQP's iteration limit (docs/tuning.md).
INTERVALS, ITERATIONS = 20, 300
#: Share of a control's range within which a coarse control counts as at its bound
#: (:func:`bang_pattern`).
BANG_SHARE = 0.1
#: The time scale [s] of a system that has none (:meth:`ControlAffineSystem.time_scale`).
UNIT_SCALE = 1.0
#: A coarse solution seeds the search only if its terminal error is below this share
#: of the distance from the start to the target (docs/tuning.md).
MISS_SHARE = 0.1
#: The global phase stops at this share of the time left in the search's budget, so
#: that the generated starts keep the rest (docs/tuning.md).
BUDGET_SHARE = 0.25
#: The coarse t_f stays within a factor SPAN of its start (docs/tuning.md).
SPAN = 4.0
#: RK4 steps per interval (docs/tuning.md).
SUBSTEPS = 3


@dataclass(frozen=True)
class CoarseSolution:
    """A solved coarse transcription.

    Attributes
    ----------
    controls : ndarray, shape (N, m)
        The control on each interval.
    final_time : float
        :math:`t_f` [s].
    terminal_error : float
        Norm of the discrete terminal state minus the target (state units).
    iterations : int
        SLSQP iterations.
    success : bool
        Whether SLSQP reports convergence.
    """

    controls: Matrix
    final_time: float
    terminal_error: float
    iterations: int
    success: bool


class _Stopped(Exception):
    """The coarse solve is abandoned: its deadline passed, or its shooting diverged."""


def coarse_terminal(
    system: ControlAffineSystem, x0: Vector, controls: Matrix, final_time: float
) -> tuple[Vector, Matrix]:
    """The coarse transcription's terminal state and its Jacobian.

    Parameters
    ----------
    x0 : ndarray, shape (n,)
    controls : ndarray, shape (N, m)
        The control on each of ``N`` equal intervals of ``final_time`` [s], each
        integrated by :data:`SUBSTEPS` RK4 steps.

    Returns
    -------
    x_end : ndarray, shape (n,)
    jacobian : ndarray, shape (n, N m + 1)
        :math:`\\partial x_N / \\partial (u_{0,0}, ..., u_{0,m-1}, u_{1,0}, ..., t_f)`:
        the controls row by row, then :math:`t_f`.
    """
    N, m = controls.shape
    steps = N * SUBSTEPS
    x_end, by_step_u, by_h = system.rk4_shooting(
        x0, np.repeat(controls, SUBSTEPS, axis=0), final_time / steps
    )
    by_u = by_step_u.reshape(N, SUBSTEPS, len(x0), m).sum(axis=1)  # (N, n, m)
    return x_end, np.column_stack([by_u.transpose(1, 0, 2).reshape(len(x0), -1), by_h / steps])


def solve_coarse(
    system: ControlAffineSystem,
    x0: Vector,
    target: Vector,
    final_time: float,
    *,
    intervals: int = INTERVALS,
    iterations: int = ITERATIONS,
    tol: float = 1e-7,
    deadline: float = math.inf,
) -> CoarseSolution | None:
    """Minimum :math:`t_f` of the coarse transcription, by SLSQP from ``final_time`` [s]
    and the middle of the control box.

    Parameters
    ----------
    x0, target : ndarray, shape (n,)
    intervals, iterations
        The transcription's intervals and SLSQP's iteration limit.
    tol
        SLSQP's ``ftol`` on the objective :math:`t_f / t_{f0}`.
    deadline
        :func:`time.perf_counter` value after which SLSQP is stopped.

    Returns
    -------
    CoarseSolution or None
        None if the shooting overflows or the deadline passes first.
    """
    m = system.n_controls
    middle, half = 0.5 * (system.upper + system.lower), 0.5 * (system.upper - system.lower)
    z0 = np.append(np.zeros(intervals * m), final_time)
    scale = float(np.max(np.abs(x0 - target))) or 1.0
    unit = np.zeros(z0.size)
    unit[-1] = 1.0 / final_time
    by_scaled = np.append(np.tile(half, intervals), 1.0)  # d(u, t_f)/dz
    cache: dict[bytes, tuple[Vector, Matrix]] = {}

    def evaluate(z: Vector, timed: bool = True) -> tuple[Vector, Matrix]:
        key = z.tobytes()
        if key not in cache:
            if timed and time.perf_counter() > deadline:
                raise _Stopped
            u = middle + half * z[:-1].reshape(intervals, m)
            x_end, jacobian = coarse_terminal(system, x0, u, max(z[-1], 0.0))
            if not (np.all(np.isfinite(x_end)) and np.all(np.isfinite(jacobian))):
                raise _Stopped
            cache.clear()
            cache[key] = ((x_end - target) / scale, jacobian * by_scaled / scale)
        return cache[key]

    bounds = [(-1.0, 1.0)] * (intervals * m) + [(final_time / SPAN, SPAN * final_time)]
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            solved = minimize(
                lambda z: (z[-1] / final_time, unit),
                z0,
                jac=True,
                method="SLSQP",
                bounds=bounds,
                constraints={
                    "type": "eq",
                    "fun": lambda z: evaluate(z)[0],
                    "jac": lambda z: evaluate(z)[1],
                },
                options={"maxiter": iterations, "ftol": tol},
            )
        error = evaluate(solved.x, timed=False)[0] * scale  # usually cached
    except _Stopped:
        return None
    return CoarseSolution(
        middle + half * solved.x[:-1].reshape(intervals, m),
        float(solved.x[-1]),
        float(np.linalg.norm(error)),
        int(solved.nit),
        bool(solved.success),
    )


def bang_pattern(system: ControlAffineSystem, controls: Matrix, final_time: float) -> Schedule:
    """The bang-bang schedule of ``controls`` (N, m) on ``N`` equal intervals of
    ``final_time`` [s], with each interval's mean control.

    An interval within :data:`BANG_SHARE` of the range of a bound is at that bound; any
    other is split, at the upper bound for the share :math:`(u - u^-)/(u^+ - u^-)` of
    it, the part at the bound the interval before ended on first. On the committed
    global-benchmark motions of the small robots this reached the reference from 22
    seeds where each interval's nearer bound reached it from 20 (scratch run): a joint
    that does not limit :math:`t_f` has interior coarse controls.
    """
    N = len(controls)
    h = final_time / N
    share = np.clip((controls - system.lower) / (system.upper - system.lower), 0.0, 1.0)
    initial, switches = [], []
    for column in share.T:
        times: list[float] = []
        sign = 1 if column[0] >= 0.5 else -1
        initial.append(sign)
        for k, a in enumerate(column):
            if BANG_SHARE < a < 1.0 - BANG_SHARE:
                first = a if sign > 0 else 1.0 - a  # at the current bound first
                times.append((k + first) * h)
                sign = -sign
            elif (a >= 0.5) != (sign > 0):
                times.append(k * h)
                sign = -sign
        switches.append(np.array([t for t in times if 0.0 < t < final_time]))
    return Schedule(initial, switches, final_time)


def coarse_guesses(search: Search, factors: tuple[float, ...]) -> Iterator[Schedule]:
    """The global phase's starts: the bang patterns of coarse transcriptions solved from
    each of ``factors`` times the system's time scale (:data:`UNIT_SCALE` if it has
    none), fastest coarse :math:`t_f` first.

    A solution that misses the target by more than :data:`MISS_SHARE` of the distance,
    or whose pattern has more than ``search.limit`` switches on a control, is dropped;
    the phase ends at :data:`BUDGET_SHARE` of the time left to ``search.deadline``.
    """
    system, x0, target = search.system, search.x0, search.target
    scale = system.time_scale(x0, target) or UNIT_SCALE
    distance = float(np.linalg.norm(x0 - target))
    now = time.perf_counter()
    deadline = now + BUDGET_SHARE * (search.deadline - now)  # inf stays inf
    solved = []
    for factor in factors:
        solution = solve_coarse(system, x0, target, factor * scale, deadline=deadline)
        if solution is not None and solution.terminal_error <= MISS_SHARE * distance:
            solved.append(solution)
    for solution in sorted(solved, key=lambda s: s.final_time):
        pattern = bang_pattern(system, solution.controls, solution.final_time)
        if max(pattern.switch_counts) <= search.limit:
            yield pattern
