"""What runs in a worker process: rebuild the robot once, plan one query, return picklables.

A :class:`~lagbang.Robot` holds compiled arcs and a Pinocchio ``Data`` and cannot
be pickled; it crosses as a :class:`RobotSource` (its URDF path and text, or
example-robot-data name, gravity, actuated joints, torque limits and dynamics
fingerprint), from which each worker thread rebuilds it once
(:func:`robot_of`) and reuses it for every query after that. A worker on a
machine without the URDF file loads it from the text.

The result crosses back as the :class:`~lagbang.Plan`'s own fields without the
robot (:func:`plan_fields`): numpy arrays, the schedule and the certificate as
the solver made them, rebuilt around the parent's robot by :func:`plan_from_fields`.
That is the cheapest faithful route: the plan file form (:mod:`lagbang.plans.files`)
keeps only a summary of the certificate, so rebuilding a :class:`~lagbang.Plan`
from it means re-simulating and re-certifying the schedule in the parent
(:mod:`lagbang.plans.recheck`; about as long again as the double pendulum's solve),
one query after the other.
"""

from __future__ import annotations

import dataclasses
import enum
import tempfile
import threading
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..exceptions import (
    InvalidInputError,
    LagbangError,
    LimitViolationError,
    OutOfTime,
    RobotModelError,
)
from ..plans import Plan, plan
from ..plans.fields import RobotRecord
from ..plans.files import rebuild_robot as _rebuild_robot
from ..plans.files import robot_source as _robot_source
from ..robot import Robot
from ..robot.fingerprint import robot_fingerprint


class FailureStatus(enum.StrEnum):
    """Why a query of a batch has no :class:`~lagbang.Plan`."""

    #: Wrong length, NaN, a start or goal outside the joint limits, a bad option.
    INVALID_INPUT = "invalid_input"
    #: ``max_time`` ran out while the limits of the solved motion were checked.
    OUT_OF_TIME = "out_of_time"
    #: With ``strict_limits=True``: the motion leaves a joint limit.
    LIMIT_VIOLATION = "limit_violation"
    #: The worker could not rebuild the robot (its URDF is not where it was).
    ROBOT_MODEL = "robot_model"
    #: A trajectory diverged (floating-point overflow).
    NUMERICAL_ERROR = "numerical_error"
    #: Another lagbang error.
    ERROR = "error"
    #: The workers running the query died every time it was tried.
    WORKER_LOST = "worker_lost"
    #: An unexpected exception: a bug, to report.
    INTERNAL_ERROR = "internal_error"


#: The status of each exception a query can raise (first match wins).
_STATUS_OF_ERROR: tuple[tuple[type[BaseException], FailureStatus], ...] = (
    (InvalidInputError, FailureStatus.INVALID_INPUT),
    (OutOfTime, FailureStatus.OUT_OF_TIME),
    (LimitViolationError, FailureStatus.LIMIT_VIOLATION),
    (RobotModelError, FailureStatus.ROBOT_MODEL),
    (FloatingPointError, FailureStatus.NUMERICAL_ERROR),
    (LagbangError, FailureStatus.ERROR),
)


@dataclasses.dataclass(frozen=True)
class PlanFailure:
    """A query of a batch that raised instead of giving a :class:`~lagbang.Plan`.

    A :class:`~lagbang.Plan` that fails (misses the goal, violates a limit) is a
    plan, with its own ``status``; this is for a query that could not be planned.

    Attributes
    ----------
    index : int
        Position of the query in the batch.
    status : FailureStatus
        What kind of failure.
    message : str
        What went wrong and what to change.
    error : str
        Name of the exception's type (``""`` when none was raised).
    """

    index: int
    status: FailureStatus
    message: str
    error: str = ""

    @property
    def success(self) -> bool:
        """Always False, as for a :class:`~lagbang.Plan` that fails."""
        return False

    @classmethod
    def of(cls, index: int, error: BaseException) -> PlanFailure:
        """The failure of query ``index`` that raised ``error``."""
        status = next(
            (status for kind, status in _STATUS_OF_ERROR if isinstance(error, kind)),
            FailureStatus.INTERNAL_ERROR,
        )
        message = " ".join(str(error).split()) or type(error).__name__
        if status is FailureStatus.INTERNAL_ERROR:
            message = f"{type(error).__name__}: {message}; please report it with the query"
        return cls(index, status, message, type(error).__name__)


