r"""A start for robots whose velocity limits bind hard: synchronised trapezoids.

Each joint alone is taken as a double integrator with the acceleration its own
torque gives it at the start (:math:`a_j = |(M^{-1})_{jj}|\,u^+_j`, gravity
ignored, as :meth:`lagbang.Robot.time_scale`) and its velocity limit
:math:`v_j`. The slowest joint rest to rest sets :math:`t_f`: it accelerates,
holds its limit, decelerates (``+ V+ -``), or, too short a move to reach it,
switches once (``+ -``). Every other joint reaches its goal at the same
:math:`t_f` by accelerating, *coasting* at the speed
:math:`w_j = (a_j t_f - \sqrt{a_j^2 t_f^2 - 4 a_j d_j})/2` and decelerating
(``+ C -``); a joint that does not move coasts at rest. The structure has as
many unknowns as conditions, so Gauss-Newton alone places its instants.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..robot import Robot
from ..schedule import COAST, Schedule
from .bounds import StateBounds

Vector = NDArray[np.float64]


def _joints(
    robot: Robot, bounds: StateBounds, x0: Vector, target: Vector
) -> tuple[Vector, Vector, Vector] | None:
    """Each joint's move [rad or m], acceleration and velocity limit of the module
    docstring's model, or None (not rest to rest, or a bound that is not a joint
    velocity held by its own torque)."""
    n = robot.n_joints
    if np.any(x0[n:] != 0.0) or np.any(target[n:] != 0.0) or robot.n_controls != n:
        return None
    if not np.array_equal(bounds.states, n + bounds.controls):
        return None
    vmax = np.full(n, np.inf)
    vmax[bounds.controls] = bounds.limits
    minv = np.abs(robot.input_matrix(x0)[n:, :])
    accel = np.diag(minv) * np.minimum(robot.upper, -robot.lower)
    return target[:n] - x0[:n], accel, vmax


def bang_bang_peak_ratio(robot: Robot, bounds: StateBounds, x0: Vector, target: Vector) -> float:
    r"""The largest ratio of a joint's peak speed rest to rest without its velocity
    limit, :math:`\sqrt{d_j a_j}` in the module docstring's model, to that limit; NaN
    where the model does not apply (:func:`synchronised_start` is None)."""
    joints = _joints(robot, bounds, x0, target)
    if joints is None:
        return float("nan")
    d, accel, vmax = joints
    return float((np.sqrt(np.abs(d) * accel) / vmax).max(initial=0.0))


def synchronised_start(
    robot: Robot, bounds: StateBounds, x0: Vector, target: Vector
) -> Schedule | None:
    """The start of the module docstring, or None (a move that does not end at rest, or
    a bound that is not a joint velocity held by its own torque)."""
    joints = _joints(robot, bounds, x0, target)
    if joints is None:
        return None
    d, accel, vmax = joints
    n = robot.n_joints
    dist = np.abs(d)
    with np.errstate(divide="ignore", invalid="ignore"):
        cruise = dist >= vmax**2 / accel
        times = np.where(cruise, dist / vmax + vmax / accel, 2.0 * np.sqrt(dist / accel))
    if not np.isfinite(times).all() or times.max() <= 0.0:
        return None
    tf = float(times.max())
    slowest = int(np.argmax(times))
    kinds: list[list[int]] = []
    switches: list[list[float]] = []
    for j in range(n):
        s = 1 if d[j] >= 0.0 else -1
        if dist[j] == 0.0:
            kinds.append([COAST])
            switches.append([])
        elif j == slowest and cruise[j]:
            ramp = vmax[j] / accel[j]
            kinds.append([s, 2 * s, -s])
            switches.append([ramp, tf - ramp])
        elif j == slowest:
            kinds.append([s, -s])
            switches.append([tf / 2.0])
        else:
            a = accel[j]
            w = 0.5 * (a * tf - np.sqrt(max(a * a * tf * tf - 4.0 * a * dist[j], 0.0)))
            kinds.append([s, COAST, -s])
            switches.append([w / a, tf - w / a])
    initial = [int(np.sign(k[0])) for k in kinds]
    return Schedule(initial, switches, tf, kinds)
