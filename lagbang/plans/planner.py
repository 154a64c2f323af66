r"""Point-to-point motion plans: a time-optimal bang-bang schedule checked against joint limits.

:func:`plan` turns a robot and two joint configurations (optionally with
velocities) into the states :math:`X_0 = [q_0; \dot q_0]` and
:math:`X_d = [q_d; \dot q_d]` of eq. (4.2), solves the minimum-time problem
with :func:`lagbang.minimum_time`, and wraps the result in a :class:`Plan`
that answers questions in joint terms: switch times and initial torques per
joint, the state and torque at any time, and every joint position and velocity
limit of the URDF checked along the whole trajectory.

Limit violations are not exceptions: :attr:`Plan.status` becomes
``"limit_violation"`` and a :class:`UserWarning` names the joint, the time, the
value and the bound. ``strict_limits=True`` raises
:class:`~lagbang.exceptions.LimitViolationError` instead.
"""

from __future__ import annotations

import logging
import time
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._budget import DEFAULT_MAX_TIME, time_budget
from .._validation import as_vector, check_keywords, count, optional_duration, positive_number
from ..bounded.bounds import StateBounds
from ..bounded.sampling import sample_bounded
from ..exceptions import InvalidInputError, LimitViolationError, OutOfTime
from ..robot import Robot
from ..schedule import Schedule
from ..search.effort import PLAN_EFFORT, effort_named
from ..simulate import sample_states
from ..status import Status
from .limits import (
    DEFAULT_LIMIT_SAMPLES,
    DEFAULT_LIMIT_TOL,
    LimitViolation,
    check_limits,
    joint_speed_limits,
    joint_units,
    velocity_limit_bounds,
)
from .motion import Plan, limit_message
from .solver import SolverReport

logger = logging.getLogger(__name__)

Vector = NDArray[np.float64]


def _joint_state(
    robot: Robot, position: ArrayLike, velocity: ArrayLike | None, name: str
) -> Vector:
    """``[q, v]`` for one end of the motion, each checked against the URDF limits."""
    n = robot.n_joints
    q = as_vector(position, name, n)
    v = np.zeros(n) if velocity is None else as_vector(velocity, f"{name}_velocity", n)
    units = joint_units(robot)
    for i, joint in enumerate(robot.joint_names):
        lo, hi = float(robot.position_lower[i]), float(robot.position_upper[i])
        value, speed = float(q[i]), float(abs(v[i]))
        if not lo <= value <= hi:
            side, bound = ("below", lo) if value < lo else ("above", hi)
            raise InvalidInputError(
                name,
                f"joint {joint!r} = {value!r} {units[i]} is {abs(value - bound):.3g} "
                f"{units[i]} {side} its URDF position limits [{lo!r}, {hi!r}] {units[i]}; "
                f"choose a {name} inside them",
            )
        limit = float(robot.velocity_limit[i])
        if speed > limit:
            raise InvalidInputError(
                f"{name}_velocity",
                f"joint {joint!r} speed {speed!r} {units[i]}/s exceeds its URDF "
                f"velocity limit {limit!r} {units[i]}/s by {speed - limit:.3g} "
                f"{units[i]}/s; choose a slower {name}_velocity",
            )
    return np.concatenate((q, v))


