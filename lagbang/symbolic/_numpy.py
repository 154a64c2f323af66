"""The fallback of :mod:`lagbang.symbolic` without a C compiler: :func:`sympy.lambdify`.

The derivatives are still the exact symbolic ones; only the evaluation is
NumPy's and the integrator SciPy's (Python runs at every step).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import sympy
from numpy.typing import ArrayLike, NDArray

from ..system import ControlAffineSystem, Matrix, Vector
from .model import SymbolicModel


class LambdifiedSystem(ControlAffineSystem):
    """A :class:`~lagbang.symbolic.model.SymbolicModel` evaluated by NumPy.

    Parameters
    ----------
    model
        The expressions.
    lower, upper
        Control bounds, shape ``(m,)``.
    state_names, control_names
        Labels.
    """

    def __init__(
        self,
        model: SymbolicModel,
        lower: ArrayLike,
        upper: ArrayLike,
        state_names: Sequence[str],
        control_names: Sequence[str],
    ) -> None:
        self.model = model
        n, m = model.n, model.m
        x, u = model.x, model.u
        self._rates = _compiled([x, u], sympy.Matrix(model.rates), (n,))
        self._rates_jacobian = _compiled([x, u], model.jacobian, (n, n))
        drift = _compiled([x], sympy.Matrix(model.drift()), (n,))
        zero = dict.fromkeys(u, sympy.Integer(0))
        drift_jacobian = _compiled([x], model.jacobian.xreplace(zero), (n, n))
        input_matrix = _compiled([x], model.input_matrix, (n, m))
        input_jacobian = _compiled([x], sympy.Matrix(model.input_jacobian), (n, m, n))
        super().__init__(
            drift,
            input_matrix,
            lower,
            upper,
            drift_jacobian,
            input_jacobian,
            state_names=state_names,
            control_names=control_names,
            state_dimension=n,
        )

    def dynamics(self, x: Vector, u: Vector) -> Vector:
        return self._rates(x, u)

    def state_jacobian(self, x: Vector, u: Vector) -> Matrix:
        return self._rates_jacobian(x, u)

    def dynamics_and_jacobian(self, x: Vector, u: Vector) -> tuple[Vector, Matrix]:
        return self._rates(x, u), self._rates_jacobian(x, u)


def _compiled(
    arguments: list[tuple[sympy.Symbol, ...]], matrix: sympy.Matrix, shape: tuple[int, ...]
) -> Callable[..., NDArray[np.float64]]:
    """``matrix`` as a NumPy function of the argument vectors, returning ``shape``."""
    function = sympy.lambdify(arguments, matrix, "numpy", cse=True)

    def evaluate(*values: Vector) -> NDArray[np.float64]:
        return np.asarray(function(*values), dtype=float).reshape(shape)

    return evaluate
