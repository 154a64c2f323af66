r"""Control-affine systems :math:`\dot X = G(X) + F(X) U` with box-bounded controls.

This is the system class of the thesis (eq. 1.1). The switching-time engine only
uses four methods of a system: :meth:`ControlAffineSystem.dynamics`,
:meth:`~ControlAffineSystem.state_jacobian`,
:meth:`~ControlAffineSystem.input_matrix` and
:meth:`~ControlAffineSystem.propagate`; subclasses (:class:`lagbang.LinearSystem`,
:class:`lagbang.Robot`) override them with faster or exact versions.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_vector, check_bounds, count
from ..exceptions import InvalidInputError, PerformanceWarning
from ._callables import central_differences, returned
from .integration import DEFAULT_ATOL, DEFAULT_RTOL, ArcIntegration, Matrix, Vector
from .shooting import Shooting

__all__ = ["DEFAULT_ATOL", "DEFAULT_RTOL", "ControlAffineSystem", "Matrix", "Vector"]


class ControlAffineSystem(ArcIntegration, Shooting):
    r"""A system :math:`\dot X = G(X) + F(X) U`, :math:`lower \le U \le upper` (eq. 1.1).

    Parameters
    ----------
    drift
        :math:`G`: ``drift(x) -> (n,)``.
    input_matrix
        :math:`F`: ``input_matrix(x) -> (n, m)``.
    lower, upper
        Control bounds, shape ``(m,)``; ``lower < upper`` elementwise.
    drift_jacobian
        :math:`\partial G/\partial X`: ``drift_jacobian(x) -> (n, n)``. When
        omitted it is computed by :func:`central_differences` (2n evaluations
        of ``drift`` per call, about 1e-10 relative accuracy on smooth
        functions), with a one-time
        :class:`~lagbang.exceptions.PerformanceWarning` recommending
        :meth:`from_sympy`, whose Jacobians are exact and compiled.
    input_jacobian
        :math:`\partial F/\partial X`: ``input_jacobian(x) -> (n, m, n)`` with
        ``[i, j, k] = d F[i, j] / d x[k]``. Same fallback as ``drift_jacobian``.
    state_names, control_names
        Labels for tables and plots; default ``x1..xn`` and ``u1..um``.
    state_dimension
        Number of states ``n``. Inferred by calling ``drift`` on a zero state
        when omitted; give it if ``drift`` is undefined at zero.
    """

    def __init__(
        self,
        drift: Callable[[Vector], ArrayLike],
        input_matrix: Callable[[Vector], ArrayLike],
        lower: ArrayLike,
        upper: ArrayLike,
        drift_jacobian: Callable[[Vector], ArrayLike] | None = None,
        input_jacobian: Callable[[Vector], ArrayLike] | None = None,
        state_names: Sequence[str] | None = None,
        control_names: Sequence[str] | None = None,
        state_dimension: int | None = None,
    ) -> None:
        if not callable(drift) or not callable(input_matrix):
            raise InvalidInputError(
                "drift", "drift and input_matrix must be callables of the state x"
            )
        self._drift = drift
        self._input_matrix = input_matrix
        self._drift_jacobian = drift_jacobian
        self._input_jacobian = input_jacobian
        if drift_jacobian is None or input_jacobian is None:
            warnings.warn(
                "no drift_jacobian or input_jacobian given: they are computed by central "
                "differences (2n model calls each) and the system is integrated by SciPy "
                "with Python at every step; lagbang.symbolic.from_sympy gives exact "
                "Jacobians and a compiled integrator (docs/symbolic.md)",
                PerformanceWarning,
                stacklevel=2,
            )
        self.lower = as_vector(lower, "lower")
        if self.lower.size == 0:
            raise InvalidInputError("lower", "a system needs at least one control; got none")
        self.upper = as_vector(upper, "upper", self.lower.size)
        check_bounds(self.lower, self.upper)
        m = self.lower.size
        self.n_controls = m
        if isinstance(state_names, str) or not isinstance(state_names, Sequence | None):
            raise InvalidInputError(
                "state_names", f"expected a sequence of names, got {state_names!r}"
            )
        if state_dimension is None:
            if state_names is not None:
                state_dimension = len(state_names)
            else:
                state_dimension = self._infer_state_dimension()
        self.n_states = count(state_dimension, "state_dimension")
        self.state_names = self._names(state_names, "x", self.n_states, "state_names")
        self.control_names = self._names(control_names, "u", m, "control_names")

    def _infer_state_dimension(self, largest: int = 256) -> int:
        """Smallest ``n`` for which ``drift`` and ``input_matrix`` accept an ``(n,)`` state."""
        for n in range(1, largest + 1):
            try:
                with np.errstate(all="ignore"):
                    g = np.asarray(self._drift(np.ones(n)), dtype=float)
                    f = np.asarray(self._input_matrix(np.ones(n)), dtype=float)
            except (IndexError, ValueError):
                continue
            if g.shape == (n,) and f.shape == (n, self.n_controls):
                return n
        raise InvalidInputError(
            "drift",
            "could not infer the state dimension: drift(x) must return shape (n,) "
            "and input_matrix(x) shape (n, m) for x of shape (n,); pass "
            "state_dimension=n explicitly",
        )

    @staticmethod
    def _names(names: Sequence[str] | None, prefix: str, size: int, label: str) -> list[str]:
        if names is None:
            return [f"{prefix}{i + 1}" for i in range(size)]
        if isinstance(names, str) or not isinstance(names, Sequence):
            raise InvalidInputError(label, f"expected a sequence of {size} names, got {names!r}")
        names = [str(name) for name in names]
        if len(names) != size:
            raise InvalidInputError(label, f"expected {size} names, got {len(names)}")
        return names

    # -- model functions ---------------------------------------------------
    def drift(self, x: Vector) -> Vector:
        """:math:`G(x)`, shape ``(n,)``."""
        return returned(self._drift(x), (self.n_states,), "drift")

    def input_matrix(self, x: Vector) -> Matrix:
        """:math:`F(x)`, shape ``(n, m)``."""
        return returned(self._input_matrix(x), (self.n_states, self.n_controls), "input_matrix")

    def input_matrices(self, states: Matrix) -> NDArray[np.float64]:
        """:math:`F(x_k)` of many states: ``states`` (K, n) -> shape ``(K, n, m)``.

        Subclasses with a compiled or closed-form model evaluate all of them in
        one call (the certificate samples hundreds of states).
        """
        out = np.empty((len(states), self.n_states, self.n_controls))
        for k, x in enumerate(states):
            out[k] = self.input_matrix(x)
        return out

    def velocities(self, states: Matrix, controls: Matrix) -> Matrix:
        r""":math:`\dot x_k = G(x_k) + F(x_k) u_k` of many states: ``states`` (K, n)
        and ``controls`` (K, m) -> shape ``(K, n)``."""
        out = np.empty((len(states), self.n_states))
        for k, (x, u) in enumerate(zip(states, controls)):
            out[k] = self.dynamics(x, u)
        return out

    def terminal_jacobian(
        self,
        node_states: Matrix,
        transitions: NDArray[np.float64],
        controls: Matrix,
        switch_node: NDArray[np.int64],
    ) -> Matrix:
        r""":math:`\partial X(t_f)/\partial T` of integrated arcs (eqs. 2.14-2.16).

        Subclasses with a compiled model assemble it in one call;
        :func:`lagbang.simulate.terminal_jacobian` adds the overflow check.

        Parameters
        ----------
        node_states : ndarray, shape (K + 1, n)
            The state at every arc boundary.
        transitions : ndarray, shape (K, n, n)
            Each arc's state-transition matrix.
        controls : ndarray, shape (K, m)
            Each arc's control.
        switch_node : ndarray of int, shape (S,)
            The node (1 to K - 1) of each switch of the T vector.

        Returns
        -------
        ndarray, shape (n, S + 1)
            Column i is :math:`\Phi(t_f, t_k) F(x_k) (u_{k-1} - u_k)` at node
            ``k = switch_node[i]``; the last column is :math:`\dot X(t_f)`.
        """
        k_arcs, n = transitions.shape[0], node_states.shape[1]
        to_final = np.empty((k_arcs + 1, n, n))  # Phi(t_f, t_k)
        to_final[k_arcs] = np.eye(n)
        columns = np.empty((n, switch_node.size + 1))
        # products of a diverging trajectory overflow: the caller checks for inf and nan
        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(k_arcs - 1, -1, -1):
                to_final[k] = to_final[k + 1] @ transitions[k]
            jump = controls[switch_node - 1] - controls[switch_node]
            drive = np.einsum("snm,sm->sn", self.input_matrices(node_states[switch_node]), jump)
            columns[:, :-1] = np.einsum("sij,sj->is", to_final[switch_node], drive)
            columns[:, -1] = self.dynamics(node_states[-1], controls[-1])
        return columns

    def drift_jacobian(self, x: Vector) -> Matrix:
        r""":math:`\partial G/\partial x`, shape ``(n, n)``."""
        if self._drift_jacobian is None:
            return central_differences(self.drift, x)
        return returned(self._drift_jacobian(x), (self.n_states, self.n_states), "drift_jacobian")

    def input_jacobian(self, x: Vector) -> NDArray[np.float64]:
        r""":math:`\partial F/\partial x`, shape ``(n, m, n)``."""
        if self._input_jacobian is None:
            return central_differences(self.input_matrix, x)
        shape = (self.n_states, self.n_controls, self.n_states)
        return returned(self._input_jacobian(x), shape, "input_jacobian")

    def dynamics(self, x: Vector, u: Vector) -> Vector:
        r""":math:`\dot x = G(x) + F(x) u`, shape ``(n,)``."""
        return self.drift(x) + self.input_matrix(x) @ u

    def state_jacobian(self, x: Vector, u: Vector) -> Matrix:
        r"""State Jacobian of the dynamics at constant control ``u``.

        .. math:: \partial \dot x/\partial x = \partial G/\partial x
                  + \sum_j u_j\, \partial F_j/\partial x

        Without either Jacobian callable it is the central differences of the
        dynamics themselves (2n calls of ``drift`` and of ``input_matrix``, no
        :math:`\partial F/\partial x` tensor).

        Returns
        -------
        ndarray, shape (n, n)
        """
        if self._drift_jacobian is None and self._input_jacobian is None:
            return central_differences(lambda y: self.dynamics(y, u), x)
        return self.drift_jacobian(x) + u @ self.input_jacobian(x)

    def dynamics_and_jacobian(self, x: Vector, u: Vector) -> tuple[Vector, Matrix]:
        """:meth:`dynamics` and :meth:`state_jacobian` together.

        Subclasses whose model yields both from one evaluation (a
        :class:`lagbang.Robot` gets both from one Pinocchio call) override this.

        Returns
        -------
        xdot : ndarray, shape (n,)
        jacobian : ndarray, shape (n, n)
        """
        return self.dynamics(x, u), self.state_jacobian(x, u)

    def time_scale(self, x0: Vector, target: Vector) -> float | None:
        """A rough duration [s] of the move from ``x0`` to ``target``, or None.

        :func:`lagbang.minimum_time` scales its generated horizons by it when
        there is no guess. None (here) means the system has no natural time
        scale: the horizons are absolute seconds. :class:`lagbang.Robot`
        estimates one from its joints' accelerations.
        """
        return None

    # -- controls ----------------------------------------------------------
    def control(self, signs: ArrayLike) -> Vector:
        """Control values for bang-bang ``signs`` (+1 upper bound, -1 lower bound).

        Returns
        -------
        ndarray, shape (m,)
        """
        return np.where(np.asarray(signs) > 0, self.upper, self.lower)
