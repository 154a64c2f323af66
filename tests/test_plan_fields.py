"""Malformed plan files: every field of the format, wrong in every way, is a PlanFileError.

For each field of ``lagbang.plan/3`` (see :mod:`lagbang.plans.files`): missing, of
the wrong type, NaN or infinite where it must be finite, of the wrong length,
and outside its set of values. Each case must raise
:class:`~lagbang.exceptions.PlanFileError` (an ``InvalidInputError``) naming the
field, never ``TypeError``, ``ValueError`` or ``KeyError``.
"""

from __future__ import annotations

import json
import math
import re
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lagbang import InvalidInputError, LagbangError, Plan, PlanFileError
from lagbang.plans import files as export_module
from lagbang.plans.files import plan_to_dict
from lagbang.plans.motion import plan_from_dict
from tests.plans import solved_plan

#: A claimed limit violation, added to the file so that its fields can be broken.
VIOLATION = {
    "joint": "joint1",
    "kind": "velocity",
    "time": 0.1,
    "value": 21.0,
    "bound": 20.0,
    "start": 0.1,
    "end": 0.1,
}
DELETE = object()
NAN, INF = math.nan, math.inf


@pytest.fixture(scope="module")
def plan_data() -> dict:
    data = plan_to_dict(solved_plan())
    data["limit_violations"] = [dict(VIOLATION)]
    return json.loads(json.dumps(data))


def _steps(path: str) -> list[str | int]:
    """``"controls[0].switch_times"`` -> ``["controls", 0, "switch_times"]``."""
    return [int(key) if key.isdigit() else key for key in re.findall(r"[^.\[\]]+", path)]


def broken(data: dict, path: str, value: object) -> dict:
    """A deep copy of ``data`` with field ``path`` set to ``value`` (or deleted)."""
    copy = json.loads(json.dumps(data))
    *parents, last = _steps(path)
    node = copy
    for key in parents:
        node = node[key]
    if value is DELETE:
        del node[last]
    else:
        node[last] = value
    return copy


