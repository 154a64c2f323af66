"""One minimum-time search as an object: the problem, its options and its deadline.

:class:`Search` holds what every step of :func:`lagbang.minimum_time` shares (the
system, start and target, the switch limit, the tolerances of the search and of the
final polish, the certificate's options, the progress callback and the deadline), so
the steps take it and a schedule instead of a dozen positional arguments.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypedDict

import numpy as np
from numpy.typing import NDArray

from .._budget import seconds_left
from ..optimize import SwitchingTimeResult
from ..optimize._final_time import Evaluation
from ..optimize._problem import SwitchingTimeProblem
from ..schedule import Schedule
from ..system import ControlAffineSystem

Vector = NDArray[np.float64]


class Tolerances(TypedDict):
    """Terminal-error and integrator tolerances of one solve."""

    tol: float
    rtol: float
    atol: float


#: Gauss-Newton iterations allowed to reach the target from a start (docs/tuning.md).
START_ITERATIONS = 40
#: Loosest terminal error [state units] and integrator tolerances of the search
#: (start and SLSQP); the result is polished and certified at the caller's.
SEARCH_TOL, SEARCH_RTOL, SEARCH_ATOL = 1e-6, 1e-6, 1e-8


@dataclass(frozen=True)
class Search:
    """The shared state of one :func:`lagbang.minimum_time` call.

    Attributes
    ----------
    system : ControlAffineSystem
    x0, target : ndarray, shape (n,)
        Initial and final state.
    limit : int
        Most switches per control.
    maxiter : int
        SLSQP iterations per round.
    merge_tol : float
        Switches closer than this [s] are void.
    max_rounds : int
        Solve-simplify-certify rounds per start.
    search_options, final_options : Tolerances
        Solver tolerances of the search (starts, SLSQP, repairs) and of the polish
        (the caller's); default :data:`SEARCH_TOL` etc. and ``minimum_time``'s.
    certificate_options : dict
        Keyword arguments of :func:`lagbang.certify`.
    notify : callable
        Called with a one-line status after each round.
    deadline : float
        :func:`time.perf_counter` value past which no simulation starts (inf: none).
    """

    system: ControlAffineSystem
    x0: Vector
    target: Vector
    limit: int = 8
    maxiter: int = 200
    merge_tol: float = 1e-6
    max_rounds: int = 12
    search_options: Tolerances = field(
        default_factory=lambda: Tolerances(tol=SEARCH_TOL, rtol=SEARCH_RTOL, atol=SEARCH_ATOL)
    )
    final_options: Tolerances = field(
        default_factory=lambda: Tolerances(tol=1e-9, rtol=1e-10, atol=1e-12)
    )
    certificate_options: dict[str, Any] = field(default_factory=dict)
    notify: Callable[[str], None] = field(default=lambda _line: None)
    deadline: float = math.inf

    def left(self) -> float | None:
        """Seconds to the deadline, ``None`` for no deadline."""
        return seconds_left(self.deadline)

    def problem(
        self, schedule: Schedule, tolerances: Tolerances, deadline: float = math.inf
    ) -> SwitchingTimeProblem:
        """The switching-time problem of ``schedule``'s structure, unit weights, at
        ``tolerances``."""
        return SwitchingTimeProblem(
            self.system,
            self.x0,
            self.target,
            schedule,
            np.ones(self.x0.size),
            rtol=tolerances["rtol"],
            atol=tolerances["atol"],
            deadline=deadline,
        )


def evaluation(result: SwitchingTimeResult) -> Evaluation | None:
    """The terminal error and Jacobian at ``result.schedule``, when the solve simulated them."""
    if result.terminal_jacobian is None:
        return None
    return result.terminal_error, result.terminal_jacobian
