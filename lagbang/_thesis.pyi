"""Type stub of the compiled extension built from src/thesis/module.cpp."""

import numpy as np
from numpy.typing import ArrayLike, NDArray

_Array = NDArray[np.float64]

#: (n, m, velocity, dynamics, transition, input_matrix, input_jacobian) of each system, the
#: arguments of lagbang._equations.GeneratedFlow.
EQUATIONS: dict[str, tuple[int, int, int, int, int, int, int]]

def pendulum_mass_and_bias(
    q: ArrayLike, v: ArrayLike, gravity: float
) -> tuple[_Array, _Array]: ...
def pendulum_partials(q: ArrayLike, v: ArrayLike, gravity: float) -> tuple[_Array, _Array]: ...