def _cases() -> list[tuple[str, object, str]]:
    """``(field, value, field named by the error)`` for every field of the format."""
    cases: list[tuple[str, object, str]] = []

    def add(path: str, values: list[object], named: str | None = None) -> None:
        cases.extend((path, value, path if named is None else named) for value in values)

    texts = ["robot.name", "robot.fingerprint", "joints[0].name", "controls[1].joint"]
    texts += ["solver.status", "solver.message", "status", "message", "certificate.message"]
    texts += ["limit_violations[0].joint"]
    for path in texts:
        add(path, [3, None, ["a"], DELETE])
    for path, value in (
        ("format", "lagbang.plan/9"),
        ("robot.source", "pip"),
        ("joints[1].unit", "deg"),
        ("limit_violations[0].kind", "speed"),
        ("controls[1].joint", "joint1"),
    ):
        add(path, [value, 3, DELETE])
    add("robot.urdf", [3, ["robots/x.urdf"], DELETE])
    for path in ("certificate.ok", "solver.success", "success"):
        add(path, ["yes", 1, None, DELETE])
    add("solver.iterations", [1.5, -1, "3", True, None, DELETE])
    finite = ["controls[0].lower", "controls[1].upper", "solver.wall_time"]
    finite += [f"limit_violations[0].{key}" for key in ("time", "value", "bound", "start", "end")]
    for path in finite:
        add(path, ["abc", NAN, INF, -INF, None, [1.0], DELETE])
    add("controls[0].lower", [-300.0])  # disagrees with robot.torque_lower
    add("solver.wall_time", [-1.0])
    add("final_time", ["abc", NAN, INF, 10**400, None, [0.46], -1.0, DELETE])
    # switches beyond t_f (t_f = 0 itself is a plan of no motion, whose switches sit at 0)
    add("final_time", [0.01, 0.0, 0], named="controls[0].switch_times")
    for path in (
        "joints[0].position_lower",
        "joints[1].position_upper",
        "joints[0].velocity_limit",
    ):
        add(path, ["abc", NAN, INF, [1.0], DELETE])
    add("certificate.worst_violation", ["abc", NAN, None, DELETE])
    vectors = {"robot.gravity": 3, "robot.torque_lower": 2, "robot.torque_upper": 2}
    vectors |= {f"{end}.{part}": 2 for end in ("start", "goal") for part in ("q", "v")}
    for path, size in vectors.items():
        add(path, ["x", 1.0, None, {"q": 1}, [0.0] * (size + 1), [0.0] * (size - 1), DELETE])
        bad_first = [[NAN] + [0.0] * (size - 1), [INF] + [0.0] * (size - 1), ["a"] * size]
        bad_first.append([-(10**400)] + [0.0] * (size - 1))
        add(path, bad_first, named=f"{path}[0]")
    add("robot.torque_lower", [[400.0, -100.0]])  # above torque_upper
    add("terminal_error", ["x", None, [0.0] * 3, [0.0] * 5, DELETE])
    add("terminal_error", [[NAN, 0.0, 0.0, 0.0], ["a", 0.0, 0.0, 0.0]], named="terminal_error[0]")
    add("controls[0].initial", [0, 2, -2, 1.5, "1", True, None, [1], DELETE])
    add("controls[1].switch_times", ["x", 0.3, None, [0.3, 0.1], [-0.1], [10.0], DELETE])
    add("controls[1].switch_times", [[NAN], [INF], ["a"]], named="controls[1].switch_times[0]")
    add("controls[0].kinds", ["x", None, 3, ["-"], ["-", "+", "-"], ["-", "x"], ["-", 3], DELETE])
    add("controls[0].kinds", [["-", "-"], ["+", "-"]], named="controls")  # no schedule
    add("controls[0].kinds", [["-", "V+"]], named="velocity_limits")  # holds: limits needed
    add("velocity_limits", ["x", 3, [1.0], [1.0, 1.0, 1.0], {}, DELETE])
    bad_speeds = [0.0, -1.0, NAN, INF, "a", 10**400, True, [1.0]]
    add("velocity_limits", [[speed, 1.0] for speed in bad_speeds], named="velocity_limits[0]")
    add("robot.actuated", ["x", [], [1, 2], ["joint1", "joint1"], None, DELETE])
    add("robot.actuated", [["joint1", "joint3"]])
    add("joints", ["x", [], None, DELETE])
    add("controls", ["x", None, [], [{}], DELETE])
    add("limit_violations", ["x", None, DELETE])
    add("limit_violations", [[3]], named="limit_violations[0]")
    for path in ("robot", "start", "goal", "solver", "joints[0]", "controls[0]"):
        add(path, ["x", 3, [], None])
    for path in ("robot", "start", "goal", "solver"):
        add(path, [DELETE])
    add("joints[0]", [DELETE], named="robot.actuated")  # joint1 is actuated
    add("controls[0]", [DELETE], named="controls")  # one control for two actuated joints
    add("certificate", ["x", 3, [], DELETE])
    add("limit_violations[0]", ["x", 3, None])
    return cases


def _params() -> list:
    return [
        pytest.param(path, value, named, id=f"{path}={'DELETED' if value is DELETE else value!r}")
        for path, value, named in _cases()
    ]


@pytest.mark.parametrize(("path", "value", "named"), _params())
def test_a_malformed_field_is_a_plan_file_error_naming_it(plan_data, path, value, named):
    with pytest.raises(PlanFileError) as caught:
        plan_from_dict(broken(plan_data, path, value))
    assert isinstance(caught.value, InvalidInputError)
    assert caught.value.field == named, str(caught.value)
    message = str(caught.value)
    assert message.startswith("plan file: ") and "Plan.to_json" in message


@pytest.mark.parametrize("data", [[], "x", 3, None, {}, {"format": None}])
def test_a_file_that_is_no_plan_object(data):
    with pytest.raises(PlanFileError, match="plan file: "):
        plan_from_dict(data)


def test_the_unchanged_file_loads(plan_data):
    assert plan_from_dict(plan_data).status == "certified"


# -- whole files -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"\x89PNG\r\n\x1a\n\x00\xff\xfe", "is not a JSON text file"),
        (b"\xff\xfe{}", "is not a JSON text file"),
        (b"", "is not valid JSON"),
        (b"{not json", "is not valid JSON"),
        (b"[" * 100_000 + b"]" * 100_000, "is not valid JSON"),
        (b'{"format": "lagbang.plan/2", "final_time": "abc"}', "field 'robot' is missing"),
        (b'{"final_time": ' + b"1" * 5000 + b"}", "is not valid JSON"),
    ],
    ids=["binary", "utf-16", "empty", "syntax", "nested", "partial", "5000-digit integer"],
)
def test_a_file_that_is_not_plan_json(tmp_path, content, match):
    path = tmp_path / "plan.json"
    path.write_bytes(content)
    with pytest.raises(PlanFileError, match=match):
        Plan.from_json(path)


