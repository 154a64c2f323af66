"""Joint limits along a trajectory: position, speed and holding-torque violations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import positive_number
from ..bounded.bounds import StateBounds, velocity_bounds
from ..exceptions import InvalidInputError
from ..robot import Robot
from ..robot.joints import PRISMATIC

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

#: Samples along the trajectory at which :func:`check_limits` evaluates the limits
#: (every switch instant is sampled too).
DEFAULT_LIMIT_SAMPLES = 2001
#: Amount [rad, m or rad/s, m/s] by which a limit may be exceeded before it counts.
DEFAULT_LIMIT_TOL = 1e-9

#: Limit kinds of :class:`LimitViolation`.
LIMIT_KINDS = ("position_lower", "position_upper", "velocity", "torque")


def joint_units(robot: Robot) -> list[str]:
    """Unit of each joint coordinate, in joint order: ``"m"`` (prismatic) or ``"rad"``."""
    kinds = [joint.shortname() for joint in robot.model.joints[1:]]
    return ["m" if kind in PRISMATIC else "rad" for kind in kinds]


@dataclass(frozen=True)
class LimitViolation:
    """One stretch of trajectory on which a joint exceeds a URDF limit.

    Attributes
    ----------
    joint : str
        Joint name.
    kind : str
        ``"position_lower"``, ``"position_upper"``, ``"velocity"`` (``|v|`` above
        the velocity limit) or ``"torque"`` (a holding torque outside the torque
        limits, on an arc that rides a speed limit).
    time : float
        Time [s] of the worst sample of the stretch.
    value : float
        Position [rad or m], velocity [rad/s or m/s] or torque [N·m or N] there.
    bound : float
        The limit exceeded (for ``"velocity"``: the speed limit, ``> 0``).
    start, end : float
        First and last violating sample times [s] of the stretch.
    """

    joint: str
    kind: str
    time: float
    value: float
    bound: float
    start: float
    end: float

    def describe(self, unit: str = "") -> str:
        """One line naming the joint, the time, the value and the bound, in ``unit``."""
        if self.kind == "velocity":
            rate = f" {unit}/s" if unit else ""
            shown = f"speed {abs(self.value):.6g}{rate} > limit {self.bound:.6g}{rate}"
        elif self.kind == "torque":
            force = {"rad": " N·m", "m": " N"}.get(unit, "")
            shown = f"holding torque {self.value:.6g}{force} beyond limit {self.bound:.6g}{force}"
        else:
            side = "<" if self.kind == "position_lower" else ">"
            length = f" {unit}" if unit else ""
            shown = f"position {self.value:.6g}{length} {side} limit {self.bound:.6g}{length}"
        return (
            f"joint {self.joint!r} {shown} at t = {self.time:.6g} s "
            f"(from {self.start:.6g} to {self.end:.6g} s)"
        )


def check_limits(
    robot: Robot,
    times: Vector,
    states: Matrix,
    tol: float = DEFAULT_LIMIT_TOL,
    velocity_limit: Vector | None = None,
    torques: Matrix | None = None,
) -> list[LimitViolation]:
    """Every stretch of samples on which a joint position, velocity or torque leaves its
    limits.

    Parameters
    ----------
    robot
        Gives :attr:`~Robot.position_lower`, :attr:`~Robot.position_upper` and
        :attr:`~Robot.velocity_limit` (±inf where the URDF has none).
    times : ndarray, shape (N,)
        Sample times [s], ascending.
    states : ndarray, shape (N, 2 nv)
        States ``[q, v]`` at ``times``.
    tol
        A sample violates a limit when it exceeds it by more than ``tol``.
    velocity_limit : ndarray, shape (nv,), optional
        Speed limits [rad/s or m/s] instead of the URDF's.
    torques : ndarray, shape (N, m), optional
        Actuated torques [N·m or N] at ``times``, checked against the robot's torque
        bounds (a plan's holding torques; bang arcs are at the bounds by construction).

    Returns
    -------
    list of LimitViolation
        Sorted by start time, then joint order.
    """
    n = robot.n_joints
    q, v = states[:, :n], states[:, n:]
    tol = positive_number(tol, "tol", zero=True)
    speed = robot.velocity_limit if velocity_limit is None else velocity_limit
    checks = [
        ("position_lower", robot.position_lower - q, q, robot.position_lower),
        ("position_upper", q - robot.position_upper, q, robot.position_upper),
        ("velocity", np.abs(v) - speed, v, speed),
    ]
    if torques is not None:  # in joint columns; unactuated joints are unbounded
        columns = [robot.joint_names.index(name) for name in robot.actuated_joint_names]
        tau = np.zeros((times.size, n))
        tau[:, columns] = torques
        upper, lower = np.full(n, np.inf), np.full(n, -np.inf)
        upper[columns], lower[columns] = robot.upper, robot.lower
        checks += [("torque", tau - upper, tau, upper), ("torque", lower - tau, tau, lower)]
    found: list[tuple[float, int, LimitViolation]] = []
    for kind, excess, values, bounds in checks:
        for i in range(n):
            for run in _runs(excess[:, i] > tol):
                worst = run[int(np.argmax(excess[run, i]))]
                record = LimitViolation(
                    joint=robot.joint_names[i],
                    kind=kind,
                    time=float(times[worst]),
                    value=float(values[worst, i]),
                    bound=float(bounds[i]),
                    start=float(times[run[0]]),
                    end=float(times[run[-1]]),
                )
                found.append((record.start, i, record))
    found.sort(key=lambda item: (item[0], item[1]))
    return [record for _, _, record in found]


def _runs(mask: NDArray[np.bool_]) -> list[NDArray[np.intp]]:
    """Index arrays of the maximal runs of True in ``mask``."""
    index = np.flatnonzero(mask)
    if index.size == 0:
        return []
    return np.split(index, np.flatnonzero(np.diff(index) > 1) + 1)


def velocity_limit_bounds(robot: Robot, limits: ArrayLike | str | None) -> StateBounds | None:
    """The :class:`StateBounds` of :func:`plan`'s ``velocity_limits``, or None."""
    if limits is None:
        return None
    n = robot.n_joints
    if isinstance(limits, str):
        if limits != "urdf":
            raise InvalidInputError(
                "velocity_limits",
                f'must be "urdf", an array of {n} speeds or None, got {limits!r}',
            )
        values = robot.velocity_limit.copy()
        actuated = [robot.joint_names.index(name) for name in robot.actuated_joint_names]
        missing = [robot.joint_names[i] for i in actuated if not np.isfinite(values[i])]
        if missing:
            raise InvalidInputError(
                "velocity_limits",
                f"the URDF gives no <limit velocity> for {missing}: add one, or pass "
                "velocity_limits=[...] with inf for the joints to leave unbounded",
            )
    else:
        values = np.asarray(limits, dtype=float).reshape(-1)
        if values.size != n or np.isnan(values).any() or (values <= 0.0).any():
            raise InvalidInputError(
                "velocity_limits",
                f"expected {n} speeds > 0 [rad/s or m/s] (inf: unbounded), got {limits!r}",
            )
    actuated = [robot.joint_names.index(name) for name in robot.actuated_joint_names]
    return velocity_bounds(n, actuated, values)


def joint_speed_limits(robot: Robot, bounds: StateBounds) -> Vector:
    """The speed limit of every joint [rad/s or m/s] under ``bounds`` (inf where none)."""
    out = np.full(robot.n_joints, np.inf)
    out[bounds.states - robot.n_joints] = bounds.limits
    return out
