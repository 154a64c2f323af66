r"""State bounds :math:`|x_i| \le c_i`, each held by one control on the arcs that ride it.

A robot's joint velocity limit is the bound on state ``n + j`` (the velocity
of joint ``j``) held by the joint's own torque: on an arc that rides it,
:math:`\dot q_j = \pm v_{max,j}` and :math:`\ddot q_j = 0`, the torque being
whatever the dynamics need (the *holding* control).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InvalidInputError
from ..system import ControlAffineSystem

Vector = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class StateBounds:
    r"""Bounds :math:`|x_{i_b}| \le c_b` on chosen state components.

    Parameters
    ----------
    states : array_like of int, shape (b,)
        The bounded state components :math:`i_b` (0-based, distinct).
    limits : array_like, shape (b,)
        :math:`c_b > 0`, in the state's units; ``inf`` never binds, but lets the
        control coast (hold the component at its value, kind :data:`~lagbang.schedule.COAST`).
    controls : array_like of int, shape (b,)
        The control that holds each bound on an arc riding it (distinct): its
        value there solves :math:`\dot x_{i_b} = 0`. Bound ``b`` is first
        order: :math:`F_{i_b, j_b}(x) \ne 0`.

    Raises
    ------
    InvalidInputError
        On a limit that is not a finite number > 0, repeated or out-of-range
        indices.
    """

    states: NDArray[np.int64]
    limits: Vector
    controls: NDArray[np.int64]

    def __init__(self, states: ArrayLike, limits: ArrayLike, controls: ArrayLike) -> None:
        i = np.atleast_1d(np.asarray(states)).astype(np.int64)
        c = np.atleast_1d(np.asarray(limits, dtype=float))
        j = np.atleast_1d(np.asarray(controls)).astype(np.int64)
        if not (i.ndim == c.ndim == j.ndim == 1 and i.size == c.size == j.size):
            raise InvalidInputError(
                "state_bounds", "states, limits and controls must be 1-D of one length"
            )
        bad = ~(c > 0.0)
        if bad.any():
            raise InvalidInputError(
                "velocity_limits",
                f"every limit must be a number > 0 (inf: unbounded), got {c[bad].tolist()} for "
                f"state(s) {i[bad].tolist()}: raise it, or leave that component unbounded",
            )
        if np.unique(i).size != i.size or np.unique(j).size != j.size:
            raise InvalidInputError(
                "state_bounds", "each state and each control may appear in one bound only"
            )
        for name, values in (("states", i), ("limits", c), ("controls", j)):
            values.setflags(write=False)
            object.__setattr__(self, name, values)

    @property
    def size(self) -> int:
        """Number of bounds ``b``."""
        return int(self.states.size)

    def check(self, system: ControlAffineSystem) -> None:
        """Raise :class:`InvalidInputError` if an index is out of range for ``system``."""
        if self.size and (self.states.min() < 0 or self.states.max() >= system.n_states):
            raise InvalidInputError(
                "state_bounds", f"state indices must lie in 0..{system.n_states - 1}"
            )
        if self.size and (self.controls.min() < 0 or self.controls.max() >= system.n_controls):
            raise InvalidInputError(
                "state_bounds", f"control indices must lie in 0..{system.n_controls - 1}"
            )

    def of_control(self, j: int) -> int:
        """The bound that control ``j`` holds, or -1."""
        hit = np.flatnonzero(self.controls == j)
        return int(hit[0]) if hit.size else -1

    def check_state(self, x: Vector, name: str, tol: float = 0.0) -> None:
        """Raise :class:`InvalidInputError` if ``x`` violates a bound by more than ``tol``."""
        values = np.abs(x[self.states])
        over = values > self.limits + tol
        if over.any():
            b = int(np.flatnonzero(over)[0])
            raise InvalidInputError(
                name,
                f"state {int(self.states[b])} is {float(x[self.states[b]]):.6g}, outside its "
                f"bound +-{float(self.limits[b]):.6g}: choose a value within the limits",
            )


def velocity_bounds(n_joints: int, actuated: Sequence[int], limits: ArrayLike) -> StateBounds:
    """The :class:`StateBounds` of joint velocity limits of a robot with state ``[q, v]``.

    Parameters
    ----------
    n_joints
        Number of joints ``nv``.
    actuated : sequence of int
        The joint driven by each control, in control order.
    limits : array_like, shape (nv,)
        [rad/s or m/s] per joint; ``inf`` leaves a joint unbounded. A bounded
        joint must be actuated; every actuated joint gets a bound (``inf`` ones only
        let it coast).
    """
    c = np.asarray(limits, dtype=float).reshape(-1)
    finite = np.flatnonzero(np.isfinite(c))
    control_of = {int(joint): k for k, joint in enumerate(actuated)}
    missing = [int(j) for j in finite if int(j) not in control_of]
    if missing:
        raise InvalidInputError(
            "velocity_limits",
            f"joint(s) {missing} are not actuated, so no torque can hold their velocity: "
            "give them an infinite limit",
        )
    joints = np.array(sorted(control_of), dtype=np.int64)
    return StateBounds(n_joints + joints, c[joints], [control_of[int(j)] for j in joints])
