"""Type stub of the compiled extension built from src/equations.cpp."""

import numpy as np
from numpy.typing import ArrayLike, NDArray

_Array = NDArray[np.float64]

class _Arcs:
    """The arc calls of src/arc_integrator.hpp (LinearFlow: exact, tolerances unused).

    ``max_time`` [s] is a wall-time budget, checked before every step (LinearFlow: every
    arc of propagate_arcs); past it they raise :class:`lagbang.exceptions.OutOfTime`.
    """

    def propagate(
        self,
        x: ArrayLike,
        u: ArrayLike,
        duration: float,
        transition: bool,
        rtol: float,
        atol: float,
        max_time: float = ...,
    ) -> tuple[_Array, _Array | None]: ...
    def propagate_arcs(
        self,
        x: ArrayLike,
        controls: ArrayLike,
        durations: ArrayLike,
        transition: bool,
        rtol: float,
        atol: float,
        max_time: float = ...,
    ) -> tuple[_Array, _Array | None]: ...
    def terminal_jacobian(
        self,
        nodes: ArrayLike,
        transitions: ArrayLike,
        controls: ArrayLike,
        switch_node: ArrayLike,
    ) -> _Array: ...
    def sample_arc(
        self,
        x: ArrayLike,
        u: ArrayLike,
        duration: float,
        samples: int,
        rtol: float,
        atol: float,
        max_time: float = ...,
    ) -> tuple[_Array, _Array, _Array]: ...

class LinearFlow(_Arcs):
    def __init__(self, A: ArrayLike, B: ArrayLike) -> None: ...

class _EquationFlow(_Arcs):
    @property
    def n_states(self) -> int: ...
    @property
    def n_controls(self) -> int: ...
    def dynamics(self, x: ArrayLike, u: ArrayLike) -> _Array: ...
    def dynamics_and_jacobian(self, x: ArrayLike, u: ArrayLike) -> tuple[_Array, _Array]: ...
    def input_matrix(self, x: ArrayLike) -> _Array: ...
    def input_matrices(self, states: ArrayLike) -> _Array: ...
    def velocities(self, states: ArrayLike, controls: ArrayLike) -> _Array: ...
    def rk4_shooting(
        self, x0: ArrayLike, controls: ArrayLike, h: float
    ) -> tuple[_Array, _Array, _Array]: ...
    def input_jacobian(self, x: ArrayLike) -> _Array: ...

class GeneratedFlow(_EquationFlow):
    """Generated C functions (lagbang.symbolic at run time, lagbang._thesis compiled in), by
    their addresses: see src/generated_equations.hpp for their signatures."""

    def __init__(
        self,
        n: int,
        m: int,
        velocity: int,
        dynamics: int,
        transition: int,
        input_matrix: int,
        input_jacobian: int,
    ) -> None: ...
