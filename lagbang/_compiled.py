"""Arcs of a system whose right-hand side is compiled, each integration one C++ call.

:class:`lagbang.Robot` (``lagbang._flow``) and systems given by compiled equations
(``lagbang._equations``) hold a compiled flow object built on
``src/arc_integrator.hpp``: SciPy's DOP853 (:func:`scipy.integrate.solve_ivp`)
ported step for step -- tableau, error norm over the state and :math:`\\Phi`,
step controller, initial step and 7th-order dense output -- so an arc takes
the steps ``solve_ivp(method="DOP853")`` takes, and results agree with the
Python path of :class:`lagbang.ControlAffineSystem` (Hairer's DOP853) to
about ``rtol``.
:class:`lagbang.LinearSystem` holds ``lagbang._equations.LinearFlow``, the same
calls by the matrix exponential (exact; the tolerances are unused).
Every call is given the seconds left to the deadline of the enclosing
:func:`lagbang._budget.time_budget`, which the compiled integrator checks before
each step (it raises :class:`lagbang.exceptions.OutOfTime`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._budget import remaining
from .system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


class CompiledArcs:
    """Mixin: :meth:`propagate`, :meth:`propagate_arcs` and :meth:`sample_arc` by ``self._flow``.

    The class sets ``_flow``; it overrides :meth:`_compiled_controls` when the
    compiled side wants other inputs than the controls (a robot's joint torques).
    """

    _flow: Any

    def _compiled_controls(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """The compiled flow's inputs for controls ``u`` (shape (m,) or (K, m))."""
        return u

    def _compiled_input_matrices(self, F: NDArray[np.float64]) -> NDArray[np.float64]:
        """Input matrices (K, n, m) for the controls from the compiled flow's, which are
        for its inputs (see :meth:`_compiled_controls`)."""
        return F

    def input_matrices(self, states: Matrix) -> NDArray[np.float64]:
        """:math:`F(x_k)` of the rows of ``states`` (K, n) in one compiled call, (K, n, m)."""
        return self._compiled_input_matrices(self._flow.input_matrices(states))

    def velocities(self, states: Matrix, controls: Matrix) -> Matrix:
        r""":math:`\dot x_k` of the rows of ``states`` (K, n) and ``controls`` (K, m) in
        one compiled call, shape (K, n)."""
        return self._flow.velocities(
            states, self._compiled_controls(np.asarray(controls, dtype=float))
        )

    def rk4_shooting(
        self, x0: Vector, controls: Matrix, h: float
    ) -> tuple[Vector, NDArray[np.float64], Vector]:
        """RK4 single shooting and its derivatives in one compiled call.

        The contract of :meth:`lagbang.ControlAffineSystem.rk4_shooting`.
        """
        x_end, by_inputs, by_step = self._flow.rk4_shooting(
            x0, self._compiled_controls(np.asarray(controls, dtype=float)), h
        )
        return x_end, self._compiled_input_matrices(by_inputs), by_step

    def terminal_jacobian(
        self,
        node_states: Matrix,
        transitions: NDArray[np.float64],
        controls: Matrix,
        switch_node: NDArray[np.int64],
    ) -> Matrix:
        """:math:`\\partial X(t_f)/\\partial T` of integrated arcs in one compiled call.

        The contract of :meth:`lagbang.ControlAffineSystem.terminal_jacobian`.
        """
        return self._flow.terminal_jacobian(
            node_states,
            transitions,
            self._compiled_controls(np.asarray(controls, dtype=float)),
            switch_node,
        )

    def propagate(
        self,
        x: Vector,
        u: Vector,
        duration: float,
        transition: bool = False,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
    ) -> tuple[Vector, Matrix | None]:
        """One constant-control arc of ``duration`` [s] in one compiled call.

        The contract of :meth:`lagbang.ControlAffineSystem.propagate`.

        Returns
        -------
        x_end : ndarray, shape (n,)
        Phi : ndarray, shape (n, n), or None when ``transition`` is False
        """
        return self._flow.propagate(
            x, self._compiled_controls(u), duration, transition, rtol, atol, remaining()
        )

    def propagate_arcs(
        self,
        x: Vector,
        controls: Matrix,
        durations: Vector,
        transition: bool = False,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
    ) -> tuple[Matrix, NDArray[np.float64] | None]:
        """Consecutive constant-control arcs in one compiled call.

        The contract of :meth:`lagbang.ControlAffineSystem.propagate_arcs`; each
        arc starts with the step the previous one would have taken next (short
        arcs then take one or two steps instead of ramping up from a guess).
        """
        return self._flow.propagate_arcs(
            x,
            self._compiled_controls(np.asarray(controls, dtype=float)),
            durations,
            transition,
            rtol,
            atol,
            remaining(),
        )

    def sample_arc(
        self,
        x: Vector,
        u: Vector,
        duration: float,
        samples: int,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
    ) -> tuple[Vector, Matrix, NDArray[np.float64]]:
        """States and transition matrices along one arc, in one compiled call.

        The contract of :meth:`lagbang.ControlAffineSystem.sample_arc` (the
        ends of ``samples`` equal sub-intervals, from 0 to ``duration``).
        """
        return self._flow.sample_arc(
            x, self._compiled_controls(u), duration, samples, rtol, atol, remaining()
        )


class CompiledEquations(CompiledArcs, ControlAffineSystem):
    r"""A system whose equations are compiled: a flow object of :mod:`lagbang._equations`.

    It holds a ``GeneratedFlow``, whose right-hand side, state Jacobian,
    :math:`F` and :math:`\partial F/\partial x` are C functions generated from
    SymPy: compiled at run time for :mod:`lagbang.symbolic`, committed in
    ``src/thesis/`` and compiled into the wheel for :mod:`lagbang.thesis`
    (``lagbang._thesis``). An arc (with its transition matrix) is one
    call to the compiled integrator that :class:`lagbang.Robot` uses
    (``src/arc_integrator.hpp``), so no Python runs inside an integration.
    :math:`G` and :math:`\partial G/\partial x` are the dynamics at :math:`u = 0`.
    """

    def __init__(
        self,
        equations: Any,
        lower: ArrayLike,
        upper: ArrayLike,
        state_names: Sequence[str],
        control_names: Sequence[str],
    ) -> None:
        self._flow = equations
        self._zero = np.zeros(equations.n_controls)
        super().__init__(
            self.drift,
            self.input_matrix,
            lower,
            upper,
            self.drift_jacobian,
            self.input_jacobian,
            state_names=state_names,
            control_names=control_names,
        )

    def dynamics(self, x: Vector, u: Vector) -> Vector:
        return self._flow.dynamics(x, u)

    def dynamics_and_jacobian(self, x: Vector, u: Vector) -> tuple[Vector, Matrix]:
        return self._flow.dynamics_and_jacobian(x, u)

    def state_jacobian(self, x: Vector, u: Vector) -> Matrix:
        return self._flow.dynamics_and_jacobian(x, u)[1]

    def drift(self, x: Vector) -> Vector:
        """:math:`G(x)`, the dynamics at zero control, shape ``(n,)``."""
        return self._flow.dynamics(x, self._zero)

    def drift_jacobian(self, x: Vector) -> Matrix:
        r""":math:`\partial G/\partial x`, the state Jacobian at zero control, shape ``(n, n)``."""
        return self._flow.dynamics_and_jacobian(x, self._zero)[1]

    def input_matrix(self, x: Vector) -> Matrix:
        return self._flow.input_matrix(x)

    def input_jacobian(self, x: Vector) -> NDArray[np.float64]:
        return self._flow.input_jacobian(x)
