"""Integration of a control-affine system's constant-control arcs by SciPy's DOP853.

:class:`ArcIntegration` is the fallback every :class:`~lagbang.ControlAffineSystem`
has; systems with compiled arcs (:class:`lagbang.Robot`, :class:`lagbang.LinearSystem`,
the systems of :mod:`lagbang.symbolic`) override its methods.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import ode, solve_ivp

from .._budget import checked, expired, out_of_time, remaining

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

#: Default relative tolerance of the ODE integrator (DOP853).
DEFAULT_RTOL = 1e-10
#: Default absolute tolerance of the ODE integrator (DOP853).
DEFAULT_ATOL = 1e-12


class ArcIntegration:
    """Constant-control arcs of :math:`\\dot x = G(x) + F(x) u`, integrated by SciPy."""

    n_states: int

    if TYPE_CHECKING:

        def dynamics(self, x: Vector, u: Vector) -> Vector: ...

        def dynamics_and_jacobian(self, x: Vector, u: Vector) -> tuple[Vector, Matrix]: ...

    def propagate(
        self,
        x: Vector,
        u: Vector,
        duration: float,
        transition: bool = False,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
    ) -> tuple[Vector, Matrix | None]:
        r"""Integrate :math:`\dot x = G(x) + F(x) u` for ``duration`` [s] with ``u`` constant.

        Uses SciPy's DOP853 (explicit Runge-Kutta of order 8 with adaptive
        steps). With ``transition=True`` it also integrates the variational
        equation :math:`\dot\Phi = (\partial \dot x/\partial x)\,\Phi`,
        :math:`\Phi(0) = I`, whose value is the state-transition matrix of the
        interval (the transition-matrix form of eq. 2.15).

        Within a :func:`lagbang._budget.time_budget` the deadline is checked
        after every step; past it this raises
        :class:`~lagbang.exceptions.OutOfTime` (so do the other integrating methods).

        Returns
        -------
        x_end : ndarray, shape (n,)
        Phi : ndarray, shape (n, n), or None when ``transition`` is False
        """
        n = self.n_states
        if duration <= 0.0:
            return x.copy(), (np.eye(n) if transition else None)
        y0 = np.concatenate([x, np.eye(n).ravel()]) if transition else np.asarray(x, dtype=float)
        y = self._integrate(self._flow_rhs(u, transition), y0, duration, rtol, atol)
        if transition:
            return y[:n], y[n:].reshape(n, n)
        return y, None

    def propagate_arcs(
        self,
        x: Vector,
        controls: Matrix,
        durations: Vector,
        transition: bool = False,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
    ) -> tuple[Matrix, NDArray[np.float64] | None]:
        """Consecutive constant-control arcs from ``x``, each by :meth:`propagate`.

        Compiled systems (:class:`lagbang.Robot`, the thesis's equations)
        override this with one call that also starts each arc with the step the
        previous arc would have taken next.

        Parameters
        ----------
        x : ndarray, shape (n,)
            State at the first arc's start.
        controls : ndarray, shape (K, m)
            Control of each arc.
        durations : ndarray, shape (K,)
            Arc lengths [s], >= 0 (a zero-length arc leaves the state unchanged).

        Returns
        -------
        node_states : ndarray, shape (K + 1, n)
            ``x`` and the state at the end of every arc.
        transitions : ndarray, shape (K, n, n), or None when ``transition`` is False
        """
        node_states = np.empty((len(durations) + 1, self.n_states))
        node_states[0] = x
        phis = []
        for k, (u, duration) in enumerate(zip(controls, durations)):
            node_states[k + 1], phi = self.propagate(
                node_states[k], u, duration, transition, rtol, atol
            )
            phis.append(phi)
        return node_states, (
            np.array(phis).reshape(-1, self.n_states, self.n_states) if transition else None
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
        r"""States and transition matrices along one constant-control arc, in one pass.

        The samples are the ends of ``samples`` equal sub-intervals, read off
        DOP853's 7th-order dense output between its steps
        (:func:`scipy.integrate.solve_ivp`), as compiled systems read them
        off the same method's; the arc's end is a step's end.

        Parameters
        ----------
        x : ndarray, shape (n,)
            State at the arc's start.
        u : ndarray, shape (m,)
            The arc's control.
        duration
            Arc length [s], > 0.
        samples
            Number of sub-intervals, >= 1.

        Returns
        -------
        times : ndarray, shape (samples + 1,)
            From 0 to ``duration`` [s] (relative to the arc's start), equally spaced.
        states : ndarray, shape (samples + 1, n)
        transitions : ndarray, shape (samples + 1, n, n)
            :math:`\Phi(t_k, 0)`, the identity first.
        """
        if not (duration > 0.0) or samples < 1:
            raise ValueError("sample_arc needs duration > 0 and samples >= 1")
        n = self.n_states
        times = np.linspace(0.0, duration, int(samples) + 1)
        y0 = np.concatenate([x, np.eye(n).ravel()])
        if not np.all(np.isfinite(y0)):  # solve_ivp would raise its own ValueError
            raise _integration_failed(duration, x)
        with np.errstate(over="ignore", invalid="ignore"):  # divergence is raised below
            solution = solve_ivp(
                checked(self._flow_rhs(u, True)),
                (0.0, duration),
                y0,
                "DOP853",
                times,
                rtol=rtol,
                atol=atol,
            )
        if solution.status != 0 or not np.all(np.isfinite(solution.y)):
            raise _integration_failed(duration, x)
        y = solution.y.T
        return times, y[:, :n], y[:, n:].reshape(-1, n, n)

    def _flow_rhs(self, u: Vector, transition: bool) -> Callable[[float, Vector], Vector]:
        r"""Right-hand side ``f(t, y)`` of the state, or of state and :math:`\Phi` stacked."""
        n = self.n_states
        if not transition:
            return lambda _t, y: self.dynamics(y, u)

        def rhs(_t: float, y: Vector) -> Vector:
            xdot, jac = self.dynamics_and_jacobian(y[:n], u)
            out = np.empty_like(y)
            out[:n] = xdot
            out[n:] = (jac @ y[n:].reshape(n, n)).ravel()
            return out

        return rhs

    def _integrate(
        self,
        rhs: Callable[[float, Vector], Vector],
        y0: Vector,
        duration: float,
        rtol: float,
        atol: float,
    ) -> Vector:
        """DOP853 (Hairer's, :class:`scipy.integrate.ode`) from 0 to ``duration``, stopped
        after the first step past the budget's deadline (by a ``solout`` that
        interrupts it: an exception raised inside the Fortran call would crash it)."""
        solver = ode(rhs).set_integrator("dop853", rtol=rtol, atol=atol, nsteps=10**6)
        budget, interrupted = remaining(), [False]

        def stop_when_expired(_t: float, _y: Vector) -> int:
            interrupted[0] = expired()
            return -1 if interrupted[0] else 0

        if budget < np.inf:
            solver.set_solout(stop_when_expired)
        solver.set_initial_value(y0, 0.0)
        with warnings.catch_warnings():  # failure is raised below, with the state
            warnings.simplefilter("ignore", UserWarning)
            y = solver.integrate(duration)
        if interrupted[0]:  # return code 2, or -3 when stopped at the initial point
            raise out_of_time(budget)
        if not solver.successful() or not np.all(np.isfinite(y)):
            raise _integration_failed(duration, y0[: self.n_states])
        return y


def _integration_failed(duration: float, x: Vector) -> FloatingPointError:
    """The error of an arc of ``duration`` [s] from ``x`` whose integration failed."""
    return FloatingPointError(
        f"integration failed over an interval of {duration:.6g} s from x={x}: "
        "the dynamics diverge or are singular on this arc"
    )