def test_a_file_larger_than_any_plan(tmp_path, monkeypatch):
    monkeypatch.setattr(export_module, "MAX_FILE_BYTES", 1000)
    path = tmp_path / "plan.json"
    path.write_text(" " * 1001)
    with pytest.raises(PlanFileError, match="is larger than 1000 bytes"):
        Plan.from_json(path)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"goal_tol": NAN}, "goal_tol: must be a positive number"),
        ({"goal_tol": 0.0}, "goal_tol: must be a positive number"),
        ({"goal_tol": "1e-6"}, "goal_tol: must be a positive number"),
        ({"robot": "double_pendulum"}, "robot: must be a lagbang.Robot or None, got str"),
        ({"max_time": -1.0}, "max_time: must be a duration >= 0 s or None"),
        ({"max_time": "5"}, "max_time: must be a duration >= 0 s or None"),
    ],
)
def test_bad_arguments_of_from_json(plan_data, tmp_path, options, match):
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan_data))
    with pytest.raises(InvalidInputError, match=match):
        Plan.from_json(path, **options)


def test_a_path_that_is_no_path():
    with pytest.raises(InvalidInputError, match="path: must be a file path"):
        Plan.from_json(3)


@pytest.mark.parametrize(
    ("path", "value"), [("final_time", "abc"), ("controls", "x"), ("start", {"q": [0, 0]})]
)
def test_the_fuzzed_fields_of_the_issue(plan_data, tmp_path, path, value):
    file = tmp_path / "plan.json"
    file.write_text(json.dumps(broken(plan_data, path, value)))
    with pytest.raises(PlanFileError, match=re.escape(f"field '{path}")):
        Plan.from_json(file)


# -- fuzz ----------------------------------------------------------------------------------------
def _paths(node: object, prefix: str = "") -> list[str]:
    """Every field and list entry of a plan dict, as paths for :func:`broken`."""
    if isinstance(node, dict):
        items = [(f"{prefix}.{key}" if prefix else key, value) for key, value in node.items()]
    elif isinstance(node, list):
        items = [(f"{prefix}[{i}]", value) for i, value in enumerate(node)]
    else:
        return []
    return [path for child, value in items for path in (child, *_paths(value, child))]


#: JSON values to put anywhere (a horizon t_f of 1e300 s too: the re-check's max_time
#: bounds its simulation).
_JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-3, 3)
    | st.integers()
    | st.floats(-10.0, 10.0)
    | st.floats()
    | st.sampled_from([10**400, -(10**400), 1e300, "", "abc"]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=3), inner),
    max_leaves=6,
)
_VERDICTS = {"certified", "not_certified", "goal_missed", "robot_changed", "limit_violation"}
_VERDICTS |= {"time_limit"}
#: Wall-time budget [s] of each fuzzed re-check.
_MAX_TIME = 1.0


def _numbers(node: object) -> list[str]:
    """The paths of :func:`_paths` that hold numbers."""
    return [
        path
        for path in _paths(node)
        if isinstance(_at(node, path), float | int) and not isinstance(_at(node, path), bool)
    ]


def _at(node: object, path: str) -> object:
    for key in _steps(path):
        node = node[key]  # type: ignore[index]
    return node


@pytest.mark.slow
@settings(max_examples=150, deadline=None, derandomize=True, database=None)
@given(data=st.data())
def test_fuzzed_plan_files_give_a_verdict_or_a_lagbang_error(plan_data, data):
    """Any field replaced (or deleted) by any JSON value, or a number moved by up to
    1: a typed error, or a plan whose verdict is recomputed (never a success away
    from the goal)."""
    if data.draw(st.booleans(), label="move a number"):
        path = data.draw(st.sampled_from(_numbers(plan_data)), label="field")
        value = _at(plan_data, path) + data.draw(st.floats(-1.0, 1.0), label="by")
    else:
        path = data.draw(st.sampled_from(_paths(plan_data)), label="field")
        value = data.draw(st.just(DELETE) | _JSON_VALUES, label="value")
    try:
        started = time.monotonic()
        loaded = plan_from_dict(broken(plan_data, path, value), max_time=_MAX_TIME)
    except LagbangError:
        return
    assert time.monotonic() - started < _MAX_TIME + 3.0  # the robot is loaded outside it
    assert loaded.status in _VERDICTS
    if loaded.success:
        assert loaded.check.goal_error <= loaded.check.goal_tol