def joint_space_guess(robot: Robot, x0: Vector, target: Vector, switches: int = 2) -> Schedule:
    r"""A starting schedule from each joint seen as a double integrator.

    Joint ``j`` alone, with acceleration :math:`a_j = \min(|lower_j|, upper_j)/M_{jj}(q_0)`,
    moves :math:`\Delta q_j` rest to rest in :math:`2\sqrt{|\Delta q_j|/a_j}`;
    the guess takes 1.2 times the slowest joint, starts every actuated joint
    towards its goal and gives it two switches (at half and at 99 % of
    :math:`t_f`; one, at half, with ``switches=1``) for
    :func:`lagbang.minimum_time` to move, merge or drop.
    It is a starting point: ``minimum_time`` falls back to its own starts
    when this one does not reach the goal.
    """
    import pinocchio as pin

    n = robot.n_joints
    model = robot.model
    mass = pin.crba(model, model.createData(), robot.configuration(x0[:n]))
    joints = [robot.joint_names.index(name) for name in robot.actuated_joint_names]
    step = (target[:n] - x0[:n])[joints]
    reach = np.minimum(-robot.lower, robot.upper) / np.diag(mass)[joints]
    final_time = max(1.2 * float(np.max(2.0 * np.sqrt(np.abs(step) / reach))), 1e-2)
    signs = np.where(step >= 0.0, 1, -1)
    times = [0.5 * final_time, 0.99 * final_time][:switches]
    return Schedule(signs, [times] * len(joints), final_time)


