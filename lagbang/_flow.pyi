"""Type stub of the compiled extension built from src/flow.cpp."""

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

_Array = NDArray[np.float64]

#: Joint kinds ArcFlow builds: Pinocchio shortname -> (family, needs an axis).
JOINT_KINDS: dict[str, tuple[str, bool]]

class ArcFlow:
    def __init__(
        self,
        kinds: Sequence[str],
        parents: Sequence[int],
        axes: Sequence[ArrayLike],
        rotations: Sequence[ArrayLike],
        translations: Sequence[ArrayLike],
        masses: Sequence[float],
        levers: Sequence[ArrayLike],
        inertias: Sequence[ArrayLike],
        armature: ArrayLike,
        gravity: ArrayLike,
    ) -> None: ...
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    def acceleration(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> _Array: ...
    def acceleration_derivatives(
        self, q: ArrayLike, v: ArrayLike, tau: ArrayLike
    ) -> tuple[_Array, _Array]: ...
    def propagate(
        self,
        x: ArrayLike,
        tau: ArrayLike,
        duration: float,
        transition: bool,
        rtol: float,
        atol: float,
        max_time: float = ...,
    ) -> tuple[_Array, _Array | None]: ...
    def propagate_arcs(
        self,
        x: ArrayLike,
        torques: ArrayLike,
        durations: ArrayLike,
        transition: bool,
        rtol: float,
        atol: float,
        max_time: float = ...,
    ) -> tuple[_Array, _Array | None]: ...
    def input_matrices(self, states: ArrayLike) -> _Array: ...
    def velocities(self, states: ArrayLike, torques: ArrayLike) -> _Array: ...
    def rk4_shooting(
        self, x0: ArrayLike, torques: ArrayLike, h: float
    ) -> tuple[_Array, _Array, _Array]: ...
    def terminal_jacobian(
        self,
        nodes: ArrayLike,
        transitions: ArrayLike,
        torques: ArrayLike,
        switch_node: ArrayLike,
    ) -> _Array: ...
    def sample_arc(
        self,
        x: ArrayLike,
        tau: ArrayLike,
        duration: float,
        samples: int,
        rtol: float,
        atol: float,
        max_time: float = ...,
    ) -> tuple[_Array, _Array, _Array]: ...
