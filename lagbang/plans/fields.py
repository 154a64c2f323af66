"""The fields of a plan file, read with their types checked.

:func:`read_record` turns the parsed JSON of a plan file into a
:class:`PlanRecord`: every field present, of its type, finite where it must
be, of the length the file's own ``joints`` and ``robot.actuated`` lists
imply, and the schedule admissible. Anything else is a
:class:`~lagbang.exceptions.PlanFileError` naming the field. What the file
*claims* (terminal error, certificate, limit violations, verdict) is
type-checked here and recomputed by :mod:`lagbang.recheck`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InvalidScheduleError, PlanFileError
from ..schedule import KIND_NAMES, Schedule
from .limits import LIMIT_KINDS
from .solver import SolverReport

Vector = NDArray[np.float64]

#: Format strings read, oldest first; the last is written. ``/1`` has no arc kinds
#: and no velocity limits, ``/1`` and ``/2`` no robot fingerprint.
FORMATS = ("lagbang.plan/1", "lagbang.plan/2", "lagbang.plan/3")
#: Characters of an offending value quoted in a message.
SHOWN = 60


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= SHOWN else f"{text[:SHOWN]}..."


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _float(value: Any, finite: bool) -> float | None:
    """``value`` as a float if it is a JSON number (not true/false), not NaN, and
    finite if ``finite``; else None. Integers beyond floats count as infinite."""
    if not _is_number(value):
        return None
    try:
        number = float(value)
    except OverflowError:
        number = math.inf if value > 0 else -math.inf
    if math.isnan(number) or (finite and math.isinf(number)):
        return None
    return number


class Fields:
    """One JSON object of a plan file, read field by field under its path ``where``."""

    def __init__(self, data: Any, where: str = "") -> None:
        if not isinstance(data, dict):
            raise PlanFileError(where, f"must be an object {{...}}, got {_shown(data)}")
        self._data = data
        self._where = where

    def path(self, key: str) -> str:
        """The path of field ``key``, e.g. ``"robot.gravity"``."""
        return f"{self._where}.{key}" if self._where else key

    def value(self, key: str) -> Any:
        """Field ``key`` as parsed from JSON."""
        if key not in self._data:
            raise PlanFileError(self.path(key), "is missing")
        return self._data[key]

    def object(self, key: str) -> Fields:
        """Field ``key``, an object."""
        return Fields(self.value(key), self.path(key))

    def objects(self, key: str, size: int | None = None) -> list[Fields]:
        """Field ``key``, a list of objects (of ``size`` entries, if given)."""
        items = self.entries(key, size)
        return [Fields(item, f"{self.path(key)}[{i}]") for i, item in enumerate(items)]

    def text(self, key: str) -> str:
        """Field ``key``, a string."""
        value = self.value(key)
        if not isinstance(value, str):
            raise PlanFileError(self.path(key), f"must be a string, got {_shown(value)}")
        return value

    def optional_text(self, key: str) -> str | None:
        """Field ``key``, a string or null."""
        return None if self.value(key) is None else self.text(key)

    def flag(self, key: str) -> bool:
        """Field ``key``, true or false."""
        value = self.value(key)
        if not isinstance(value, bool):
            raise PlanFileError(self.path(key), f"must be true or false, got {_shown(value)}")
        return value

    def count(self, key: str) -> int:
        """Field ``key``, an integer >= 0."""
        value = self.value(key)
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
            raise PlanFileError(self.path(key), f"must be an integer >= 0, got {_shown(value)}")
        return value

    def number(self, key: str, *, finite: bool = True, minimum: float = -math.inf) -> float:
        """Field ``key``, a number (finite unless ``finite=False``; NaN never) >= ``minimum``."""
        value = self.value(key)
        number = _float(value, finite)
        if number is None:
            kind = "a finite number" if finite else "a number"
            raise PlanFileError(self.path(key), f"must be {kind}, got {_shown(value)}")
        if number < minimum:
            raise PlanFileError(self.path(key), f"must be >= {minimum:g}, got {_shown(value)}")
        return number

    def optional_number(self, key: str) -> float | None:
        """Field ``key``, a finite number or null."""
        return None if self.value(key) is None else self.number(key)

    def numbers(self, key: str, size: int | None = None, *, finite: bool = True) -> Vector:
        """Field ``key``, a list of numbers (of ``size`` entries, if given; NaN never)."""
        items = self.entries(key, size)
        numbers = [_float(item, finite) for item in items]
        for i, number in enumerate(numbers):
            if number is None:
                kind = "finite numbers" if finite else "numbers"
                raise PlanFileError(
                    f"{self.path(key)}[{i}]", f"must be one of {kind}, got {_shown(items[i])}"
                )
        return np.array(numbers, dtype=float).reshape(len(items))

    def names(self, key: str) -> list[str]:
        """Field ``key``, a non-empty list of distinct strings."""
        items = self.entries(key, None)
        if not items or not all(isinstance(item, str) for item in items):
            raise PlanFileError(
                self.path(key), f"must be a non-empty list of names, got {_shown(items)}"
            )
        if len(set(items)) != len(items):
            raise PlanFileError(self.path(key), f"names must be distinct, got {_shown(items)}")
        return list(items)

    def entries(self, key: str, size: int | None = None) -> list[Any]:
        """Field ``key``, a list (of ``size`` entries, if given) of anything."""
        value = self.value(key)
        if not isinstance(value, list):
            raise PlanFileError(self.path(key), f"must be a list [...], got {_shown(value)}")
        if size is not None and len(value) != size:
            raise PlanFileError(self.path(key), f"must have {size} entries, got {len(value)}")
        return value


@dataclass(frozen=True)
class RobotRecord:
    """The ``robot`` object of a plan file (see :mod:`lagbang.plans.files`)."""

    name: str
    source: str
    urdf: str | None
    gravity: Vector
    actuated: list[str]
    torque_lower: Vector
    torque_upper: Vector
    fingerprint: str | None


@dataclass(frozen=True)
class JointRecord:
    """One entry of ``joints``; absent limits (null) are ±inf."""

    name: str
    unit: str
    position_lower: float
    position_upper: float
    velocity_limit: float


@dataclass(frozen=True)
class PlanRecord:
    """A plan file's content, type-checked; the claims are kept only as far as
    messages quote them (``terminal_error``, ``status``)."""

    format: str
    robot: RobotRecord
    joints: list[JointRecord]
    start: Vector
    goal: Vector
    schedule: Schedule
    velocity_limits: Vector | None
    terminal_error: Vector
    solver: SolverReport
    status: str


def read_format(data: Any) -> str:
    """The ``format`` field of a plan file, one of :data:`FORMATS`."""
    found = Fields(data).value("format")
    if found not in FORMATS:
        raise PlanFileError("format", f"must be one of {list(FORMATS)}, got {_shown(found)}")
    return str(found)


def read_record(data: Any) -> PlanRecord:
    """The plan file ``data`` (parsed JSON) as a :class:`PlanRecord`.

    Raises
    ------
    PlanFileError
        Naming the first malformed field.
    """
    version = read_format(data)
    fields = Fields(data)
    robot = _robot(fields.object("robot"), with_fingerprint=version == FORMATS[2])
    joints = [_joint(item) for item in fields.objects("joints")]
    n, m = len(joints), len(robot.actuated)
    if n == 0 or len({joint.name for joint in joints}) != n:
        raise PlanFileError("joints", "must list each joint once, by distinct names")
    final_time = fields.number("final_time", minimum=0.0)  # 0: a start that is its goal
    unknown = [name for name in robot.actuated if name not in {joint.name for joint in joints}]
    if unknown:
        raise PlanFileError("robot.actuated", f"names joints {unknown} that 'joints' lacks")
    controls = fields.objects("controls", m)
    with_kinds = version != FORMATS[0]
    schedule = _schedule(controls, robot, final_time, with_kinds)
    speeds = _velocity_limits(fields, n) if with_kinds else None
    if schedule.holds and speeds is None:
        raise PlanFileError(
            "velocity_limits",
            "must give the joint speed limits that the arcs V+, V-, C of 'controls' hold, "
            "got null",
        )
    _check_claims(fields)
    solver = fields.object("solver")
    return PlanRecord(
        format=version,
        robot=robot,
        joints=joints,
        start=_state(fields.object("start"), n),
        goal=_state(fields.object("goal"), n),
        schedule=schedule,
        velocity_limits=speeds,
        terminal_error=fields.numbers("terminal_error", 2 * n, finite=False),
        solver=SolverReport(
            status=solver.text("status"),
            message=solver.text("message"),
            success=solver.flag("success"),
            iterations=solver.count("iterations"),
            wall_time=solver.number("wall_time", minimum=0.0),
        ),
        status=fields.text("status"),
    )


def _robot(fields: Fields, with_fingerprint: bool) -> RobotRecord:
    source = fields.text("source")
    if source not in ("urdf", "example-robot-data"):
        raise PlanFileError(
            fields.path("source"), f"must be 'urdf' or 'example-robot-data', got {_shown(source)}"
        )
    actuated = fields.names("actuated")
    lower = fields.numbers("torque_lower", len(actuated))
    upper = fields.numbers("torque_upper", len(actuated))
    if np.any(lower >= upper):
        j = int(np.flatnonzero(lower >= upper)[0])
        raise PlanFileError(
            fields.path("torque_lower"),
            f"must be below torque_upper for every joint; {actuated[j]!r} has "
            f"{lower[j]!r} >= {upper[j]!r}",
        )
    fingerprint = fields.text("fingerprint") if with_fingerprint else None
    return RobotRecord(
        name=fields.text("name"),
        source=source,
        urdf=fields.optional_text("urdf"),
        gravity=fields.numbers("gravity", 3),
        actuated=actuated,
        torque_lower=lower,
        torque_upper=upper,
        fingerprint=fingerprint,
    )


def _joint(fields: Fields) -> JointRecord:
    unit = fields.text("unit")
    if unit not in ("rad", "m"):
        raise PlanFileError(fields.path("unit"), f"must be 'rad' or 'm', got {_shown(unit)}")
    lower = fields.optional_number("position_lower")
    upper = fields.optional_number("position_upper")
    speed = fields.optional_number("velocity_limit")
    return JointRecord(
        name=fields.text("name"),
        unit=unit,
        position_lower=-math.inf if lower is None else lower,
        position_upper=math.inf if upper is None else upper,
        velocity_limit=math.inf if speed is None else speed,
    )


def _state(fields: Fields, n: int) -> Vector:
    return np.concatenate((fields.numbers("q", n), fields.numbers("v", n)))


def _schedule(
    controls: list[Fields], robot: RobotRecord, final_time: float, with_kinds: bool
) -> Schedule:
    """The schedule of ``controls``, each checked against ``robot``'s actuated joints;
    ``with_kinds``: each control lists the kind of its arcs."""
    signs, switches, kinds = [], [], []
    codes = {name: code for code, name in KIND_NAMES.items()}
    for j, control in enumerate(controls):
        if control.text("joint") != robot.actuated[j]:
            raise PlanFileError(
                control.path("joint"),
                f"must be {robot.actuated[j]!r} (robot.actuated[{j}]), "
                f"got {_shown(control.value('joint'))}",
            )
        for side, bounds in (("lower", robot.torque_lower), ("upper", robot.torque_upper)):
            if control.number(side) != bounds[j]:
                raise PlanFileError(
                    control.path(side),
                    f"must equal robot.torque_{side}[{j}] = {bounds[j]!r}, "
                    f"got {_shown(control.value(side))}",
                )
        sign = control.value("initial")
        if not (_is_number(sign) and sign in (1, -1)):
            raise PlanFileError(control.path("initial"), f"must be +1 or -1, got {_shown(sign)}")
        times = control.numbers("switch_times")
        if np.any(np.diff(times) < 0.0) or np.any((times < 0.0) | (times > final_time)):
            raise PlanFileError(
                control.path("switch_times"),
                f"must be ascending times in [0, final_time = {final_time!r}] s, "
                f"got {_shown(times.tolist())}",
            )
        signs.append(int(sign))
        switches.append(times)
        if with_kinds:
            names = control.value("kinds")
            if not (
                isinstance(names, list)
                and len(names) == times.size + 1
                and all(isinstance(name, str) and name in codes for name in names)
            ):
                raise PlanFileError(
                    control.path("kinds"),
                    f"must list one arc kind of {sorted(codes)} per arc ({times.size + 1}), "
                    f"got {_shown(names)}",
                )
            kinds.append([codes[name] for name in names])
    try:
        return Schedule(signs, switches, final_time, kinds if with_kinds else None)
    except InvalidScheduleError as exc:  # the arc kinds disagree with each other or the signs
        raise PlanFileError("controls", f"do not make a schedule: {exc}") from exc


def _velocity_limits(fields: Fields, n: int) -> Vector | None:
    """The ``velocity_limits`` field: null, or (n,) speeds > 0 [rad/s or m/s], inf for null."""
    if fields.value("velocity_limits") is None:
        return None
    items = fields.entries("velocity_limits", n)
    out = np.full(n, np.inf)
    for i, item in enumerate(items):
        if item is None:
            continue
        number = _float(item, finite=True)
        if number is None or number <= 0.0:
            raise PlanFileError(
                f"velocity_limits[{i}]",
                f"must be a speed > 0 [rad/s or m/s] or null (unbounded), got {_shown(item)}",
            )
        out[i] = number
    return out


def _check_claims(fields: Fields) -> None:
    """Type-check the claimed certificate, limit violations and verdict (they are
    recomputed on reading, not kept)."""
    if fields.value("certificate") is not None:
        claimed = fields.object("certificate")
        claimed.flag("ok")
        claimed.number("worst_violation", finite=False)
        claimed.text("message")
    fields.flag("success")
    fields.text("message")
    for item in fields.objects("limit_violations"):
        item.text("joint")
        if item.value("kind") not in LIMIT_KINDS:
            raise PlanFileError(
                item.path("kind"),
                f"must be one of {list(LIMIT_KINDS)}, got {_shown(item.value('kind'))}",
            )
        for key in ("time", "value", "bound", "start", "end"):
            item.number(key)
