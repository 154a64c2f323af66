"""Plan files: lossless JSON, sampled CSV, and ROS ``trajectory_msgs/JointTrajectory`` dicts.

JSON format ``lagbang.plan/2`` (one object; floats are written with ``repr``,
so they read back bit for bit)::

    format          "lagbang.plan/2" (``lagbang.plan/1`` files, without the
                    kinds and velocity_limits fields, are still read)
    robot           name, source ("urdf" or "example-robot-data"), urdf (path),
                    gravity [m/s²] (3,), actuated (joint names, control order),
                    torque_lower, torque_upper [N·m or N] (m,)
    joints          per joint: name, unit ("rad"/"m"), position_lower,
                    position_upper, velocity_limit (null where unbounded)
    start, goal     {"q": (nv,), "v": (nv,)}
    final_time      t_f [s]
    controls        per actuated joint: joint, lower, upper, initial (+1/-1),
                    switch_times [s], kinds (one per arc: "+", "-", "V+", "V-",
                    "C"; ``lagbang.schedule.KIND_NAMES``)
    velocity_limits the joint speed limits the plan holds, (nv,) with null where
                    unbounded, or null for a torque-only plan
    terminal_error  X(t_f) - X_d, (2 nv,)
    certificate     ok, worst_violation, message (null: no schedule reached the goal)
    solver          status, message, success, iterations, wall_time [s]
    limit_violations  per stretch: joint, kind, time, value, bound, start, end
    status, success, message   the plan's verdict (informative; recomputed on read)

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
from typing import Any

import numpy as np

from ._files import atomic_write
from .exceptions import InvalidInputError
from .planning import (
    CertificateSummary,
    LimitViolation,
    Plan,
    joint_speed_limits,
    joint_units,
    velocity_limit_bounds,
)
from .robot import EXAMPLE_ROBOTS, Robot
from .schedule import KIND_NAMES, Schedule

logger = logging.getLogger(__name__)

#: Version string in the ``format`` field of plan files.
FORMAT = "lagbang.plan/2"
#: Earlier formats that are still read.
READABLE_FORMATS = (FORMAT, "lagbang.plan/1")


def _bound(value: float) -> float | None:
    return None if np.isinf(value) else float(value)


def _floats(values: Any) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float)]


def _robot_source(robot: Robot) -> str:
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
            "source": _robot_source(robot),
            "urdf": None if robot.urdf_path is None else str(robot.urdf_path),
            "gravity": _floats(robot.model.gravity.linear),
            "actuated": list(robot.actuated_joint_names),
            "torque_lower": _floats(robot.lower),
            "torque_upper": _floats(robot.upper),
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
        "solver": {
            "status": plan.solver_status,
            "message": plan.solver_message,
            "success": plan.solver_success,
            "iterations": plan.iterations,
            "wall_time": plan.wall_time,
        },
        "limit_violations": [dataclasses.asdict(item) for item in plan.limit_violations],
        "status": plan.status,
        "success": plan.success,
        "message": plan.message,
    }


def _rebuild_robot(data: dict[str, Any]) -> Robot:
    limits = np.array([data["torque_lower"], data["torque_upper"]], dtype=float)
    options = {
        "gravity": np.array(data["gravity"], dtype=float),
        "actuated": data["actuated"],
        "torque_limits": limits,
    }
    if data["source"] == "example-robot-data":
        return Robot.from_example_robot_data(data["name"], **options)
    if data["urdf"] is None:
        raise InvalidInputError(
            "robot", "the plan file names no URDF; pass robot= to rebuild it yourself"
        )
    return Robot.from_urdf(data["urdf"], **options)


def plan_from_dict(data: dict[str, Any], robot: Robot | None = None) -> Plan:
    """Inverse of :func:`plan_to_dict`.

    Parameters
    ----------
    data
        A dict of format :data:`FORMAT`.
    robot
        Use this robot instead of rebuilding it from ``data["robot"]``; its joint
        names must match the file's.

    Raises
    ------
    InvalidInputError
        Wrong format, missing fields, or a robot whose joints differ from the file's.
    RobotModelError
        If the robot cannot be rebuilt (e.g. the URDF has moved: pass ``robot=``).
    """
    if not isinstance(data, dict) or data.get("format") not in READABLE_FORMATS:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise InvalidInputError(
            "plan file", f"expected format {FORMAT!r}, got {found!r}; write it with Plan.to_json"
        )
    try:
        return _plan_from_fields(data, robot)
    except KeyError as exc:
        raise InvalidInputError(
            "plan file", f"missing field {exc.args[0]!r}; write it with Plan.to_json"
        ) from exc


def _plan_from_fields(data: dict[str, Any], robot: Robot | None) -> Plan:
    if robot is None:
        robot = _rebuild_robot(data["robot"])
    names = [joint["name"] for joint in data["joints"]]
    controls = data["controls"]
    if names != robot.joint_names or [c["joint"] for c in controls] != list(
        robot.actuated_joint_names
    ):
        raise InvalidInputError(
            "robot",
            f"the plan is for joints {names} (actuated {[c['joint'] for c in controls]}), "
            f"the robot has {robot.joint_names} (actuated {robot.actuated_joint_names}); "
            "pass the robot the plan was made for",
        )
    codes = {name: code for code, name in KIND_NAMES.items()}
    kinds = None
    if any("kinds" in c for c in controls):
        try:
            kinds = [[codes[k] for k in c["kinds"]] for c in controls]
        except (KeyError, TypeError) as exc:
            raise InvalidInputError(
                "controls", f"arc kinds must be among {sorted(codes)}; write it with Plan.to_json"
            ) from exc
    schedule = Schedule(
        [c["initial"] for c in controls],
        [c["switch_times"] for c in controls],
        data["final_time"],
        kinds,
    )
    limits = data.get("velocity_limits")
    bounds = None
    if limits is not None:
        speeds = np.array([np.inf if v is None else v for v in limits], dtype=float)
        bounds = velocity_limit_bounds(robot, speeds)
    summary = data["certificate"]
    solver = data["solver"]
    return Plan(
        robot=robot,
        start=np.array(data["start"]["q"] + data["start"]["v"], dtype=float),
        goal=np.array(data["goal"]["q"] + data["goal"]["v"], dtype=float),
        schedule=schedule,
        certificate=None if summary is None else CertificateSummary(**summary),
        terminal_error=np.array(data["terminal_error"], dtype=float),
        solver_status=solver["status"],
        solver_message=solver["message"],
        solver_success=solver["success"],
        iterations=solver["iterations"],
        wall_time=solver["wall_time"],
        limit_violations=[LimitViolation(**item) for item in data["limit_violations"]],
        velocity_bounds=bounds,
    )


def write_json(plan: Plan, path: str | os.PathLike[str]) -> None:
    """Write ``plan`` to ``path`` as JSON of format :data:`FORMAT`, atomically."""
    data = plan_to_dict(plan)
    with atomic_write(path) as stream:
        json.dump(data, stream, indent=2)
        stream.write("\n")
    logger.info("wrote plan %s", path)


def read_json(path: str | os.PathLike[str], robot: Robot | None = None) -> Plan:
    """Read a plan written by :func:`write_json` (see :func:`plan_from_dict` for ``robot``).

    Raises
    ------
    InvalidInputError
        If the file is not JSON or not a plan file.
    OSError
        If the file cannot be read.
    """
    text = Path(path).read_text(encoding="utf-8")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidInputError(
            "plan file", f"{path} is not valid JSON ({exc}); write it with Plan.to_json"
        ) from exc
    return plan_from_dict(data, robot)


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
