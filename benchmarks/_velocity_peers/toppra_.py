r"""TOPP-RA on the straight joint-space path: the path-constrained peer of issue 18.

The path is :math:`q(s) = q_0 + s (q_1 - q_0)`, :math:`s \in [0, 1]`, traversed from
rest to rest. TOPP-RA (Pham & Pham, 2018) finds the fastest admissible path velocity
:math:`\dot s(s)` on a grid of :math:`s` subject to

.. math::

    \tau^- \le M(q) (q' \ddot s + q'' \dot s^2) + h(q, q' \dot s) \le \tau^+,\qquad
    |q'_j \dot s| \le v^{max}_j,

with the torques from ``pinocchio.rnea`` on the robot's model (toppra's
``JointTorqueConstraint``, interpolation discretisation) and its
``JointVelocityConstraint``. Its :math:`t_f` is the minimum time *along this path*,
an upper bound on the free-path minimum that lagbang computes. The trajectory is
toppra's constant-acceleration parametrisation between grid points, sampled in
:func:`solve_toppra` at many more instants and checked against both limits with
``pinocchio.rnea``, independently of toppra's constraint code.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .result import PeerResult, TrajectoryCheck, Vector

try:
    import toppra
    import toppra.algorithm
    import toppra.constraint
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "the velocity-limit peers need toppra, which is not installed: install it by "
        '`pip install -e ".[bench]"` (or `pip install toppra`)'
    ) from exc

#: Grid points of the path parameter (issue 18: at least 2000).
GRIDPOINTS = 2001
#: Instants at which the returned trajectory is checked.
CHECK_SAMPLES = 20001


class _InverseDynamics:
    """``(q, v, a) -> pinocchio.rnea(model, data, q, v, a)``, toppra's ``inv_dyn``."""

    def __init__(self, model: pin.Model) -> None:
        self.model, self.data = model, model.createData()

    def __call__(self, q: Vector, v: Vector, a: Vector) -> Vector:
        return np.array(pin.rnea(self.model, self.data, q, v, a))


def solve_toppra(
    model: pin.Model,
    start: ArrayLike,
    goal: ArrayLike,
    torque_limit: ArrayLike,
    velocity_limit: ArrayLike,
    *,
    gridpoints: int = GRIDPOINTS,
    check_samples: int = CHECK_SAMPLES,
) -> tuple[PeerResult, object | None]:
    """Time-optimal rest-to-rest parametrisation of the straight path ``start -> goal``.

    Parameters
    ----------
    model
        Pinocchio model (its gravity is used); revolute or prismatic joints, ``nq == nv``.
    start, goal : array_like, shape (nv,)
        Joint positions [rad or m].
    torque_limit, velocity_limit : array_like, shape (nv,)
        Symmetric bounds :math:`|\\tau_j| \\le` ``torque_limit[j]`` [N·m or N] and
        :math:`|\\dot q_j| \\le` ``velocity_limit[j]`` [rad/s or m/s].
    gridpoints
        Number of evenly spaced grid points of :math:`s` (>= 2000 for issue 18).
    check_samples
        Evenly spaced instants of the independent check.

    Returns
    -------
    result : PeerResult
        ``status`` is toppra's ``ParameterizationReturnCode`` name (``"Ok"`` on success).
    trajectory : toppra ``ParametrizeConstAccel`` or None
        ``trajectory(t, order)`` gives positions, velocities (order 1) or
        accelerations (order 2) at the times ``t`` [s]; None on failure.
    """
    q0, q1 = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    tau_max = np.asarray(torque_limit, dtype=float)
    v_max = np.asarray(velocity_limit, dtype=float)
    wall, cpu = time.perf_counter(), time.process_time()
    path = toppra.interpolator.PolynomialPath(np.column_stack([q0, q1 - q0]))
    torque = toppra.constraint.JointTorqueConstraint(
        _InverseDynamics(model),
        np.column_stack([-tau_max, tau_max]),
        np.zeros(model.nv),
        discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
    )
    velocity = toppra.constraint.JointVelocityConstraint(v_max)
    algorithm = toppra.algorithm.TOPPRA(
        [velocity, torque],
        path,
        gridpoints=np.linspace(0.0, 1.0, gridpoints),
        solver_wrapper="seidel",
        parametrizer="ParametrizeConstAccel",
    )
    trajectory = algorithm.compute_trajectory(0.0, 0.0)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    code = algorithm.problem_data.return_code
    details = {"gridpoints": gridpoints, "solver_wrapper": "seidel", "path": "straight"}
    if trajectory is None:
        result = PeerResult(
            "toppra", False, code.name, code.value, float("nan"), wall, cpu, 0, None, details
        )
        return result, None
    final_time = float(trajectory.duration)
    check = check_trajectory(model, trajectory, final_time, q1, tau_max, v_max, check_samples)
    success = code.name == "Ok"
    result = PeerResult(
        "toppra", success, code.name, code.value, final_time, wall, cpu, 0, check, details
    )
    return result, trajectory


def check_trajectory(
    model: pin.Model,
    trajectory: object,
    final_time: float,
    goal: Vector,
    tau_max: Vector,
    v_max: Vector,
    samples: int = CHECK_SAMPLES,
) -> TrajectoryCheck:
    """Sample ``trajectory(t, order)`` and compare its ``rnea`` torques and velocities
    with the limits (shapes (nv,), [N·m or N] and [rad/s or m/s])."""
    times = np.linspace(0.0, final_time, samples)
    q, v, a = (np.asarray(trajectory(times, order)) for order in (0, 1, 2))  # type: ignore[operator]
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q[k], v[k], a[k]) for k in range(samples)])
    goal_error = max(float(np.max(np.abs(q[-1] - goal))), float(np.max(np.abs(v[-1]))))
    return TrajectoryCheck(
        samples=samples,
        goal_error=goal_error,
        max_velocity_ratio=float(np.max(np.abs(v) / v_max)),
        max_torque_ratio=float(np.max(np.abs(tau) / tau_max)),
        how="toppra trajectory at evenly spaced instants; torques by pinocchio.rnea",
    )
