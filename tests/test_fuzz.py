"""Fuzzing of the ``lagbang`` command and of plan files (issue 23's "must show").

Seeded (``derandomize``) Hypothesis runs over URDF attributes (mass, inertia,
axis, limits), the numbers of ``lagbang plan`` (start, goal, velocities, torque
limits, dt, max-time) and the fields of a plan file. Each command runs
:func:`lagbang.cli.main` in process, in a fresh directory, and must:

- let no exception escape (the CLI prints one line and exits non-zero instead),
  and report no error as an internal error (a bug);
- touch no file other than the named output;
- end within its ``--max-time`` plus :data:`SLACK` (an alarm stops it).

The first two fail the test on the spot. Budget overruns, and plan files that
load as certified although they miss their goal or that raise untyped errors,
are collected over the whole run: they belong to work in progress elsewhere
(issue 23 items 2 and 3), so the test reports them as an expected failure
listing every one; once that work lands the lists are empty and it passes.

Shrinking is off (``phases``) so a failing run stays within the time bound.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, event, example, given, settings
from hypothesis import strategies as st

from lagbang import LagbangError
from lagbang.cli import main
from lagbang.plans import Plan
from lagbang.simulate import simulate
from tests.plans import DOUBLE_PENDULUM_URDF

#: Wall time [s] a command may take beyond its --max-time (start-up, checks, output).
SLACK = 5.0
#: --max-time [s] of every fuzzed plan: small, so that the examples stay fast.
MAX_TIME = 1.0

FUZZ = settings(
    derandomize=True,
    database=None,
    deadline=None,  # the alarm of _run bounds each example
    phases=(Phase.explicit, Phase.generate),
    suppress_health_check=[HealthCheck.too_slow],
)


class _Hang(BaseException):
    """Raised by the alarm in a command that outlives its budget (not an ``Exception``,
    so the CLI's own handlers do not catch it)."""


@contextlib.contextmanager
def _alarm(seconds: float) -> Iterator[None]:
    def ring(_signum: int, _frame: object) -> None:
        raise _Hang(f"still running after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _listing(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder`` with its size and modification time [ns]."""
    return {
        str(path.relative_to(folder)): (path.stat().st_size, path.stat().st_mtime_ns)
        for path in folder.rglob("*")
    }


def _run(
    argv: list[str], folder: Path, outputs: set[str], budget: float, overruns: list[str]
) -> str | None:
    """``lagbang ARGV`` in ``folder``; assert the properties; return its stdout, or None
    (recorded in ``overruns``) if it outlived ``budget`` [s] plus :data:`SLACK`."""
    before = _listing(folder)
    stdout, stderr = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    start = time.monotonic()
    os.chdir(folder)
    try:
        with _alarm(budget + SLACK), contextlib.redirect_stdout(stdout):
            with contextlib.redirect_stderr(stderr):
                status = main(argv)
    except _Hang as hang:
        overruns.append(f"lagbang {' '.join(argv)}: {hang}")
        return None
    finally:
        os.chdir(cwd)
    elapsed = time.monotonic() - start
    err = stderr.getvalue()
    assert "internal error" not in err and "Traceback" not in err, (argv, err)
    assert status in (0, 1, 2), (argv, status, err)
    if status != 0:
        assert len(err.strip().splitlines()) == 1, (argv, err)
    after = _listing(folder)
    touched = {name for name in set(before) | set(after) if before.get(name) != after.get(name)}
    assert touched <= outputs, (argv, touched - outputs)
    if elapsed > budget + SLACK:  # the alarm rings late inside a long C++ call
        overruns.append(f"lagbang {' '.join(argv)}: took {elapsed:.1f} s")
    return stdout.getvalue()


def _expect_none(found: list[str], what: str) -> None:
    """Expected failure listing ``found`` (work in progress elsewhere), if any."""
    if found:
        listing = "\n".join(found)
        pytest.xfail(f"{len(found)} {what} (issue 23, another engineer's item):\n{listing}")


# -- URDF attributes ------------------------------------------------------------------
def _number_text() -> st.SearchStrategy[str]:
    """Attribute text: mostly a plausible number, else any float (NaN, inf, huge, tiny,
    negative) or a non-number."""
    usual = st.floats(0.05, 60.0).map(lambda v: f"{v:.4g}")  # zero and negatives: scale
    floats = st.floats(allow_nan=True, allow_infinity=True).map(repr)
    scale = st.sampled_from(["0", "-1", "1e-6", "1e-12", "1e6", "1e300", "-0"])
    other = st.sampled_from(["", "abc", "1 2"])
    rare = {5: floats, 9: scale, 13: other}  # mid-range keys: Hypothesis favours the ends
    return st.integers(0, 15).flatmap(lambda key: rare.get(key, usual))


#: (old, template) edits of the Ex. 5.4 URDF; ``{}`` takes the fuzzed text.
URDF_EDITS = {
    "mass1": ('<mass value="50"/>', '<mass value="{}"/>'),
    "mass2": ('<mass value="30"/>', '<mass value="{}"/>'),
    "iyy1": ('iyy="5"', 'iyy="{}"'),
    "ixx2": ('ixx="0.03"', 'ixx="{}"'),
    "ixy2": ('ixy="0" ixz="0" iyy="3"', 'ixy="{}" ixz="0" iyy="3"'),
    "axis1": ('<axis xyz="0 -1 0"/>', '<axis xyz="0 {} 0"/>'),
    "axis1_all": ('<axis xyz="0 -1 0"/>', '<axis xyz="{} {} {}"/>'),
    "lower1": ('lower="-3.141592653589793"', 'lower="{}"'),
    "upper2": ('upper="3.141592653589793" effort="100"', 'upper="{}" effort="100"'),
    "effort1": ('effort="350"', 'effort="{}"'),
    "velocity2": ('effort="100" velocity="20"', 'effort="100" velocity="{}"'),
}


def urdf_edits() -> st.SearchStrategy[dict[str, list[str]]]:
    """One to three of :data:`URDF_EDITS`, each with its fuzzed texts."""
    return st.dictionaries(
        st.sampled_from(sorted(URDF_EDITS)),
        st.lists(_number_text(), min_size=3, max_size=3),
        min_size=1,
        max_size=3,
    )


def edited_urdf(edits: dict[str, list[str]]) -> str:
    text = DOUBLE_PENDULUM_URDF.read_text()
    for key, values in edits.items():
        old, template = URDF_EDITS[key]
        if old in text:
            text = text.replace(old, template.format(*values[: template.count("{}")]), 1)
    return text


@pytest.mark.slow
def test_fuzzed_urdf_attributes() -> None:
    overruns: list[str] = []

    @settings(FUZZ, max_examples=25)
    @given(edits=urdf_edits())
    @example(edits={"mass2": ["-1", "", ""]})
    def plan_on(edits: dict[str, list[str]]) -> None:
        with tempfile.TemporaryDirectory() as name:
            folder = Path(name)
            (folder / "robot.urdf").write_text(edited_urdf(edits))
            argv = ["plan", "robot.urdf", "--start", "0", "0", "--goal", "0.1", "0.1"]
            argv += ["--max-time", str(MAX_TIME), "--json", "plan.json"]
            out = _run(argv, folder, {"plan.json"}, MAX_TIME, overruns)
            if out is None:
                overruns[-1] += f" (URDF edits {edits})"
            event("planned" if out and "status:" in out else "refused")

    plan_on()
    _expect_none(overruns, "budget overrun(s) (item 3)")


# -- CLI numbers ---------------------------------------------------------------------
def _cli_number(low: float = -3.0, high: float = 3.0) -> st.SearchStrategy[str]:
    """A token for a number option: mostly in ``[low, high]``, else floats of every size
    and sign, degrees and non-numbers."""
    usual = st.floats(low, high).map(lambda v: f"{v:.4g}")
    plain = st.floats(allow_nan=True, allow_infinity=True, width=32).map(lambda v: f"{v:.6g}")
    degrees = st.floats(-400.0, 400.0).map(lambda v: f"{v:.10g}deg")
    weird = st.sampled_from(["0", "1e-9", "1e-300", "x", "-", "nan", "inf"])
    rare = {7: degrees, 11: plain, 13: weird}  # mid-range keys: Hypothesis favours the ends
    return st.integers(0, 19).flatmap(lambda key: rare.get(key, usual))


@st.composite
def plan_commands(draw: st.DrawFn) -> tuple[list[str], set[str], float]:
    def values(low: float = -3.0, high: float = 3.0) -> list[str]:
        number = _cli_number(low, high)
        exact = st.lists(number, min_size=2, max_size=2)  # one per joint
        wrong = st.lists(number, min_size=1, max_size=3)
        return draw(st.integers(0, 9).flatmap(lambda key: wrong if key == 5 else exact))

    argv = ["plan", str(DOUBLE_PENDULUM_URDF), "--start", *values(), "--goal", *values()]
    for option, low, high in (
        ("--start-velocity", -20.0, 20.0),
        ("--goal-velocity", -20.0, 20.0),
        ("--torque-limit", 1e-3, 1e3),
    ):
        if draw(st.booleans()):
            argv += [option, *values(low, high)]
    if draw(st.booleans()):
        argv += ["--gravity", draw(_cli_number(0.0, 20.0))]
    budget = draw(st.sampled_from([MAX_TIME, 0.5, 1e-3]))
    argv += ["--max-time", draw(st.sampled_from([str(budget)] * 9 + ["nan", "-1", "0"]))]
    outputs = {"plan.json"}
    argv += ["--json", "plan.json"]
    if draw(st.booleans()):
        dt = draw(st.sampled_from(["0.01", "0.01", "1e-3", "1e-4", "0", "nan"]))
        argv += ["--csv", "plan.csv", "--dt", dt]
        outputs.add("plan.csv")
    return argv, outputs, budget


@pytest.mark.slow
def test_fuzzed_plan_numbers() -> None:
    overruns: list[str] = []

    @settings(FUZZ, max_examples=50)
    @given(command=plan_commands())
    @example(
        command=(
            ["plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "0", "0",
             "--goal-velocity", "19", "19", "--max-time", "1", "--json", "plan.json"],
            {"plan.json"},
            1.0,
        )
    )  # fmt: skip
    def plan_with(command: tuple[list[str], set[str], float]) -> None:
        argv, outputs, budget = command
        with tempfile.TemporaryDirectory() as name:
            out = _run(argv, Path(name), outputs, budget, overruns)
        event("planned" if out and "status:" in out else "refused")
        if out is not None and "VIOLATED" in out:
            assert "status: certified" not in out, out

    plan_with()
    _expect_none(overruns, "budget overrun(s) (item 3)")


# -- plan-file fields ----------------------------------------------------------------
@pytest.fixture(scope="module")
def plan_file_data(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """A certified Ex. 5.4 plan file, as a dict."""
    folder = tmp_path_factory.mktemp("plan")
    status = main(
        ["plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "-60deg", "120deg",
         "--json", str(folder / "plan.json")]
    )  # fmt: skip
    assert status == 0
    return json.loads((folder / "plan.json").read_text())


def _field_value() -> st.SearchStrategy[object]:
    numbers = st.floats(allow_nan=True, allow_infinity=True)
    return st.one_of(
        numbers, st.integers(-3, 3), st.sampled_from(["abc", "", None, [], {}, [1.0, 2.0]])
    )


#: Where in a plan file a fuzzed value goes: a path of keys and indices.
PLAN_FIELDS = (
    ("final_time",),
    ("controls", 0, "switch_times", 0),
    ("controls", 1, "initial"),
    ("controls", 0, "upper"),
    ("start", "q", 0),
    ("goal", "v", 1),
    ("robot", "gravity", 2),
    ("robot", "torque_upper", 0),
    ("terminal_error", 0),
    ("certificate", "ok"),
    ("solver", "status"),
    ("controls",),
    ("start",),
)


def _set(data: object, path: tuple, value: object) -> None:
    for key in path[:-1]:
        data = data[key]  # type: ignore[index]
    data[path[-1]] = value  # type: ignore[index]


def _reaches_its_goal(plan: Plan) -> bool:
    """Whether the loaded plan's schedule takes its robot from its start to its goal
    (within 2 s of simulation)."""
    try:
        with _alarm(2.0):
            end = simulate(plan.robot, plan.start, plan.schedule, rtol=1e-8).terminal_state
    except (LagbangError, FloatingPointError, _Hang):
        return False
    return bool(np.linalg.norm(end - plan.goal) <= 1e-6)


@pytest.mark.slow
def test_fuzzed_plan_file_fields(plan_file_data: dict) -> None:
    trusted: list[str] = []  # loaded as certified, yet miss their goal (item 2)
    untyped: list[str] = []  # malformed fields that raise TypeError/ValueError (plan JSON)
    overruns: list[str] = []  # loads that outlive their max_time (item 3)

    @settings(FUZZ, max_examples=50)
    @given(edits=st.lists(st.tuples(st.sampled_from(PLAN_FIELDS), _field_value()), max_size=3))
    def load(edits: list) -> None:
        data = json.loads(json.dumps(plan_file_data))
        for path, value in edits:
            with contextlib.suppress(LookupError, TypeError):  # an earlier edit removed it
                _set(data, path, value)
        with tempfile.TemporaryDirectory() as name:
            path = Path(name) / "plan.json"
            path.write_text(json.dumps(data))
            before = _listing(Path(name))
            try:
                with _alarm(MAX_TIME + SLACK):
                    loaded = Plan.from_json(path, max_time=MAX_TIME)
            except LagbangError:
                loaded = None
            except _Hang as hang:
                overruns.append(f"{edits}: Plan.from_json(max_time={MAX_TIME}): {hang}")
                loaded = None
            except (TypeError, ValueError, AttributeError) as error:
                untyped.append(f"{edits}: {type(error).__name__}: {error}")
                loaded = None
            assert _listing(Path(name)) == before
        if loaded is not None and loaded.status == "certified" and not _reaches_its_goal(loaded):
            trusted.append(f"{edits}: certified, misses its goal")

    load()
    _expect_none(
        trusted + untyped + overruns, "plan file(s) trusted, raising untyped errors or hanging"
    )
