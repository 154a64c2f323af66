r"""Linear systems :math:`\dot X = A X + B U`, propagated exactly.

Every arc is one matrix exponential, computed in C++ by Eigen's MatrixFunctions
(Padé scaling and squaring, the algorithm family of :func:`scipy.linalg.expm`)
in ``lagbang._equations.LinearFlow``: a schedule's arcs are one call, with no
ODE integrator and no tolerance.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _equations
from ._compiled import CompiledArcs
from ._validation import as_matrix, as_vector
from .exceptions import InvalidInputError
from .system import ControlAffineSystem
from .system.shooting import Shooting

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


class LinearSystem(CompiledArcs, ControlAffineSystem):
    r"""A linear system :math:`\dot X = A X + B U` with box-bounded ``U``.

    Arcs are propagated exactly, :math:`x(t) = \Phi x_0 + \Gamma u` from
    ``expm([[A, B], [0, 0]] t) = [[Phi, Gamma], [0, I]]``; the integrator
    tolerances are accepted and unused. :meth:`sample_arc` samples exactly
    ``samples`` equal sub-intervals.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    lower, upper : array_like, shape (m,)
    state_names, control_names
        Optional labels.
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        lower: ArrayLike,
        upper: ArrayLike,
        state_names: Sequence[str] | None = None,
        control_names: Sequence[str] | None = None,
    ) -> None:
        self.A = as_matrix(A, "A", (None, None))
        n = self.A.shape[0]
        if self.A.shape != (n, n) or n == 0:
            raise InvalidInputError("A", f"must be square and non-empty, got shape {self.A.shape}")
        if np.ndim(B) == 1:  # one control: a column
            B = as_vector(B, "B", n)[:, None]
        self.B = as_matrix(B, "B", (n, None))
        m = self.B.shape[1]
        zeros = np.zeros((n, m, n))
        super().__init__(
            drift=lambda x: self.A @ x,
            input_matrix=lambda x: self.B,
            lower=as_vector(lower, "lower", m),
            upper=as_vector(upper, "upper", m),
            drift_jacobian=lambda x: self.A,
            input_jacobian=lambda x: zeros,
            state_names=state_names,
            control_names=control_names,
            state_dimension=n,
        )
        self._flow = _equations.LinearFlow(self.A, self.B)  # the arcs (CompiledArcs)

    rk4_shooting = Shooting.rk4_shooting  # LinearFlow has none: the Python path

    def dynamics(self, x: Vector, u: Vector) -> Vector:
        return self.A @ x + self.B @ u

    def state_jacobian(self, x: Vector, u: Vector) -> Matrix:
        return self.A

    def input_matrices(self, states: Matrix) -> NDArray[np.float64]:
        return np.broadcast_to(self.B, (len(states),) + self.B.shape)

    def velocities(self, states: Matrix, controls: Matrix) -> Matrix:
        return np.asarray(states) @ self.A.T + np.asarray(controls) @ self.B.T
