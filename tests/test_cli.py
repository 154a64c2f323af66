"""The ``lagbang`` command: argument parsing, plans end to end, errors without tracebacks."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from lagbang.cli import _protect_values, build_parser, joint_value, main
from tests.plans import (
    DOUBLE_PENDULUM_URDF,
    PENDULUM_GUESS,
    R_THETA_URDF,
    needs_minimum_time,
    solved_plan,
    use_engine_solver,
)


def run(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    """``python -m lagbang ARGS`` in a subprocess."""
    return subprocess.run(
        [sys.executable, "-m", "lagbang", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def assert_clean_failure(result: subprocess.CompletedProcess[str], *fragments: str) -> None:
    """Non-zero exit, one line on stderr containing ``fragments``, no traceback."""
    assert result.returncode != 0, result.stdout
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


# -- parsing ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1.5", 1.5),
        ("-0.25", -0.25),
        ("-60deg", -np.pi / 3),
        ("120deg", 2 * np.pi / 3),
        ("+.5rad", 0.5),
        ("-1e-3", -1e-3),
        (" -60deg", -np.pi / 3),
    ],
)
def test_joint_value_parses_numbers_and_degrees(text, value):
    assert joint_value(text) == pytest.approx(value, rel=1e-15)


def test_negative_degrees_parse_as_values_not_options():
    args = build_parser().parse_args(
        _protect_values(["plan", "ur5", "--start", "-60deg", "0", "--goal", "-1e-3", "-.5deg"])
    )
    np.testing.assert_allclose(args.start, [-np.pi / 3, 0.0], rtol=1e-15)
    np.testing.assert_allclose(args.goal, [-1e-3, -np.pi / 360], rtol=1e-15)


def test_options_are_not_abbreviated(capsys):
    assert main(["plan", "ur5", "--start", "0", "--go", "1"]) == 2
    assert "--goal" in capsys.readouterr().err


# -- errors: one line, non-zero, no traceback ---------------------------------------
def test_malformed_number():
    result = run("plan", str(R_THETA_URDF), "--start", "0", "1", "--goal", "1.5x", "1")
    assert_clean_failure(result, "--goal", "'1.5x' is not a joint value")
    assert result.returncode == 2


def test_malformed_negative_number():
    result = run("plan", str(R_THETA_URDF), "--start", "0", "1", "--goal", "-60dgr", "1")
    assert_clean_failure(result, "'-60dgr' is not a joint value")


def test_goal_outside_the_joint_limits():
    result = run("plan", str(R_THETA_URDF), "--start", "0", "1", "--goal", "0", "3")
    assert_clean_failure(result, "joint 'r' = 3 m is outside its URDF position limits")
    assert result.returncode == 1


def test_wrong_number_of_joint_values():
    result = run("plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "--goal", "0", "0")
    assert_clean_failure(result, "start: expected 2 values, got 1")


def test_unknown_robot():
    result = run("plan", "no_such_robot", "--start", "0", "--goal", "0")
    assert_clean_failure(result, "'no_such_robot' is neither a URDF file", "ur5")


def test_unreadable_urdf(tmp_path):
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    result = run("plan", str(broken), "--start", "0", "--goal", "0")
    assert_clean_failure(result, "is not well-formed XML")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_urdf_without_read_permission(tmp_path):
    locked = tmp_path / "locked.urdf"
    locked.write_text(DOUBLE_PENDULUM_URDF.read_text())
    locked.chmod(0)
    result = run("plan", str(locked), "--start", "0", "0", "--goal", "0", "0")
    assert_clean_failure(result, "Permission denied")


def test_missing_plan_file_for_play(tmp_path):
    result = run("play", str(tmp_path / "none.json"))
    assert_clean_failure(result, "No such file")


def test_missing_subcommand():
    assert_clean_failure(run(), "lagbang: the following arguments are required: COMMAND")


# -- in process, with the switching-time engine standing in for minimum_time -----
def test_plan_writes_every_output(monkeypatch, tmp_path, capsys):
    use_engine_solver(monkeypatch, PENDULUM_GUESS)
    out = {name: tmp_path / f"plan.{name}" for name in ("json", "csv", "png")}
    status = main(
        ["plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "-60deg", "120deg"]
        + ["--json", str(out["json"]), "--csv", str(out["csv"]), "--dt", "0.01"]
        + ["--plot", str(out["png"])]
    )
    printed = capsys.readouterr()
    assert status == 0, printed.err
    assert "final time: 0.4599" in printed.out
    assert "joint1  starts at -350 N·m, switches at 0.0541" in printed.out
    assert "limits: every joint position and velocity stays within" in printed.out
    assert json.loads(out["json"].read_text())["format"] == "lagbang.plan/2"
    assert out["csv"].read_text().startswith("t,q_joint1,q_joint2,v_joint1")
    assert out["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plan_with_a_violated_limit_fails_and_names_it(monkeypatch, tmp_path, capsys):
    use_engine_solver(monkeypatch, PENDULUM_GUESS)
    slow = tmp_path / "slow.urdf"
    slow.write_text(DOUBLE_PENDULUM_URDF.read_text().replace('velocity="20"', 'velocity="3"'))
    args = ["plan", str(slow), "--start", "0", "0", "--goal", "-60deg", "120deg"]
    assert main([*args, "--json", str(tmp_path / "p.json")]) == 1
    printed = capsys.readouterr()
    assert "limits: VIOLATED" in printed.out and "joint 'joint2' speed" in printed.out
    assert "limit_violation" in printed.err
    assert (tmp_path / "p.json").exists()
    assert main([*args, "--strict-limits", "--json", str(tmp_path / "q.json")]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "joint 'joint2' speed" in err
    assert not (tmp_path / "q.json").exists()


def test_examples_prints_the_thesis_table():
    result = run("examples", "2.1b", "5.1a-3", "--no-seed")
    assert result.returncode == 0, result.stderr
    assert "| 2.1b |" in result.stdout and "| 5.1a-3 |" in result.stdout
    assert "| 5.2 |" not in result.stdout


def test_examples_rejects_unknown_keys():
    assert_clean_failure(run("examples", "9.9"), "unknown key(s) ['9.9']", "5.4a-1")


# -- end to end ---------------------------------------------------------------
@needs_minimum_time
@pytest.mark.slow
def test_plan_r_theta_urdf(tmp_path):
    path = tmp_path / "r_theta.json"
    result = run(
        "plan", str(R_THETA_URDF), "--start", "0", "1", "--goal", "90deg", "1", "--json", str(path)
    )
    assert result.returncode == 0, result.stderr
    assert "final time: 1.964" in result.stdout
    assert json.loads(path.read_text())["robot"]["name"] == "r_theta"


@needs_minimum_time
@pytest.mark.slow
def test_plan_double_pendulum_urdf(tmp_path):
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "-60deg", "120deg"
    )
    assert result.returncode == 0, result.stderr
    assert "final time: 0.45" in result.stdout and "certificate: ok" in result.stdout


@needs_minimum_time
@pytest.mark.slow
def test_plan_ur5_by_name(tmp_path):
    """UR5 from example-robot-data: a clear outcome within the time budget, never a
    traceback; certified or not, the summary says which."""
    zero = ["0"] * 6
    goal = ["30deg", "-20deg", "0", "0", "0", "0"]
    csv_path = tmp_path / "u.csv"
    result = run(
        "plan",
        "ur5",
        "--start",
        *zero,
        "--goal",
        *goal,
        "--csv",
        str(csv_path),
        "--max-time",
        "20",
        timeout=300,
    )
    assert "Traceback" not in result.stderr
    assert "robot: ur5" in result.stdout
    if result.returncode == 0:
        assert "status: certified" in result.stdout
    else:
        assert result.returncode == 1
        assert len(result.stderr.strip().splitlines()) == 1
        # A certified minimum time that breaks the URDF speed limits is a failed plan too.
        reasons = ("not certified", "time budget", "(limit_violation)")
        assert any(reason in result.stderr for reason in reasons)


@pytest.mark.slow
def test_play_prints_the_url_and_exits_cleanly_on_ctrl_c(tmp_path):
    path = tmp_path / "plan.json"
    solved_plan().to_json(path)
    process = subprocess.Popen(
        [sys.executable, "-m", "lagbang", "play", str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = process.stdout.readline()
        assert line.startswith("meshcat viewer: http://127.0.0.1:"), line
        time.sleep(0.5)
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err
    assert "Traceback" not in err
    assert "stopped" in out


class _Terminal:
    """A stream that claims to be a terminal and records what is written."""

    def __init__(self, tty: bool) -> None:
        self.tty, self.text = tty, ""

    def isatty(self) -> bool:
        return self.tty

    def write(self, text: str) -> None:
        self.text += text

    def flush(self) -> None:
        pass


@pytest.mark.parametrize("tty", [True, False])
def test_progress_is_shown_only_on_a_terminal(tty):
    from lagbang.cli import _progress

    stream = _Terminal(tty)
    with _progress("solving", stream):
        time.sleep(0.35)
    assert ("solving | 0.1 s" in stream.text) is tty
    assert stream.text.endswith("\r\033[K") is tty


def test_help_returns_zero(capsys):
    assert main(["plan", "--help"]) == 0
    assert "--goal Q [Q ...]" in capsys.readouterr().out


def test_plan_has_a_default_time_budget():
    """Without --max-time a motion no start reaches would sweep for many minutes."""
    args = build_parser().parse_args(["plan", "ur5", "--start", "0", "--goal", "0"])
    assert args.max_time == 60.0


def test_a_time_budget_that_is_not_a_duration_is_a_clean_error():
    result = run(
        "plan",
        str(DOUBLE_PENDULUM_URDF),
        "--start",
        "0",
        "0",
        "--goal",
        "0.1",
        "0.1",
        "--max-time",
        "0",
    )
    assert_clean_failure(result, "max_time", "must be a duration > 0 s")


def test_summary_of_an_unreachable_plan_labels_the_nearest_attempt(monkeypatch):
    """A budget spent before any start reaches the goal (a clock ticking 1 s per
    reading): the schedule shown is the nearest attempt and says so; with nothing
    simulated at all there is no schedule to show."""
    import time as time_module

    from lagbang import Robot, plan
    from lagbang.cli import summary

    robot = Robot.from_urdf(DOUBLE_PENDULUM_URDF)
    clock = {"now": 0.0}

    def tick() -> float:
        clock["now"] += 1.0
        return clock["now"]

    monkeypatch.setattr(time_module, "perf_counter", tick)
    missed = plan(robot, [0, 0], [-1.0, 2.0], max_time=6.5)
    nothing = plan(robot, [0, 0], [-1.0, 2.0], max_time=0.5)
    monkeypatch.undo()
    assert missed.status == nothing.status == "unreachable"
    text = summary(missed)
    assert "final time of the nearest attempt, which misses the goal" in text
    assert "torques (bang-bang) of the nearest attempt" in text
    assert "certificate: none" in text and "status: unreachable" in text
    text = summary(nothing)
    assert "final time: none (no start was simulated)" in text and "torques" not in text


def test_plan_with_velocity_limits_prints_the_arcs(tmp_path):
    path = tmp_path / "plan.json"
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "-60deg", "120deg",
        "--velocity-limit", "4", "6", "--json", str(path),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "joint2  + until 0.083" in result.stdout and "V+ until 0.1406" in result.stdout
    assert "status: certified" in result.stdout
    assert json.loads(path.read_text())["velocity_limits"] == [4.0, 6.0]


def test_bad_velocity_limit_is_one_line():
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "0.1", "0.1",
        "--velocity-limit", "4", "-1",
    )  # fmt: skip
    assert_clean_failure(result, "velocity_limits")
