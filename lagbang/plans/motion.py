"""A planned motion, :class:`Plan`: the schedule in joint terms, its trajectory, its
checks, and its files (JSON, CSV, ROS)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..bounded.bounds import StateBounds
from ..bounded.sampling import sample_bounded
from ..exceptions import InvalidInputError
from ..robot import Robot
from ..schedule import KIND_NAMES, Schedule
from ..search.effort import Extremal
from ..simulate import sample_states
from ..status import Status
from .check import DEFAULT_GOAL_TOL, CheckStatus, PlanCheck
from .fields import read_record
from .files import (
    joint_trajectory,
    read_plan_data,
    rebuild_robot,
    write_csv,
    write_json,
)
from .limits import LimitViolation, joint_units
from .recheck import recheck_plan
from .sampling import checked_times, sample_times
from .solver import SolverReport

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Plan:
    """A time-optimal point-to-point motion of a robot, with its checks.

    Build it with :func:`plan`; :meth:`from_json` reads one back.

    Attributes
    ----------
    robot : Robot
    start, goal : ndarray, shape (2 nv,)
        Initial and desired final states ``[q, v]`` [rad or m, rad/s or m/s].
    schedule : Schedule
        The bang-bang schedule, controls in :attr:`Robot.actuated_joint_names` order.
    certificate : Certificate or None
        The Pontryagin certificate of the solution (``ok``, ``worst_violation``,
        ``message``, ...): a :class:`lagbang.certificate.Certificate`, re-checked
        when read from JSON; None if no schedule reached the goal (read from JSON:
        if the re-simulated schedule misses it).
    terminal_error : ndarray, shape (2 nv,)
        :math:`X(t_f) - X_d` (re-simulated when read from JSON).
    solver : SolverReport
        What the search reported (status, message, success, iterations, wall time):
        the plan's own status adds the limit checks to it.
    limit_violations : list of LimitViolation
        Every stretch on which a joint leaves its URDF position or velocity limits
        (velocity: the limits the plan was made with, when it was), of the nearest
        attempt when the goal was not reached.
    velocity_bounds : StateBounds or None
        The joint velocity limits the plan holds (:func:`plan`'s ``velocity_limits``),
        or None for a torque-only plan.
    check : PlanCheck or None
        For a plan read from a file: what re-checking it found (its verdict is the
        plan's; ``solver`` keeps what the solver reported when it was made).
        None for a plan made by :func:`plan`.
    limits_checked : bool
        False when there was no trajectory to check (no start was simulated, it
        could not be sampled, or the time budget ran out on an attempt that misses
        the goal): then ``limit_violations`` is empty and proves nothing.
    extremals : list of Extremal
        The optimality report: every distinct certified extremal the search found,
        fastest first (:class:`lagbang.search.effort.Extremal`; empty for a plan read from
        a file); ``schedule`` is the first of them when the search was thorough.
    starts : int
        Starts the search took through its rounds (0 for a plan read from a file).
    """

    robot: Robot
    start: Vector
    goal: Vector
    schedule: Schedule
    certificate: Any
    terminal_error: Vector
    solver: SolverReport
    limit_violations: list[LimitViolation]
    velocity_bounds: StateBounds | None = None
    check: PlanCheck | None = None
    limits_checked: bool = True
    extremals: list[Extremal] = field(default_factory=list)
    starts: int = 0

    # -- summary -------------------------------------------------------------
    @property
    def final_time(self) -> float:
        """Duration of the motion :math:`t_f` [s]."""
        return self.schedule.final_time

    @property
    def success(self) -> bool:
        """True when the goal is reached and no joint limit is violated (read from a
        file: when re-checking certifies it, :attr:`check`)."""
        reached = self.solver.success if self.check is None else self.check.success
        return reached and self.limits_checked and not self.limit_violations

    @property
    def status(self) -> str:
        """``"limit_violation"`` if the goal is reached but a limit is violated,
        ``"time_limit"`` if it is reached but the budget ran out before the limits were
        checked, else the solver's status (an attempt that misses the goal keeps
        ``"unreachable"``).

        Read from a file, the re-check's :class:`~lagbang.plans.check.CheckStatus`
        stands for the solver's, and ``"goal_missed"`` comes before ``"limit_violation"``.
        """
        verdict = self.solver.status if self.check is None else str(self.check.status)
        missed = verdict in (CheckStatus.GOAL_MISSED, Status.UNREACHABLE)
        if missed:
            return verdict
        if self.limit_violations:
            return Status.LIMIT_VIOLATION
        return verdict if self.limits_checked or self.check is not None else Status.TIME_LIMIT

    @property
    def message(self) -> str:
        """The solver's (or re-check's) message, then each limit violation and what to change."""
        said = self.solver.message if self.check is None else self.check.message
        if self.status == Status.TIME_LIMIT and not self.limits_checked and self.solver.success:
            return (
                f"{said}; the joint limits were not checked: the time budget ran out after "
                "the solve (raise max_time)"
            )
        if not self.limit_violations:
            return said
        return f"{said}; {limit_message(self)}"

    @property
    def switch_times(self) -> dict[str, Vector]:
        """Switch times [s] of each actuated joint, sorted ascending."""
        names = self.robot.actuated_joint_names
        return {name: t.copy() for name, t in zip(names, self.schedule.switch_times)}

    @property
    def initial_torque(self) -> dict[str, float]:
        """Torque [N·m, or N for prismatic joints] of each actuated joint at t = 0."""
        values = self._controls(np.zeros(1))[0]
        return {name: float(u) for name, u in zip(self.robot.actuated_joint_names, values)}

    @property
    def arcs(self) -> dict[str, list[tuple[str, float, float]]]:
        """Each actuated joint's arcs ``(kind, start, end)`` [s], in time order.

        Kinds: ``"+"``/``"-"`` at the upper/lower torque limit, ``"V+"``/``"V-"``
        riding the upper/lower velocity limit, ``"C"`` coasting (constant velocity).
        """
        out = {}
        tf = self.final_time
        for j, name in enumerate(self.robot.actuated_joint_names):
            ends = np.concatenate([[0.0], self.schedule.switch_times[j], [tf]])
            kinds = self.schedule.arc_kinds(j)
            out[name] = [
                (KIND_NAMES[int(k)], float(a), float(b))
                for k, a, b in zip(kinds, ends[:-1], ends[1:])
            ]
        return out

    def _controls(self, times: Vector) -> Matrix:
        """Actuated torques (N, m) at ``times``: the limits, and the holding torques."""
        if self.schedule.holds and self.velocity_bounds is not None:
            return sample_bounded(
                self.robot, self.velocity_bounds, self.start, self.schedule, times
            )[1]
        return np.atleast_2d(self.schedule.controls(times, self.robot.lower, self.robot.upper))

    # -- trajectory ----------------------------------------------------------
    def torque(self, t: ArrayLike) -> Vector:
        """Joint torques at times ``t`` [s] in ``[0, t_f]``, right-continuous at switches.

        Returns
        -------
        ndarray, shape (len(t), nv) (or (nv,) for scalar ``t``)
            [N·m or N], in joint order; zero on unactuated joints.
        """
        times = checked_times(t, self.final_time)
        controls = self._controls(np.atleast_1d(times))
        names = self.robot.joint_names
        columns = [names.index(name) for name in self.robot.actuated_joint_names]
        out = np.zeros((controls.shape[0], self.robot.n_joints))
        out[:, columns] = controls
        return out[0] if times.ndim == 0 else out

    def state(self, t: ArrayLike) -> Vector:
        """States ``[q, v]`` at times ``t`` [s] in ``[0, t_f]``.

        Returns
        -------
        ndarray, shape (len(t), 2 nv) (or (2 nv,) for scalar ``t``)
        """
        times = checked_times(t, self.final_time)
        if self.schedule.holds and self.velocity_bounds is not None:
            states = sample_bounded(
                self.robot, self.velocity_bounds, self.start, self.schedule, np.atleast_1d(times)
            )[0]
        else:
            states = sample_states(self.robot, self.start, self.schedule, np.atleast_1d(times))
        return states[0] if times.ndim == 0 else states

    def sample(self, dt: float) -> tuple[Vector, Matrix, Matrix, Matrix]:
        """The trajectory every ``dt`` [s] from 0, plus :math:`t_f` itself (at most
        :data:`MAX_SAMPLES` samples, else :class:`InvalidInputError`).

        Returns
        -------
        times : ndarray, shape (N,)
            ``0, dt, 2 dt, ...`` below :math:`t_f`, then :math:`t_f` [s].
        q, v : ndarray, shape (N, nv)
            Positions [rad or m] and velocities [rad/s or m/s].
        torques : ndarray, shape (N, nv)
            As :meth:`torque`.
        """
        times = sample_times(self.final_time, dt)
        states = self.state(times)
        n = self.robot.n_joints
        return times, states[:, :n], states[:, n:], self.torque(times)

    # -- files ---------------------------------------------------------------
    def to_json(self, path: str | os.PathLike[str]) -> None:
        """Write the plan as JSON (format :data:`lagbang.plans.files.FORMAT`), atomically."""
        write_json(self, path)

    @classmethod
    def from_json(
        cls,
        path: str | os.PathLike[str],
        robot: Robot | None = None,
        *,
        goal_tol: float = DEFAULT_GOAL_TOL,
        max_time: float | None = None,
    ) -> Plan:
        """Read a plan written by :meth:`to_json`, and re-check it.

        The robot is rebuilt from the URDF (or example-robot-data name), gravity,
        actuated joints and torque limits stored in the file, unless ``robot`` is
        given. The schedule is re-simulated on it and the terminal error, limit
        checks and certificate recomputed (:func:`lagbang.plans.recheck.recheck_plan`):
        :attr:`check`, :attr:`status` and :attr:`success` say what that found, not
        what the file claims. ``goal_tol`` bounds ``max |X(t_f) - X_d|`` (state units);
        ``max_time`` [s] bounds the re-check (spent: status ``"time_limit"``; default
        no budget).
        """
        return plan_from_dict(read_plan_data(path), robot, goal_tol=goal_tol, max_time=max_time)

    def to_csv(self, path: str | os.PathLike[str], dt: float) -> None:
        """Write ``t, q_*, v_*, tau_*`` every ``dt`` [s] (:meth:`sample`) as CSV, atomically."""
        write_csv(self, path, dt)

    def to_joint_trajectory(self, dt: float, frame_id: str = "") -> dict[str, Any]:
        """A ``trajectory_msgs/JointTrajectory`` as a dict, one point every ``dt`` [s]."""
        return joint_trajectory(self, dt, frame_id)


#: Violations spelled out in a message; the rest are counted.
MAX_LISTED = 3


def limit_message(plan: Plan) -> str:
    """Every limit violation of ``plan`` on one line, with what to change (``torque_limits``
    and ``Plan.limit_violations`` name the API's arguments: the CLI translates them)."""
    units = dict(zip(plan.robot.joint_names, joint_units(plan.robot)))
    shown = plan.limit_violations[:MAX_LISTED]
    listing = "; ".join(item.describe(units[item.joint]) for item in shown)
    hidden = len(plan.limit_violations) - len(shown)
    if hidden:
        listing += f"; and {hidden} more (Plan.limit_violations lists them all)"
    what = "the trajectory" if plan.solver.status != Status.UNREACHABLE else "the nearest attempt"
    count = len(plan.limit_violations)
    return f"{what} violates {count} joint limit(s): {listing}. {_advice(plan)}"


def _advice(plan: Plan) -> str:
    """What to change against ``plan``'s kinds of violation: a position limit is the
    start's and goal's business; a speed or torque limit that a velocity-limited plan
    crosses is the search's (it found nothing within them in its budget)."""
    kinds = {item.kind for item in plan.limit_violations}
    advice = []
    if kinds & {"position_lower", "position_upper"}:
        advice.append("move the start/goal away from the position limits")
    if kinds & {"velocity", "torque"}:
        if plan.velocity_bounds is None:
            advice.append(
                "plan with velocity_limits (the URDF's when not given), lower the torque "
                "limits (torque_limits=...), or raise the URDF limits"
            )
        else:
            advice.append(
                "the search found no schedule within the speed and torque limits in its "
                "budget: raise max_time, or plan a shorter motion (docs/limitations.md)"
            )
    text = "; ".join(advice)
    return text[:1].upper() + text[1:]


def plan_from_dict(
    data: Any,
    robot: Robot | None = None,
    *,
    goal_tol: float = DEFAULT_GOAL_TOL,
    max_time: float | None = None,
) -> Plan:
    """Inverse of :func:`~lagbang.plans.files.plan_to_dict`, with the plan re-checked
    (:func:`~lagbang.plans.recheck.recheck_plan`).

    Parameters
    ----------
    data
        A dict of one of the formats :data:`~lagbang.plans.fields.FORMATS` (parsed JSON).
    robot
        Use this robot instead of rebuilding it from ``data["robot"]``; its joint
        names must match the file's.
    goal_tol
        Largest ``max |X(t_f) - X_d|`` (state units) of a schedule that reaches the goal.
    max_time
        Wall-time budget [s] of the re-check; spent, the verdict is ``"time_limit"``.
        Default: no budget.

    Returns
    -------
    Plan
        Its verdict (:attr:`Plan.status`, :attr:`Plan.check`) is the re-check's.

    Raises
    ------
    PlanFileError
        Unknown format, or a missing, mistyped, non-finite or wrong-length field
        (named in the message); an :class:`InvalidInputError`.
    InvalidInputError
        A robot whose joints differ from the file's.
    RobotModelError
        If the robot cannot be rebuilt (e.g. the URDF has moved: pass ``robot=``).
    """
    if robot is not None and not isinstance(robot, Robot):
        raise InvalidInputError(
            "robot", f"must be a lagbang.Robot or None, got {type(robot).__name__}"
        )
    record = read_record(data)
    if robot is None:
        robot = rebuild_robot(record.robot)
    names = [joint.name for joint in record.joints]
    if names != robot.joint_names or record.robot.actuated != robot.actuated_joint_names:
        raise InvalidInputError(
            "robot",
            f"the plan is for joints {names} (actuated {record.robot.actuated}), "
            f"the robot has {robot.joint_names} (actuated {robot.actuated_joint_names}); "
            "pass the robot the plan was made for",
        )
    found = recheck_plan(robot, record, goal_tol=goal_tol, max_time=max_time)
    return Plan(
        robot=robot,
        start=record.start,
        goal=record.goal,
        schedule=record.schedule,
        certificate=found.certificate,
        terminal_error=found.terminal_error,
        solver=record.solver,
        limit_violations=found.limit_violations,
        velocity_bounds=found.velocity_bounds,
        check=found.check,
    )
