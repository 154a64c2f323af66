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
import os
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._budget import DEFAULT_MAX_TIME, time_budget
from ._validation import as_vector, check_keywords, count, optional_duration, positive_number
from .bounded.bounds import StateBounds, velocity_bounds
from .bounded.sampling import sample_bounded
from .exceptions import InvalidInputError, LimitViolationError, OutOfTime
from .plan_check import DEFAULT_GOAL_TOL, CheckStatus, PlanCheck
from .robot import Robot
from .robot.joints import PRISMATIC
from .schedule import KIND_NAMES, Schedule
from .search.effort import Extremal
from .simulate import sample_states
from .status import Status

logger = logging.getLogger(__name__)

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
    solver_status, solver_message : str
        What :func:`lagbang.minimum_time` reported.
    solver_success : bool
        Whether the solver reached the goal.
    iterations : int
        Solver iterations.
    wall_time : float
        Solve time [s].
    limit_violations : list of LimitViolation
        Every stretch on which a joint leaves its URDF position or velocity limits
        (velocity: the limits the plan was made with, when it was), of the nearest
        attempt when the goal was not reached.
    velocity_bounds : StateBounds or None
        The joint velocity limits the plan holds (:func:`plan`'s ``velocity_limits``),
        or None for a torque-only plan.
    check : PlanCheck or None
        For a plan read from a file: what re-checking it found (its verdict is the
        plan's; ``solver_*`` keep what the solver reported when it was made).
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
    solver_status: str
    solver_message: str
    solver_success: bool
    iterations: int
    wall_time: float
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
        reached = self.solver_success if self.check is None else self.check.success
        return reached and self.limits_checked and not self.limit_violations

    @property
    def status(self) -> str:
        """``"limit_violation"`` if the goal is reached but a limit is violated,
        ``"time_limit"`` if it is reached but the budget ran out before the limits were
        checked, else the solver's status (an attempt that misses the goal keeps
        ``"unreachable"``).

        Read from a file, the re-check's :class:`~lagbang.plan_check.CheckStatus`
        stands for the solver's, and ``"goal_missed"`` comes before ``"limit_violation"``.
        """
        verdict = self.solver_status if self.check is None else str(self.check.status)
        missed = verdict in (CheckStatus.GOAL_MISSED, Status.UNREACHABLE)
        if missed:
            return verdict
        if self.limit_violations:
            return Status.LIMIT_VIOLATION
        return verdict if self.limits_checked or self.check is not None else Status.TIME_LIMIT

    @property
    def message(self) -> str:
        """The solver's (or re-check's) message, then each limit violation and what to change."""
        said = self.solver_message if self.check is None else self.check.message
        if self.status == Status.TIME_LIMIT and not self.limits_checked and self.solver_success:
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
        times = _sample_times(t, self.final_time)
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
        times = _sample_times(t, self.final_time)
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
        """Write the plan as JSON (format :data:`lagbang.export.FORMAT`), atomically."""
        from .export import write_json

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
        checks and certificate recomputed (:func:`lagbang.recheck.recheck_plan`):
        :attr:`check`, :attr:`status` and :attr:`success` say what that found, not
        what the file claims. ``goal_tol`` bounds ``max |X(t_f) - X_d|`` (state units);
        ``max_time`` [s] bounds the re-check (spent: status ``"time_limit"``; default
        no budget).
        """
        from .export import read_json

        return read_json(path, robot, goal_tol=goal_tol, max_time=max_time)

    def to_csv(self, path: str | os.PathLike[str], dt: float) -> None:
        """Write ``t, q_*, v_*, tau_*`` every ``dt`` [s] (:meth:`sample`) as CSV, atomically."""
        from .export import write_csv

        write_csv(self, path, dt)

    def to_joint_trajectory(self, dt: float, frame_id: str = "") -> dict[str, Any]:
        """A ``trajectory_msgs/JointTrajectory`` as a dict, one point every ``dt`` [s]."""
        from .export import joint_trajectory

        return joint_trajectory(self, dt, frame_id)


def _sample_times(t: ArrayLike, final_time: float) -> Vector:
    """``t`` [s] as a float array, if every entry is a finite time in ``[0, final_time]``."""
    try:
        given = np.asarray(t)
    except ValueError as exc:  # ragged nesting
        raise InvalidInputError("t", f"expected times in [s], got {t!r}") from exc
    if not (np.issubdtype(given.dtype, np.integer) or np.issubdtype(given.dtype, np.floating)):
        raise InvalidInputError("t", f"expected times in [s], got {t!r}")
    times = given.astype(float)
    if not np.all(np.isfinite(times)) or np.any(times < 0.0) or np.any(times > final_time):
        raise InvalidInputError(
            "t", f"times must be finite and lie in [0, t_f = {final_time!r}] s, got {t!r}"
        )
    return times


#: Most samples :func:`sample_times` makes (CSV rows, trajectory points, playback
#: frames): a million rows of a 7-joint robot are ~0.5 GB of CSV, and each sample
#: costs an integration stop. More is refused up front, naming the step to raise.
MAX_SAMPLES = 1_000_000


def sample_count(final_time: float, dt: float, name: str = "dt") -> int:
    """Number of samples of :func:`sample_times`, at most :data:`MAX_SAMPLES`.

    Parameters
    ----------
    final_time
        Duration [s] of the trajectory, finite and >= 0.
    dt
        Sample step [s], > 0.
    name
        How the caller calls ``dt`` in the error (``"--dt"`` on the command line).

    Raises
    ------
    InvalidInputError
        If ``dt`` is not a positive step, or gives more than :data:`MAX_SAMPLES` samples.
    """
    dt = positive_number(dt, name, "s")
    if not (np.isfinite(final_time) and final_time >= 0.0):
        raise InvalidInputError(
            "final_time", f"must be a finite duration >= 0 s to sample, got {final_time!r}"
        )
    count = float(np.ceil(final_time / dt)) + 1.0
    if count > MAX_SAMPLES:
        raise InvalidInputError(
            name,
            f"a step of {dt:.6g} s over t_f = {final_time:.6g} s gives {count:.3g} samples, "
            f"more than MAX_SAMPLES = {MAX_SAMPLES:,}: raise {name} to at least "
            f"{final_time / (MAX_SAMPLES - 1):.3g} s",
        )
    return int(count)


def sample_times(final_time: float, dt: float, name: str = "dt") -> Vector:
    """``0, dt, 2 dt, ...`` below ``final_time`` [s], then ``final_time``; shape (N,).

    Raises :class:`InvalidInputError` (naming ``name``) as :func:`sample_count`.
    """
    count = sample_count(final_time, dt, name) - 1
    times = dt * np.arange(count)
    times = times[times < final_time]
    return np.append(times, final_time)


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
    what = "the trajectory" if plan.solver_status != Status.UNREACHABLE else "the nearest attempt"
    return (
        f"{what} violates {len(plan.limit_violations)} joint limit(s): {listing}. "
        "Move the start/goal away from the limits, lower the torque limits "
        "(torque_limits=...), or raise the URDF limits"
    )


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
        Passed to :func:`lagbang.minimum_time` (``guess``, tolerances, ...); its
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
    from .search.minimum_time import minimum_time  # imports the optimiser only when planning

    result: Any
    max_time = optional_duration(solver_options.get("max_time", DEFAULT_MAX_TIME), "max_time")
    started = time.monotonic()
    if bounds is None:
        check_keywords(solver_options, minimum_time, "solver_options", extra=("guess",))
        switches = solver_options.get("max_switches")
        switches = 2 if switches is None else min(2, count(switches, "max_switches"))
        options = {"guess": joint_space_guess(robot, x0, target, switches), **solver_options}
        result = minimum_time(robot, x0, target, **options)  # which checks max_time
    else:
        from .bounded.search import minimum_time_bounded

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
        solver_status=str(result.status),
        solver_message=str(result.message),
        solver_success=bool(result.success),
        iterations=int(result.iterations),
        wall_time=float(result.wall_time),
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