@dataclasses.dataclass(frozen=True)
class RobotSource:
    """Where a worker loads a robot from; hashable, picklable, a few hundred bytes.

    Attributes are those of a plan file's ``robot`` object (:mod:`lagbang.plans.files`),
    as tuples, and ``urdf_text``, the URDF file's content (None for an
    example-robot-data robot, which every worker has).
    """

    name: str
    source: str
    urdf: str | None
    urdf_text: str | None
    gravity: tuple[float, ...]
    actuated: tuple[str, ...]
    torque_lower: tuple[float, ...]
    torque_upper: tuple[float, ...]
    fingerprint: str

    @classmethod
    def of(cls, robot: Robot) -> RobotSource:
        """The source of ``robot``.

        Raises
        ------
        InvalidInputError
            If ``robot`` was not loaded from a URDF file or example-robot-data (a
            robot built from a Pinocchio model in memory cannot be sent to workers).
        """
        if not isinstance(robot, Robot):
            raise InvalidInputError(
                "robot", f"must be a lagbang.Robot, got {type(robot).__name__}"
            )
        if robot.urdf_path is None:
            raise InvalidInputError(
                "robot",
                f"robot {robot.name!r} has no URDF file, so workers cannot load it; build it "
                "with Robot.from_urdf or Robot.from_example_robot_data",
            )
        source = _robot_source(robot)
        return cls(
            name=robot.name,
            source=source,
            urdf=str(robot.urdf_path),
            urdf_text=None if source == "example-robot-data" else robot.urdf_path.read_text(),
            gravity=tuple(map(float, robot.model.gravity.linear)),
            actuated=tuple(robot.actuated_joint_names),
            torque_lower=tuple(map(float, robot.lower)),
            torque_upper=tuple(map(float, robot.upper)),
            fingerprint=robot_fingerprint(robot),
        )

    def load(self) -> Robot:
        """A new robot from this source: from its URDF file, or from its text where there
        is no such file (then without meshes, which planning does not need).

        Raises
        ------
        RobotModelError
            If it cannot be loaded, or its dynamics differ from the robot described
            (the URDF changed since).
        """
        if self.urdf is None or self.urdf_text is None or Path(self.urdf).is_file():
            return self._load(self.urdf)
        with tempfile.TemporaryDirectory(prefix="lagbang-urdf-") as folder:
            copy = Path(folder) / Path(self.urdf).name
            copy.write_text(self.urdf_text)
            return self._load(str(copy))

    def _load(self, urdf: str | None) -> Robot:
        record = RobotRecord(
            name=self.name,
            source=self.source,
            urdf=urdf,
            gravity=np.array(self.gravity),
            actuated=list(self.actuated),
            torque_lower=np.array(self.torque_lower),
            torque_upper=np.array(self.torque_upper),
            fingerprint=self.fingerprint,
        )
        robot = _rebuild_robot(record)
        if robot_fingerprint(robot) != self.fingerprint:
            raise RobotModelError(
                f"the robot loaded from {urdf} on this worker has other dynamics than "
                f"{self.name!r} in the caller (fingerprint {self.fingerprint}): give every "
                "worker the same URDF file"
            )
        return robot


#: Robots already loaded, per thread (a Robot must not be shared between threads).
_loaded = threading.local()


def robot_of(source: RobotSource) -> Robot:
    """The robot of ``source``, loaded at the first call in this thread and reused after."""
    cache: dict[RobotSource, Robot] = _loaded.__dict__.setdefault("robots", {})
    if source not in cache:
        cache[source] = source.load()
    return cache[source]


def plan_fields(made: Plan) -> dict[str, Any]:
    """The fields of ``made`` without its robot: every one picklable."""
    return {f.name: getattr(made, f.name) for f in dataclasses.fields(made) if f.name != "robot"}


def plan_from_fields(robot: Robot, fields: Mapping[str, Any]) -> Plan:
    """The :class:`~lagbang.Plan` of :func:`plan_fields`'s ``fields``, on ``robot``."""
    return Plan(robot=robot, **fields)


@dataclasses.dataclass(frozen=True)
class Query:
    """One motion of a batch: its position, start and goal, and options of its own.

    ``start``, ``goal`` and the velocities are as :func:`lagbang.plan` takes them
    (checked there, in the worker); ``options`` are keyword options of
    :func:`lagbang.plan` that override the batch's.
    """

    index: int
    start: ArrayLike
    goal: ArrayLike
    start_velocity: ArrayLike | None = None
    goal_velocity: ArrayLike | None = None
    options: Mapping[str, Any] = dataclasses.field(default_factory=dict)


def plan_query(
    source: RobotSource, query: Query, options: Mapping[str, Any]
) -> dict[str, Any] | PlanFailure:
    """Plan ``query`` on the robot of ``source`` with :func:`lagbang.plan`'s ``options``.

    Returns
    -------
    dict or PlanFailure
        :func:`plan_fields` of the plan, or the failure of a query that raised.
        Limit violations are in the plan's status, not warned.
    """
    try:
        robot = robot_of(source)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            made = plan(
                robot,
                query.start,
                query.goal,
                query.start_velocity,
                query.goal_velocity,
                **{**options, **query.options},
            )
    except Exception as error:  # one bad query never stops the batch
        return PlanFailure.of(query.index, error)
    return plan_fields(made)
