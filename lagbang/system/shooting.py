r"""Single shooting by the classical Runge-Kutta method, with its exact derivative.

The coarse transcription of :func:`lagbang.minimum_time`'s global phase
(:mod:`lagbang.search.transcription`) holds the controls constant on ``N`` equal steps
of length :math:`h` and takes one RK4 step on each:

.. math:: x_{k+1} = x_k + \tfrac{h}{6} (k_1 + 2 k_2 + 2 k_3 + k_4),\quad
          k_i = G(z_i) + F(z_i) u_k.

Differentiating each stage by the chain rule (the stage states :math:`z_i` depend on
:math:`x_k`, :math:`u_k` and :math:`h`) gives every step's derivative; their product,
accumulated backwards, the terminal state's. :class:`Shooting` is the Python version
every system has; the compiled systems do the same in one C++ call
(``src/coarse_transcription.hpp``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

_NODES, _WEIGHTS = (0.0, 0.5, 0.5, 1.0), (1.0, 2.0, 2.0, 1.0)


class Shooting:
    """RK4 single shooting of :math:`\\dot x = G(x) + F(x) u` with piecewise-constant u."""

    n_states: int
    n_controls: int

    if TYPE_CHECKING:

        def dynamics_and_jacobian(self, x: Vector, u: Vector) -> tuple[Vector, Matrix]: ...

        def input_matrix(self, x: Vector) -> Matrix: ...

    def rk4_shooting(
        self, x0: Vector, controls: Matrix, h: float
    ) -> tuple[Vector, NDArray[np.float64], Vector]:
        r"""The state after one RK4 step of ``h`` [s] per row of ``controls``, and its
        derivatives.

        Parameters
        ----------
        x0 : ndarray, shape (n,)
            The state at the start (state units).
        controls : ndarray, shape (N, m)
            Row k is held over step k.
        h
            Step length [s].

        Returns
        -------
        x_end : ndarray, shape (n,)
        by_controls : ndarray, shape (N, n, m)
            :math:`\partial x_N / \partial u_k`.
        by_step : ndarray, shape (n,)
            :math:`\partial x_N / \partial h`.
        """
        n, m = self.n_states, self.n_controls
        x = np.array(x0, dtype=float)
        steps = []
        seed = np.zeros((n, n + m + 1))
        seed[:, :n] = np.eye(n)
        for u in np.asarray(controls, dtype=float):
            slopes: list[Vector] = []
            derivatives: list[Matrix] = []
            for c in _NODES:
                if slopes:
                    z = x + c * h * slopes[-1]
                    dz = seed + c * h * derivatives[-1]
                    dz[:, -1] += c * slopes[-1]
                else:
                    z, dz = x, seed
                slope, A = self.dynamics_and_jacobian(z, u)
                derivative = A @ dz
                derivative[:, n : n + m] += self.input_matrix(z)
                slopes.append(slope)
                derivatives.append(derivative)
            rate = sum(w * s for w, s in zip(_WEIGHTS, slopes)) / 6.0
            step = seed + h / 6.0 * sum(w * d for w, d in zip(_WEIGHTS, derivatives))
            step[:, -1] += rate
            steps.append(step)
            x = x + h * rate
        by_controls = np.empty((len(steps), n, m))
        by_step = np.zeros(n)
        to_end = np.eye(n)
        for k in range(len(steps) - 1, -1, -1):
            by_controls[k] = to_end @ steps[k][:, n : n + m]
            by_step += to_end @ steps[k][:, -1]
            to_end = to_end @ steps[k][:, :n]
        return x, by_controls, by_step
