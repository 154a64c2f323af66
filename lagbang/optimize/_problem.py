"""The switching-time problem: T vector in, terminal residual and Jacobian out."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..exceptions import OutOfTime
from ..schedule import Schedule
from ..simulate import Arcs, simulate_arcs
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

#: Tolerance factor of state-only simulations (see :meth:`SwitchingTimeProblem.residual`).
STATE_ONLY_TIGHTENING = 1e-1


@dataclass
class SwitchingTimeProblem:
    r"""Minimise :math:`C(T) = \tfrac12 |X(t_f) - X_d|^2` (eq. 2.11) subject to :math:`N T \le b`.

    ``N`` is the thesis's normalised constraint matrix :math:`B^T` (eq. 3.3)
    plus one row ``-t_f <= -min_final_time`` that keeps :math:`t_f > 0`.

    Attributes
    ----------
    system, x0, target
        The system, its initial state (n,) and the desired final state (n,).
    template
        Schedule whose signs and switch counts are kept; its times are the guess.
    weights : ndarray, shape (n,)
        Residual scaling: the residual is ``weights * (X(t_f) - X_d)``.
    deadline : float
        :func:`time.perf_counter` value after which every simulation raises
        :class:`~lagbang.exceptions.OutOfTime` instead of running (default: none);
        a simulation in progress stops at the deadline of the enclosing
        :func:`lagbang._budget.time_budget`.
    simulations, jacobians : int
        Simulations run so far (a cost counter), and those with sensitivities.
    best : tuple of (T, residual, cost) or None
        The evaluated T with the smallest terminal error so far.
    """

    system: ControlAffineSystem
    x0: Vector
    target: Vector
    template: Schedule
    weights: Vector
    min_final_time: float = 1e-9
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    deadline: float = math.inf
    simulations: int = field(default=0, init=False)
    jacobians: int = field(default=0, init=False)
    best: tuple[Vector, Vector, float] | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        thesis = self.template.constraint_matrix()
        positive = np.zeros((1, thesis.shape[1]))
        positive[0, -1] = -1.0
        self.normals = np.vstack([thesis, positive])
        self.offsets = np.zeros(self.normals.shape[0])
        self.offsets[-1] = -self.min_final_time
        counts = self.template.switch_counts
        self._controls = np.repeat(np.arange(self.template.n_controls), counts)
        ends = np.cumsum(counts)
        #: the slices of T holding the switch times of one control, where there are two or more
        self._blocks = [slice(e - c, e) for c, e in zip(counts, ends) if c > 1]
        #: the arcs' signs, switch nodes and controls by the order of the switch times
        #: (a permutation)
        self._orders: dict[bytes, tuple[Arcs, Matrix]] = {}
        #: whether the residual is weighted (unit weights skip the products)
        self._weighted = bool(np.any(self.weights != 1.0))

    def schedule(self, T: Vector) -> Schedule:
        """The schedule of ``T``, after removing round-off violations of the constraints."""
        return self.template.with_vector(self.feasible(T))

    def residual(self, T: Vector) -> Vector:
        """Weighted terminal error, shape (n,), as accurate as :meth:`residual_and_jacobian`'s.

        Without the transition matrix in DOP853's error control the state comes out
        less accurate at the same tolerances, enough to make a line search reject good
        steps near the solution; so this integrates at :data:`STATE_ONLY_TIGHTENING`
        times the tolerances (``docs/tuning.md``).
        """
        self._count()
        rtol, atol = STATE_ONLY_TIGHTENING * self.rtol, STATE_ONLY_TIGHTENING * self.atol
        arcs, controls = self._arcs(T)
        try:
            sim = simulate_arcs(self.system, self.x0, arcs, False, rtol, atol, controls)
        except FloatingPointError:  # a trial step into diverging dynamics: reject it
            return np.full(self.target.size, np.inf)
        return self._record(T, self._weigh(sim.terminal_state - self.target))

    def residual_and_jacobian(self, T: Vector) -> tuple[Vector, Matrix]:
        """Weighted terminal error (n,) and its Jacobian with respect to T (n, p)."""
        self._count()
        self.jacobians += 1
        arcs, controls = self._arcs(T)
        sim = simulate_arcs(self.system, self.x0, arcs, True, self.rtol, self.atol, controls)
        assert sim.jacobian is not None
        r = self._record(T, self._weigh(sim.terminal_state - self.target))
        return r, self.weights[:, None] * sim.jacobian if self._weighted else sim.jacobian

    def margins(self, T: Vector) -> tuple[Vector, Matrix] | None:
        """Inequalities g(T) >= 0 (r,) and their gradients (r, p) that the SLSQP stage
        keeps besides the ordering, or None (the bang-bang problem has none)."""
        return None

    def feasible(self, T: Vector) -> Vector:
        """``T`` clipped onto the admissible set when it is outside by round-off only.

        Each control's switch times are clipped to ``[0, t_f]`` and made
        non-decreasing, and :math:`t_f` is at least ``min_final_time``; the
        optimisers never step further out than round-off.
        """
        T = np.array(T, dtype=float)
        final_time = T[-1] = max(T[-1], self.min_final_time)
        times = T[:-1]
        np.minimum(np.maximum(times, 0.0, out=times), final_time, out=times)
        for block in self._blocks:
            np.maximum.accumulate(times[block], out=times[block])
        return T

    def _arcs(self, T: Vector) -> tuple[Arcs, Matrix]:
        """The arcs of :meth:`schedule` ``(T)``, without building the schedule, and their
        controls (K, m).

        The signs, switch nodes and controls depend only on the order of the
        switch times, which rarely changes between evaluations: they are kept
        per order.
        """
        T = self.feasible(T)
        order = np.argsort(T[:-1], kind="stable")
        key = order.tobytes()
        known = self._orders.get(key)
        if known is None:
            arcs = Arcs.of_vector(self.template.initial, self._controls, T)
            known = self._orders[key] = (arcs, self.system.control(arcs.signs))
            return known
        nodes = np.empty(T.size + 1)
        nodes[0], nodes[1:-1], nodes[-1] = 0.0, T[:-1][order], T[-1]
        template, controls = known
        return Arcs(nodes, template.signs, template.switch_node, template.switch_control), controls

    def _weigh(self, error: Vector) -> Vector:
        return self.weights * error if self._weighted else error

    def _count(self) -> None:
        if time.perf_counter() > self.deadline:
            raise OutOfTime("the deadline passed before this simulation", 0.0)
        self.simulations += 1

    def _record(self, T: Vector, r: Vector) -> Vector:
        cost = 0.5 * float(r @ r)
        if self.best is None or cost < self.best[2]:
            self.best = (np.array(T, dtype=float), r, cost)
        return r

    def cost(self, T: Vector) -> float:
        """:math:`C(T)` of eq. (2.11)."""
        r = self.residual(T)
        return 0.5 * float(r @ r)


@dataclass
class Outcome:
    """What a private solver returns to :func:`lagbang.solve_switching_times`."""

    T: Vector
    residual: Vector
    status: str
    message: str
    iterations: int
    history: list[Vector]
    #: the weighted terminal Jacobian at T, when the solver simulated it there
    jacobian: Matrix | None = None
