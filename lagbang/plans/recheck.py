"""Re-check a plan read from a file on the robot it names.

The schedule is re-simulated from the stored start on the robot (with the
stored gravity and torque limits); the terminal error, the joint-limit checks
(:func:`lagbang.plans.limits.check_limits` on :data:`~lagbang.plans.limits.DEFAULT_LIMIT_SAMPLES`
samples plus every switch) and, if the goal is reached, the Pontryagin
certificate (:func:`lagbang.certify`, or :func:`lagbang.certify_bounded` for a plan
that holds speed limits, with default tolerances) are
recomputed, and the robot is compared with the one the plan was made for
(:func:`robot_differences`).
The plan's verdict is the :class:`~lagbang.plans.check.PlanCheck` this yields;
the file's own verdict is kept only to be quoted.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from .._budget import time_budget
from ..bounded.bounds import StateBounds
from ..bounded.certificate import BoundedCertificate, certify_bounded
from ..bounded.flow import simulate_bounded
from ..bounded.sampling import sample_bounded
from ..certificate import Certificate, certify
from ..exceptions import InvalidInputError, OutOfTime
from ..robot import Robot
from ..robot.fingerprint import robot_fingerprint
from ..simulate import Arcs, sample_states, simulate
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, Vector
from .check import DEFAULT_GOAL_TOL, CheckStatus, PlanCheck
from .fields import PlanRecord
from .limits import (
    DEFAULT_LIMIT_SAMPLES,
    LimitViolation,
    check_limits,
    joint_speed_limits,
    joint_units,
    velocity_limit_bounds,
)

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class Recheck:
    """What re-checking a plan file recomputed: the fields of the loaded :class:`~lagbang.Plan`
    that the file may only claim."""

    certificate: Certificate | BoundedCertificate | None
    terminal_error: Vector
    limit_violations: list[LimitViolation]
    velocity_bounds: StateBounds | None
    check: PlanCheck


def robot_differences(record: PlanRecord, robot: Robot) -> list[str]:
    """How ``robot`` differs from the one the plan file ``record`` was made for.

    Compares the dynamics fingerprint (format 3 files), gravity, torque limits,
    joint units and joint position and velocity limits; one phrase per difference.
    """
    found: list[str] = []
    stored = record.robot.fingerprint
    if stored is not None and robot_fingerprint(robot) != stored:
        found.append(f"its dynamics (masses, inertias, lengths or axes: fingerprint {stored})")
    pairs = (
        ("gravity [m/s²]", robot.model.gravity.linear, record.robot.gravity),
        ("torque_lower", robot.lower, record.robot.torque_lower),
        ("torque_upper", robot.upper, record.robot.torque_upper),
    )
    for name, value, stored_value in pairs:
        if not np.array_equal(np.asarray(value, dtype=float), stored_value):
            found.append(f"{name} {list(map(float, value))} instead of {stored_value.tolist()}")
    units = joint_units(robot)
    for i, joint in enumerate(record.joints):
        now = (units[i], *map(float, (robot.position_lower[i], robot.position_upper[i])))
        now += (float(robot.velocity_limit[i]),)
        then = (joint.unit, joint.position_lower, joint.position_upper, joint.velocity_limit)
        if now != then:
            found.append(
                f"joint {joint.name!r} (unit, position and velocity limits) {now} "
                f"instead of {then}"
            )
    return found


def recheck_plan(
    robot: Robot,
    record: PlanRecord,
    *,
    goal_tol: float = DEFAULT_GOAL_TOL,
    max_time: float | None = None,
) -> Recheck:
    """What the plan of ``record`` claims, recomputed on ``robot``.

    Parameters
    ----------
    robot
        The robot the file names (joint names already matched to the file's).
    record
        The file's content.
    goal_tol
        Largest ``max |X(t_f) - X_d|`` (state units) of a schedule that reaches the goal.
    max_time
        Wall-time budget [s] of the re-simulations (an enclosing
        :func:`~lagbang._budget.time_budget` holds too); when it runs out the
        verdict is :attr:`CheckStatus.TIME_LIMIT`. Default: no budget.

    Returns
    -------
    Recheck
        The recomputed ``certificate``, ``terminal_error`` and ``limit_violations``,
        and the verdict, ``check``.

    Raises
    ------
    InvalidInputError
        If ``goal_tol`` is not a positive number or ``max_time`` not a duration.
    """
    number = isinstance(goal_tol, int | float) and not isinstance(goal_tol, bool)
    if not (number and math.isfinite(goal_tol) and goal_tol > 0.0):
        raise InvalidInputError(
            "goal_tol", f"must be a positive number (state units), got {goal_tol!r}"
        )
    differences = robot_differences(record, robot)
    bounds = velocity_limit_bounds(robot, record.velocity_limits)
    try:
        with time_budget(max_time):
            error, certificate, violations, failure = _resimulate(robot, record, bounds, goal_tol)
    except OutOfTime as exc:
        error, certificate, violations = np.full(record.start.size, np.inf), None, []
        goal_error, status = math.inf, CheckStatus.TIME_LIMIT
        message = (
            f"the re-check ran out of its wall-time budget before it was done ({exc}), so "
            "the plan is not verified; give it more time (max_time=..., lagbang play "
            "--max-time)"
        )
    else:
        goal_error = float(np.max(np.abs(error)))
        status, message = _verdict(robot, record, certificate, goal_error, goal_tol, differences)
        message += failure
    check = PlanCheck(
        status=status,
        message=message,
        goal_error=goal_error,
        goal_tol=goal_tol,
        claimed_status=record.status,
        claimed_terminal_error=record.terminal_error,
        robot_differences=tuple(differences),
        fingerprint_checked=record.robot.fingerprint is not None,
    )
    logger.info("re-checked plan for %s: %s (goal error %.3g)", robot.name, status, goal_error)
    return Recheck(certificate, error, violations, bounds, check)


def _resimulate(
    robot: Robot, record: PlanRecord, bounds: StateBounds | None, goal_tol: float
) -> tuple[Vector, Certificate | BoundedCertificate | None, list[LimitViolation], str]:
    """Terminal error, certificate (None unless the goal is reached within ``goal_tol``),
    limit violations of ``record``'s schedule on ``robot``, and why it failed ("" if not).

    A plan made with speed limits ``bounds`` is re-simulated on its held arcs
    (:mod:`lagbang.bounded`) and its speeds checked against those limits.
    """
    schedule, start, goal = record.schedule, record.start, record.goal
    times = np.union1d(
        np.linspace(0.0, schedule.final_time, DEFAULT_LIMIT_SAMPLES),
        np.concatenate([[0.0], *schedule.switch_times]),
    )
    certificate: Certificate | BoundedCertificate | None = None
    torques = None
    try:
        if bounds is None:
            error = simulate(robot, start, schedule).terminal_state - goal
            states = sample_states(robot, start, schedule, times)
        else:
            arcs = Arcs.of(schedule)
            flow = simulate_bounded(robot, bounds, start, arcs, False, DEFAULT_RTOL, DEFAULT_ATOL)
            error = flow.terminal_state - goal
            states, torques = sample_bounded(robot, bounds, start, schedule, times)
        reached = np.max(np.abs(error)) <= goal_tol  # else it would fail on the target anyway
        if reached and schedule.final_time > 0.0:  # t_f = 0: nothing to certify
            certificate = (
                certify(robot, start, schedule, target=goal, target_tol=goal_tol)
                if bounds is None
                else certify_bounded(
                    robot, bounds, start, schedule, target=goal, target_tol=goal_tol
                )
            )
    except FloatingPointError as exc:  # the trajectory diverges
        return np.full(start.size, np.inf), None, [], f"; re-simulating it failed: {exc}"
    speeds = None if bounds is None else joint_speed_limits(robot, bounds)
    violations = check_limits(robot, times, states, velocity_limit=speeds, torques=torques)
    return error, certificate, violations, ""


def _verdict(
    robot: Robot,
    record: PlanRecord,
    certificate: Certificate | BoundedCertificate | None,
    goal_error: float,
    goal_tol: float,
    differences: list[str],
) -> tuple[CheckStatus, str]:
    """The status and one-line message of re-checking ``record`` on ``robot``."""
    changed = f"robot {robot.name!r} differs from the one the plan was made for: " + "; ".join(
        differences
    )
    unchecked = (
        ""
        if record.robot.fingerprint is not None
        else f" (a {record.format} file has no robot fingerprint: the re-simulation decided)"
    )
    at_target = record.schedule.final_time == 0.0 and goal_error <= goal_tol
    if certificate is None and not at_target:  # the goal is missed
        cause = (
            changed
            if differences
            else "its schedule, start, goal, gravity or torque limits were changed after "
            "planning, or the URDF was"
        )
        return CheckStatus.GOAL_MISSED, (
            f"re-simulated on robot {robot.name!r}, the schedule ends {goal_error:.3g} from "
            f"the goal (max |X(t_f) - X_d|, tolerance {goal_tol:g}) where the file claims "
            f"{record.status!r} with {float(np.max(np.abs(record.terminal_error))):.3g}: "
            f"{cause}; plan the motion again (lagbang plan){unchecked}"
        )
    if differences:
        return CheckStatus.ROBOT_CHANGED, (
            f"the schedule reaches the goal (re-simulated error {goal_error:.3g}) but {changed}; "
            "plan the motion again for this robot (lagbang plan)"
        )
    if certificate is None:  # at_target
        return CheckStatus.AT_TARGET, (
            f"the start is the goal (re-simulated error {goal_error:.3g}): a plan of 0 s, "
            f"nothing to certify{unchecked}"
        )
    if not certificate.ok:
        return CheckStatus.NOT_CERTIFIED, (
            f"reaches the goal (re-simulated error {goal_error:.3g}) in t_f = "
            f"{record.schedule.final_time:.9g} s, but the re-checked certificate fails: "
            f"{certificate.message}{unchecked}"
        )
    return CheckStatus.CERTIFIED, (
        f"certified minimum time t_f = {record.schedule.final_time:.9g} s, re-checked: the "
        f"schedule reaches the goal (re-simulated error {goal_error:.3g}) and the certificate "
        f"holds{unchecked}"
    )