def plan(
    robot: Robot,
    start: ArrayLike,
    goal: ArrayLike,
    start_velocity: ArrayLike | None = None,
    goal_velocity: ArrayLike | None = None,
    *,
    velocity_limits: ArrayLike | str | None = None,
    strict_limits: bool = False,
    limit_samples: int = DEFAULT_LIMIT_SAMPLES,
    limit_tol: float = DEFAULT_LIMIT_TOL,
    **solver_options: Any,
) -> Plan:
    """Plan the time-optimal bang-bang motion of ``robot`` from ``start`` to ``goal``.

    Parameters
    ----------
    robot
        The robot; its torque bounds are the bang-bang levels.
    start, goal : array_like, shape (nv,)
        Joint positions [rad or m] in :attr:`Robot.joint_names` order, inside the
        URDF position limits.
    start_velocity, goal_velocity : array_like, shape (nv,), optional
        Joint velocities [rad/s or m/s]; default rest.
    velocity_limits : "urdf", array_like of shape (nv,), or None
        Joint speed limits [rad/s or m/s] the motion holds (arcs riding them,
        :func:`lagbang.minimum_time_bounded`): ``"urdf"`` takes the URDF's
        ``<limit velocity>`` (every actuated joint must have one), an array
        overrides them (``inf``: unbounded joint); None (default) plans with
        the torque limits only, and the velocity limits are only checked.
    strict_limits
        Raise :class:`~lagbang.exceptions.LimitViolationError` instead of warning
        when the trajectory leaves a joint position or velocity limit.
    limit_samples
        Number of evenly spaced samples (plus every switch instant) at which the
        limits are checked.
    limit_tol
        Excess over a limit [rad, m, rad/s or m/s] tolerated as round-off.
    **solver_options
        Passed to :func:`lagbang.minimum_time` (``guess``, tolerances, ...), with
        ``effort`` :data:`~lagbang.search.effort.PLAN_EFFORT` (``"global"``) by
        default; its
        ``max_time`` [s] (default :data:`DEFAULT_MAX_TIME`, 60 s; None: no budget)
        covers the limit check after the solve too (which gets at least
        :data:`LIMIT_CHECK_SHARE` of it, so the call returns within that share past
        the budget); a plan whose limits could not be checked in time has status
        ``"time_limit"``.

    Returns
    -------
    Plan
        Check :attr:`Plan.success`: a failed solve or a violated limit is a result.

    Raises
    ------
    InvalidInputError
        Wrong shapes, NaN, or a start/goal outside the joint limits (the message
        names the joint).
    LimitViolationError
        With ``strict_limits=True``, if the trajectory violates a limit.
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError("robot", f"must be a lagbang.Robot, got {type(robot).__name__}")
    samples = count(limit_samples, "limit_samples", 2)
    tolerance = positive_number(limit_tol, "limit_tol", zero=True)
    x0 = _joint_state(robot, start, start_velocity, "start")
    target = _joint_state(robot, goal, goal_velocity, "goal")
    bounds = velocity_limit_bounds(robot, velocity_limits)
    from ..search.minimum_time import minimum_time  # imports the optimiser only when planning

    result: Any
    max_time = optional_duration(solver_options.get("max_time", DEFAULT_MAX_TIME), "max_time")
    started = time.monotonic()
    if bounds is None:
        check_keywords(solver_options, minimum_time, "solver_options", extra=("guess",))
        options = {"effort": PLAN_EFFORT, **solver_options}
        if not effort_named(options["effort"]).coarse_factors:  # no global phase: this guess
            switches = solver_options.get("max_switches")
            switches = 2 if switches is None else min(2, count(switches, "max_switches"))
            options.setdefault("guess", joint_space_guess(robot, x0, target, switches))
        result = minimum_time(robot, x0, target, **options)  # which checks max_time
    else:
        from ..bounded.search import minimum_time_bounded

        if "effort" in solver_options:
            raise InvalidInputError(
                "effort",
                "sets the torque-only search; a velocity-limited plan has one search of its "
                "own (minimum_time_bounded): drop effort, or plan with velocity_limits=None",
            )
        check_keywords(solver_options, minimum_time_bounded, "solver_options", extra=("guess",))
        bounds.check_state(x0, "start_velocity")
        bounds.check_state(target, "goal_velocity")
        result = minimum_time_bounded(robot, x0, target, bounds, **solver_options)
    schedule: Schedule = result.schedule
    left = (
        None
        if max_time is None  # the limit check gets at least its share of the budget
        else max(max_time - (time.monotonic() - started), LIMIT_CHECK_SHARE * max_time)
    )
    violations, checked = _attempt_limits(robot, bounds, x0, result, (samples, tolerance), left)
    made = Plan(
        robot=robot,
        start=x0,
        goal=target,
        schedule=schedule,
        certificate=result.certificate,
        terminal_error=np.asarray(result.terminal_error, dtype=float),
        solver=SolverReport.of(result),
        limit_violations=violations,
        velocity_bounds=bounds,
        limits_checked=checked,
        extremals=list(result.extremals),
        starts=int(result.starts),
    )
    logger.info("planned %s: t_f = %.6g s, status %s", robot.name, made.final_time, made.status)
    if violations:
        text = limit_message(made)
        if strict_limits:
            raise LimitViolationError(text, violations)
        warnings.warn(text, UserWarning, stacklevel=2)
    return made


#: Share of ``max_time`` the limit check after the solve may take even if the solve
#: spent the whole budget.
LIMIT_CHECK_SHARE = 0.05


def _attempt_limits(
    robot: Robot,
    bounds: StateBounds | None,
    x0: Vector,
    result: Any,
    check: tuple[int, float],
    left: float | None,
) -> tuple[list[LimitViolation], bool]:
    """The limit violations of ``result``'s schedule, reaching the goal or not, at
    ``check = (samples, tol)``'s samples and every switch, within ``left`` [s] of the
    caller's ``max_time`` [s]; and whether they were checked at all (not when nothing
    was simulated or the budget ran out).
    """
    if not np.all(np.isfinite(result.terminal_error)):
        return [], False  # no start was simulated: there is no trajectory
    schedule: Schedule = result.schedule
    reached = result.certificate is not None or result.status == Status.AT_TARGET
    samples, tol = check
    times = np.union1d(
        np.linspace(0.0, schedule.final_time, samples),
        np.concatenate([[0.0], *schedule.switch_times]),
    )
    try:
        torques = None
        with time_budget(left):
            if bounds is not None and schedule.holds:
                states, torques = sample_bounded(robot, bounds, x0, schedule, times)
            else:
                states = sample_states(robot, x0, schedule, times)
    except OutOfTime:
        return [], False
    except FloatingPointError:  # an attempt that diverges at the final tolerances
        if reached:
            raise
        return [], False
    velocity_limit = None if bounds is None else joint_speed_limits(robot, bounds)
    return check_limits(robot, times, states, tol, velocity_limit, torques), True
