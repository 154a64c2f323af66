"""Plan files: lossless JSON, sampled CSV, and ROS ``trajectory_msgs/JointTrajectory`` dicts.

JSON format ``lagbang.plan/3`` (one object; floats are written with ``repr``,
so they read back bit for bit)::

    format          "lagbang.plan/3"
    robot           name, source ("urdf" or "example-robot-data"), urdf (path),
                    gravity [m/s²] (3,), actuated (joint names, control order),
                    torque_lower, torque_upper [N·m or N] (m,),
                    fingerprint ("sha256:...", lagbang.fingerprint of the dynamics)
    joints          per joint: name, unit ("rad"/"m"), position_lower,
                    position_upper, velocity_limit (null where unbounded)
    start, goal     {"q": (nv,), "v": (nv,)}
    final_time      t_f [s], > 0
    controls        per actuated joint: joint, lower, upper (= the robot's torque
                    limits), initial (+1/-1), switch_times [s] (ascending, in
                    [0, t_f]), kinds (one per arc: "+", "-", "V+", "V-", "C";
                    ``lagbang.schedule.KIND_NAMES``)
    velocity_limits the joint speed limits the plan holds, (nv,) with null where
                    unbounded, or null for a torque-only plan
    terminal_error  X(t_f) - X_d, (2 nv,) (inf where nothing was simulated)
    certificate     ok, worst_violation, message (null: no schedule reached the goal)
    solver          status, message, success, iterations, wall_time [s]
    limit_violations  per stretch: joint, kind, time, value, bound, start, end
    status, success, message   the plan's verdict

Earlier formats are still read: ``lagbang.plan/2`` has no ``robot.fingerprint``,
and ``lagbang.plan/1`` neither ``kinds`` nor ``velocity_limits`` (a torque-only plan).

A file is evidence, not a verdict: reading one checks every field's type,
finiteness and length (:class:`~lagbang.exceptions.PlanFileError` names the
first bad one), re-simulates the schedule on the robot the file names and
recomputes ``terminal_error``, ``certificate``, ``limit_violations`` and the
verdict (:mod:`lagbang.plans.recheck`); the file's own values of those are not kept.

Every file is written atomically: into a temporary file beside the
destination, then renamed over it, so a failure never leaves a partial file.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._files import atomic_write
from ..exceptions import InvalidInputError, PlanFileError
from ..robot import EXAMPLE_ROBOTS, Robot
from ..robot.fingerprint import robot_fingerprint
from ..schedule import KIND_NAMES
from .fields import FORMATS, RobotRecord
from .limits import joint_speed_limits, joint_units

if TYPE_CHECKING:
    from .motion import Plan

logger = logging.getLogger(__name__)

#: Version string in the ``format`` field of the plan files written.
FORMAT = FORMATS[-1]
#: Largest plan file read [bytes]; a plan of a six-joint arm takes some kilobytes.
MAX_FILE_BYTES = 16 * 2**20


def _bound(value: float) -> float | None:
    return None if np.isinf(value) else float(value)


def _floats(values: Any) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float)]


def robot_source(robot: Robot) -> str:
    entry = EXAMPLE_ROBOTS.get(robot.name)
    path = robot.urdf_path
    if entry is not None and path is not None and path.as_posix().endswith(entry.urdf):
        return "example-robot-data"
    return "urdf"


def plan_to_dict(plan: Plan) -> dict[str, Any]:
    """The JSON-ready dict of format :data:`FORMAT` (see the module docstring)."""
    robot = plan.robot
    n = robot.n_joints
    units = joint_units(robot)
    certificate = plan.certificate
    return {
        "format": FORMAT,
        "robot": {
            "name": robot.name,
            "source": robot_source(robot),
            "urdf": None if robot.urdf_path is None else str(robot.urdf_path),
            "gravity": _floats(robot.model.gravity.linear),
            "actuated": list(robot.actuated_joint_names),
            "torque_lower": _floats(robot.lower),
            "torque_upper": _floats(robot.upper),
            "fingerprint": robot_fingerprint(robot),
        },
        "joints": [
            {
                "name": name,
                "unit": units[i],
                "position_lower": _bound(robot.position_lower[i]),
                "position_upper": _bound(robot.position_upper[i]),
                "velocity_limit": _bound(robot.velocity_limit[i]),
            }
            for i, name in enumerate(robot.joint_names)
        ],
        "start": {"q": _floats(plan.start[:n]), "v": _floats(plan.start[n:])},
        "goal": {"q": _floats(plan.goal[:n]), "v": _floats(plan.goal[n:])},
        "final_time": float(plan.final_time),
        "controls": [
            {
                "joint": name,
                "lower": float(robot.lower[j]),
                "upper": float(robot.upper[j]),
                "initial": int(plan.schedule.initial[j]),
                "switch_times": _floats(plan.schedule.switch_times[j]),
                "kinds": [KIND_NAMES[int(k)] for k in plan.schedule.arc_kinds(j)],
            }
            for j, name in enumerate(robot.actuated_joint_names)
        ],
        "velocity_limits": None
        if plan.velocity_bounds is None
        else [_bound(v) for v in joint_speed_limits(robot, plan.velocity_bounds)],
        "terminal_error": _floats(plan.terminal_error),
        "certificate": None
        if certificate is None
        else {
            "ok": bool(certificate.ok),
            "worst_violation": float(certificate.worst_violation),
            "message": str(certificate.message),
        },
        "solver": plan.solver.to_json(),
        "limit_violations": [dataclasses.asdict(item) for item in plan.limit_violations],
        "status": plan.status,
        "success": plan.success,
        "message": plan.message,
    }


def rebuild_robot(record: RobotRecord) -> Robot:
    options: dict[str, Any] = {
        "gravity": record.gravity,
        "actuated": record.actuated,
        "torque_limits": np.array([record.torque_lower, record.torque_upper]),
    }
    if record.source == "example-robot-data":
        return Robot.from_example_robot_data(record.name, **options)
    if record.urdf is None:
        raise InvalidInputError(
            "robot", "the plan file names no URDF; pass robot= to rebuild it yourself"
        )
    return Robot.from_urdf(record.urdf, **options)


def write_json(plan: Plan, path: str | os.PathLike[str]) -> None:
    """Write ``plan`` to ``path`` as JSON of format :data:`FORMAT`, atomically."""
    data = plan_to_dict(plan)
    with atomic_write(path) as stream:
        json.dump(data, stream, indent=2)
        stream.write("\n")
    logger.info("wrote plan %s", path)


def read_plan_data(path: str | os.PathLike[str]) -> Any:
    """The parsed JSON of a plan file (read and re-checked by :meth:`Plan.from_json`).

    Raises
    ------
    PlanFileError
        If the file is larger than :data:`MAX_FILE_BYTES` or not UTF-8 JSON.
    InvalidInputError
        If ``path`` is not a path.
    OSError
        If the file cannot be read.
    """
    if not isinstance(path, str | os.PathLike):
        raise InvalidInputError(
            "path", f"must be a file path (str or os.PathLike), got {type(path).__name__}"
        )
    with Path(path).open("rb") as stream:
        raw = stream.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise PlanFileError(
            "", f"{path} is larger than {MAX_FILE_BYTES} bytes, more than any plan file"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PlanFileError("", f"{path} is not a JSON text file ({exc})") from exc
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, integers over 4300 digits
        raise PlanFileError("", f"{path} is not valid JSON ({exc})") from exc
    return data


# -- samples ------------------------------------------------------------------
def csv_header(robot: Robot) -> list[str]:
    """Column names: ``t``, then ``q_<joint>``, ``v_<joint>``, ``tau_<joint>`` in joint order."""
    names = robot.joint_names
    return ["t", *(f"{kind}_{name}" for kind in ("q", "v", "tau") for name in names)]


def _csv_lines(plan: Plan, dt: float) -> Iterator[str]:
    times, q, v, tau = plan.sample(dt)
    yield ",".join(csv_header(plan.robot)) + "\n"
    for row in np.column_stack((times, q, v, tau)):
        yield ",".join(repr(float(value)) for value in row) + "\n"


def write_csv(plan: Plan, path: str | os.PathLike[str], dt: float) -> None:
    """Write the trajectory sampled every ``dt`` [s] (:meth:`Plan.sample`) as CSV, atomically.

    Columns are :func:`csv_header`: time [s], positions [rad or m], velocities
    [rad/s or m/s] and joint torques [N·m or N], one row per sample; the torque
    is the one applied from that sample on (right-continuous at switches).
    """
    with atomic_write(path) as stream:
        for line in _csv_lines(plan, dt):
            stream.write(line)
    logger.info("wrote samples %s", path)


def _duration(seconds: float) -> dict[str, int]:
    """``builtin_interfaces/Duration`` of ``seconds`` [s], nanoseconds rounded."""
    total = round(seconds * 1e9)
    return {"sec": int(total // 1_000_000_000), "nanosec": int(total % 1_000_000_000)}


def joint_trajectory(plan: Plan, dt: float, frame_id: str = "") -> dict[str, Any]:
    """The plan as a ROS 2 ``trajectory_msgs/msg/JointTrajectory``, as nested dicts.

    Parameters
    ----------
    plan
        The plan.
    dt
        Time between points [s] (the last point is at :math:`t_f`).
    frame_id
        ``header.frame_id``; the stamp is zero ("start now").

    Returns
    -------
    dict
        ``header`` (``stamp`` {sec, nanosec}, ``frame_id``), ``joint_names`` and
        ``points``, each with ``positions``, ``velocities``, ``accelerations``
        (from the dynamics under the torque applied from that point on),
        ``effort`` [N·m or N] and ``time_from_start`` {sec, nanosec}.
    """
    robot = plan.robot
    times, q, v, tau = plan.sample(dt)
    controls = tau[:, [robot.joint_names.index(name) for name in robot.actuated_joint_names]]
    n = robot.n_joints
    points = []
    for k, t in enumerate(times):
        xdot = robot.dynamics(np.concatenate((q[k], v[k])), controls[k])
        points.append(
            {
                "positions": _floats(q[k]),
                "velocities": _floats(v[k]),
                "accelerations": _floats(xdot[n:]),
                "effort": _floats(tau[k]),
                "time_from_start": _duration(float(t)),
            }
        )
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id},
        "joint_names": list(robot.joint_names),
        "points": points,
    }
