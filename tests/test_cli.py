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

from lagbang.cli import main
from lagbang.cli.parser import _protect_values, build_parser, joint_value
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
    assert_clean_failure(result, "joint 'r' = 3.0 m is 1 m above its URDF position limits")
    assert result.returncode == 1


def test_wrong_number_of_joint_values():
    result = run("plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "--goal", "0", "0")
    assert_clean_failure(result, "start: expected 2 values, got 1")


def test_unknown_robot():
    result = run("plan", "no_such_robot", "--start", "0", "--goal", "0")
    assert_clean_failure(result, "'no_such_robot' is neither a URDF file", "ur5")


def test_an_unknown_effort_is_refused_naming_the_levels():
    result = run("plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "0.1", "0",
                 "--effort", "exhaustive")  # fmt: skip
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert (
        "invalid choice: 'exhaustive' (choose from 'global', 'quick', 'thorough')" in result.stderr
    )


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


def _plan_file(tmp_path, change=None):
    """The Ex. 5.4 plan as a file, with ``change(data)`` applied to its JSON first."""
    path = tmp_path / "plan.json"
    solved_plan().to_json(path)
    if change is not None:
        data = json.loads(path.read_text())
        change(data)
        path.write_text(json.dumps(data))
    return path


def test_play_refuses_a_tampered_plan(tmp_path):
    def double_final_time(data):
        data["final_time"] *= 2

    result = run("play", str(_plan_file(tmp_path, double_final_time)))
    assert_clean_failure(result, "does not check out (goal_missed)", "the schedule ends 6.7 from")
    assert "pass --unverified to play it anyway" in result.stderr
    assert result.returncode == 1 and result.stdout == ""


def test_play_refuses_a_plan_for_another_robot(tmp_path):
    urdf = tmp_path / "pendulum.urdf"
    urdf.write_text(DOUBLE_PENDULUM_URDF.read_text().replace('"50"', '"40"'))

    def swap_urdf(data):
        data["robot"]["urdf"] = str(urdf)

    result = run("play", str(_plan_file(tmp_path, swap_urdf)))
    assert_clean_failure(result, "(goal_missed)", "its dynamics", "--unverified")


def test_play_of_a_huge_final_time_ends_within_max_time(tmp_path):
    def stretch(data):
        data["final_time"] = 1e6

    started = time.monotonic()
    result = run("play", str(_plan_file(tmp_path, stretch)), "--max-time", "1")
    assert time.monotonic() - started < 1.0 + 15.0  # interpreter and robot start-up
    assert_clean_failure(result, "(time_limit)", "re-check ran out", "--max-time")


def test_play_of_a_binary_file(tmp_path):
    path = tmp_path / "plan.json"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    assert_clean_failure(run("play", str(path)), "plan file:", "is not a JSON text file")


@pytest.mark.parametrize(("field", "value"), [("final_time", "abc"), ("controls", "x")])
def test_play_of_a_malformed_field(tmp_path, field, value):
    def spoil(data):
        data[field] = value

    result = run("play", str(_plan_file(tmp_path, spoil)))
    assert_clean_failure(result, f"plan file: field '{field}' must be", "Plan.to_json")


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
    assert json.loads(out["json"].read_text())["format"] == "lagbang.plan/3"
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


@pytest.mark.slow
def test_play_unverified_plays_a_tampered_plan_with_a_warning(tmp_path):
    def flip_sign(data):
        control = data["controls"][0]
        control["initial"] *= -1
        control["kinds"] = [{"+": "-", "-": "+"}[kind] for kind in control["kinds"]]

    path = _plan_file(tmp_path, flip_sign)
    process = subprocess.Popen(
        [sys.executable, "-m", "lagbang", "play", str(path), "--unverified"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = process.stdout.readline()
        assert line.startswith("meshcat viewer: http://127.0.0.1:"), line
        process.send_signal(signal.SIGINT)
        _, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err
    assert err.startswith("lagbang play: warning: playing an unverified plan:"), err
    assert "(goal_missed)" in err and "Traceback" not in err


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
    from lagbang.cli.progress import progress as _progress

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
    assert_clean_failure(result, "--max-time: must be a finite number > 0 s")


def test_summary_of_an_unreachable_plan_labels_the_nearest_attempt(monkeypatch):
    """A budget spent before any start reaches the goal (a clock ticking 1 s per
    reading): the schedule shown is the nearest attempt and says so; with nothing
    simulated at all there is no schedule to show."""
    import time as time_module

    from lagbang import Robot, plan
    from lagbang.cli.plan import summary

    robot = Robot.from_urdf(DOUBLE_PENDULUM_URDF)
    clock = {"now": 0.0}

    def tick() -> float:
        clock["now"] += 1.0
        return clock["now"]

    monkeypatch.setattr(time_module, "perf_counter", tick)
    # effort="quick": the clock readings are those of the generated starts alone
    with pytest.warns(UserWarning, match="the nearest attempt violates"):
        missed = plan(robot, [0, 0], [-1.0, 2.0], max_time=6.5, effort="quick")
    nothing = plan(robot, [0, 0], [-1.0, 2.0], max_time=0.5, effort="quick")
    monkeypatch.undo()
    assert missed.status == nothing.status == "unreachable"
    text = summary(missed)
    assert "final time of the nearest attempt, which misses the goal" in text
    assert "torques (bang-bang) of the nearest attempt" in text
    assert "certificate: none" in text and "status: unreachable" in text
    assert "limits of the nearest attempt, which misses the goal: VIOLATED" in text
    text = summary(nothing)
    assert "final time: none (no start was simulated)" in text and "torques" not in text
    assert "limits: not checked" in text


def test_a_plan_with_no_trajectory_writes_nothing(monkeypatch, tmp_path, capsys):
    """A budget spent before any start is simulated (a clock ticking 1 s per reading):
    the placeholder schedule is not written as a plan (it was, with t_f = 1 s)."""
    import time as time_module

    from lagbang.cli.main import main

    clock = {"now": 0.0}

    def tick() -> float:
        clock["now"] += 1.0
        return clock["now"]

    monkeypatch.setattr(time_module, "perf_counter", tick)
    outputs = ["--json", str(tmp_path / "p.json"), "--csv", str(tmp_path / "p.csv")]
    code = main(
        ["plan", str(DOUBLE_PENDULUM_URDF), *PENDULUM_MOTION, "--max-time", "0.5", *outputs]
    )
    monkeypatch.undo()
    err = capsys.readouterr().err
    assert code == 1
    assert "no start was simulated within --max-time 0.5 s" in err
    assert "--json, --csv not written; raise --max-time" in err
    assert list(tmp_path.iterdir()) == []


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


def test_an_effort_with_velocity_limits_is_refused_naming_the_fix():
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "0.1", "0.1",
        "--velocity-limit", "4", "6", "--effort", "quick",
    )  # fmt: skip
    assert_clean_failure(result, "effort: sets the torque-only search", "drop effort")


def test_bad_velocity_limit_is_one_line():
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "0.1", "0.1",
        "--velocity-limit", "4", "-1",
    )  # fmt: skip
    assert_clean_failure(result, "--velocity-limit: expected 2 speeds")


# -- issue 23: one budget for the whole command, outputs bounded up front ------------
#: Time [s] a command may run past its --max-time in these tests: the progress of
#: the command after the budget is spent, on a loaded machine.
BUDGET_MARGIN = 3.0
#: ``python -c`` running the command and printing its own wall time [s], without the
#: interpreter's start and imports, as the last line on stdout.
TIMED = (
    "import sys, time\n"
    "from lagbang.cli import main\n"
    "started = time.monotonic()\n"
    "status = main(sys.argv[1:])\n"
    "print(f'elapsed {time.monotonic() - started:.3f}')\n"
    "sys.exit(status)\n"
)


def run_timed(*args: str) -> tuple[subprocess.CompletedProcess[str], float]:
    """``lagbang ARGS`` in a subprocess, and the seconds the command itself took."""
    result = subprocess.run(
        [sys.executable, "-c", TIMED, *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    return result, float(result.stdout.strip().splitlines()[-1].split()[1])


def pendulum_urdf(tmp_path, name: str, **replace: str):
    """A copy of the Ex. 5.4 URDF with text replaced (``old=new`` by keyword order)."""
    text = DOUBLE_PENDULUM_URDF.read_text()
    for old, new in replace.values():
        text = text.replace(old, new)
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    return path


def leftovers(directory) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".tmp"))


PENDULUM_MOTION = ("--start", "0", "0", "--goal", "0.1", "0.1")


def test_a_budget_of_one_second_holds_on_a_link_of_a_milligram(tmp_path):
    """A 1e-6 kg link makes the arcs stiff: --max-time 1 ran 25.5 s, between-simulation
    checks only. Now: the budget plus BUDGET_MARGIN, a failed plan that says why."""
    light = pendulum_urdf(
        tmp_path,
        "light",
        mass=('<mass value="30"/>', '<mass value="1e-6"/>'),
        inertia=(
            'ixx="0.03" ixy="0" ixz="0" iyy="3" iyz="0" izz="3"',
            'ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"',
        ),
    )
    result, elapsed = run_timed("plan", str(light), *PENDULUM_MOTION, "--max-time", "1")
    assert elapsed < 1.0 + BUDGET_MARGIN, result.stdout
    assert_clean_failure(result, "stopped at the time budget --max-time=1.0 s")


@pytest.mark.slow
def test_a_budget_of_five_seconds_holds_from_a_start_velocity_of_1e10(tmp_path):
    """--start-velocity 1e10 (the URDF's speed limit raised to allow it), --max-time 5:
    16.1 s before. Now: the budget plus BUDGET_MARGIN."""
    fast = pendulum_urdf(tmp_path, "fast", limit=('velocity="20"', 'velocity="1e11"'))
    args = ("plan", str(fast), *PENDULUM_MOTION, "--start-velocity", "1e10", "0")
    result, elapsed = run_timed(*args, "--max-time", "5")
    assert elapsed < 5.0 + BUDGET_MARGIN, result.stdout
    assert_clean_failure(result, "stopped at the time budget --max-time=5.0 s")


def test_a_csv_step_that_gives_too_many_samples_is_refused_before_writing(tmp_path):
    """--dt 1e-9: > 150 s, then MemoryError. Now refused after the solve, naming --dt,
    before any output (the JSON too) is written."""
    out = tmp_path / "plan.csv", tmp_path / "plan.json"
    result, elapsed = run_timed(
        "plan", str(DOUBLE_PENDULUM_URDF), *PENDULUM_MOTION, "--max-time", "20",
        "--dt", "1e-9", "--csv", str(out[0]), "--json", str(out[1]),
    )  # fmt: skip
    assert_clean_failure(result, "--dt: a step of 1e-09 s", "raise --dt to at least")
    assert not out[0].exists() and not out[1].exists() and leftovers(tmp_path) == []


@pytest.mark.slow
def test_a_tiny_torque_limit_is_refused_for_csv_and_stopped_for_a_plot(tmp_path):
    """--torque-limit 1e-12: t_f ~ 4e6 s. --csv tried to allocate 29.9 GiB and --plot ran
    > 120 s on the nearest start, a schedule never simulated to its end (its terminal
    error is inf); now neither is written, and the message says so and names
    --max-time, within the budget plus BUDGET_MARGIN."""
    args = ("plan", str(DOUBLE_PENDULUM_URDF), *PENDULUM_MOTION, "--torque-limit", "1e-12")
    for budget, option, name in (("1", "--csv", "a.csv"), ("2", "--plot", "a.png")):
        made, elapsed = run_timed(*args, "--max-time", budget, option, str(tmp_path / name))
        assert elapsed < float(budget) + BUDGET_MARGIN
        assert_clean_failure(made, f"no start was simulated within --max-time {budget} s",
                             f"{option} not written; raise --max-time")  # fmt: skip
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_huge_mass_plan_gives_messages_not_tracebacks(tmp_path):
    """Masses of 1e150 kg give t_f ~ 1e74 s (1.8e149 in the fuzzing run): --csv raised
    'Maximum allowed size exceeded', --plot a FloatingPointError, on a schedule never
    simulated to its end; now neither is written."""
    heavy = pendulum_urdf(
        tmp_path,
        "heavy",
        m1=('<mass value="50"/>', '<mass value="1e150"/>'),
        m2=('<mass value="30"/>', '<mass value="1e150"/>'),
        i1=('iyy="5"', 'iyy="1e150"'),
        i2=('iyy="3"', 'iyy="1e150"'),
    )
    args = ("plan", str(heavy), *PENDULUM_MOTION, "--max-time", "1")
    for option, name in (("--csv", "h.csv"), ("--plot", "h.png")):
        made, elapsed = run_timed(*args, option, str(tmp_path / name))
        assert elapsed < 1.0 + BUDGET_MARGIN
        assert_clean_failure(made, "no start was simulated", f"{option} not written")
    assert not (tmp_path / "h.csv").exists() and not (tmp_path / "h.png").exists()


@pytest.mark.slow
def test_play_of_a_plan_too_long_to_sample_is_refused_or_stopped(tmp_path):
    """A plan lasting 1e9 s (> 60 s of setup before) is refused up front, naming --speed;
    one of 3000 s samples its 180 000 frames until --max-time and says so. (Neither
    reaches its goal: their re-check runs out of --max-time, and --unverified plays on.)"""
    import dataclasses

    from lagbang import Schedule

    solved = solved_plan()
    for final_time, name in ((1e9, "huge"), (3000.0, "long")):
        times = [[0.3 * final_time], [0.6 * final_time]]
        schedule = Schedule([1, 1], times, final_time)
        dataclasses.replace(solved, schedule=schedule).to_json(tmp_path / f"{name}.json")
    options = ("--once", "--unverified", "--max-time", "1")
    huge, elapsed = run_timed("play", str(tmp_path / "huge.json"), *options)
    assert_clean_failure(huge, "--speed: the plan lasts 1e+09 s", "raise --speed to at least")
    assert elapsed < 1.0 + BUDGET_MARGIN
    long, elapsed = run_timed("play", str(tmp_path / "long.json"), *options)
    assert elapsed < 1.0 + BUDGET_MARGIN
    assert_clean_failure(long, "--max-time budget of 1 s ran out while loading")


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_json_to_a_full_device_is_an_error_and_the_device_stays(tmp_path):
    """--json /dev/full printed 'wrote /dev/full', exited 0 and replaced the device."""
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), *PENDULUM_MOTION, "--max-time", "1",
        "--json", "/dev/full",
    )  # fmt: skip
    assert_clean_failure(result, "cannot write /dev/full: No space left on device")
    assert "wrote /dev/full" not in result.stdout
    assert os.path.exists("/dev/full") and not os.path.isfile("/dev/full")


def test_an_empty_output_path_is_refused_before_the_solve(tmp_path):
    """--json "" crashed with ValueError in _files.py, after the solve."""
    result = run("plan", str(DOUBLE_PENDULUM_URDF), *PENDULUM_MOTION, "--json", "")
    assert_clean_failure(result, "--json: '' names no file")
    assert "robot:" not in result.stdout  # refused before the solve


@pytest.mark.parametrize(
    ("name", "reason"),
    [
        (".", "names a directory"),
        ("/", "names a directory"),
        ("plans/", "names a directory"),
        ("plans", "is a directory"),
        ("missing/plan.json", "does not exist"),
    ],
)
def test_output_paths_that_name_no_file_are_refused_before_the_solve(
    tmp_path, monkeypatch, capsys, name, reason
):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "plans").mkdir()
    for option in ("--json", "--csv", "--plot", "--html"):
        status = main(["plan", str(DOUBLE_PENDULUM_URDF), *PENDULUM_MOTION, option, name])
        printed = capsys.readouterr()
        assert status == 1 and printed.out == ""  # before the solve: no summary
        assert f"error: {option}: " in printed.err and reason in printed.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plans"]


#: ``python -c`` running ``lagbang plan`` with the engine standing in for minimum_time and
#: a CSV written one row per 10 ms, so that a signal arrives while the file is written.
SLOW_CSV = (
    "import sys, time, types\n"
    "import lagbang.plans.files as export\n"
    "from tests.plans import PENDULUM_GUESS, solve\n"
    "module = types.ModuleType('lagbang.search.minimum_time')\n"
    "module.minimum_time = lambda system, x0, target, guess=None, **options: solve(\n"
    "    system, x0, target, PENDULUM_GUESS)\n"
    "sys.modules['lagbang.search.minimum_time'] = module\n"
    "rows = export._csv_lines\n"
    "def slow(plan, dt):\n"
    "    for line in rows(plan, dt):\n"
    "        yield line\n"
    "        time.sleep(0.01)\n"
    "export._csv_lines = slow\n"
    "from lagbang.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)


@pytest.mark.parametrize(
    ("signum", "status", "word"),
    [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")],
)
def test_a_signal_while_writing_leaves_no_temporary_file(tmp_path, signum, status, word):
    """A SIGTERM while writing left a 0-byte .NAME.xxxx.tmp; now the CLI turns it into a
    clean exit whose cleanup removes the temporary, and the target is not created."""
    target = tmp_path / "plan.csv"
    process = subprocess.Popen(
        [sys.executable, "-c", SLOW_CSV, "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0",
         "0", "--goal", "-60deg", "120deg", "--csv", str(target), "--dt", "0.001"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60.0
        while not leftovers(tmp_path) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert leftovers(tmp_path), "the CSV was never being written"
        process.send_signal(signum)
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == status, err
    assert "Traceback" not in err and f"lagbang plan: {word}" in err
    assert leftovers(tmp_path) == [] and not target.exists()


# -- issue 23: honest summaries, CLI names in messages, no traceback ------------------------
@needs_minimum_time
def test_limits_are_reported_on_an_attempt_that_misses_the_goal():
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "0", "0",
        "--goal-velocity", "19", "19", "--max-time", "2",
    )  # fmt: skip
    assert "limits of the nearest attempt, which misses the goal: VIOLATED" in result.stdout
    assert "stays within its URDF limits" not in result.stdout
    assert_clean_failure(result, "(unreachable)", "the nearest attempt violates")


@needs_minimum_time
def test_a_goal_equal_to_the_start_is_a_motion_of_zero_seconds(tmp_path):
    outputs = {
        flag: tmp_path / name
        for flag, name in (("--json", "p.json"), ("--csv", "p.csv"), ("--plot", "p.png"))
    }
    flags = [item for flag, path in outputs.items() for item in (flag, str(path))]
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0.1", "0", "--goal", "0.1", "0", *flags
    )
    assert result.returncode == 0, result.stderr
    assert "final time: 0 s (the start is the goal: no motion)" in result.stdout
    assert "status: at_target" in result.stdout
    assert all(path.stat().st_size > 0 for path in outputs.values())
    assert len(outputs["--csv"].read_text().splitlines()) == 2


def test_a_goal_just_outside_a_limit_says_by_how_much():
    result = run(
        "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "180.0000001deg", "0"
    )
    assert_clean_failure(result, "--goal: joint 'joint1' = 3.14159265", "1.75e-09 rad above")


def test_messages_name_the_cli_options_not_the_api_arguments():
    """example-robot-data's double pendulum has effort="0": the fix is --torque-limit."""
    result = run("plan", "double_pendulum", "--start", "0", "0", "--goal", "0.1", "0.1")
    assert_clean_failure(result, "--torque-limit")
    assert "torque_limits" not in result.stderr


@pytest.mark.parametrize(
    ("flags", "option"),
    [
        (["--torque-limit", "nan"], "--torque-limit: contains NaN"),
        (["--torque-limit", "-1"], "--torque-limit: joint 'joint1' has limit -1.0"),
        (["--max-time", "nan"], "--max-time: must be a finite number > 0 s"),
        (["--gravity", "nan"], "--gravity: a number sets the magnitude"),
        (["--dt", "0", "--csv", "never.csv"], "--dt: must be a finite number > 0 s"),
        (["--goal-velocity", "nan", "0"], "'nan' is not a joint value"),
    ],
)
def test_bad_numbers_are_one_line_naming_the_option(tmp_path, flags, option):
    result = subprocess.run(
        [sys.executable, "-m", "lagbang", "plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0",
         "--goal", "0.1", "0.1", *flags],
        capture_output=True, text=True, timeout=120, check=False, cwd=tmp_path,
    )  # fmt: skip
    assert_clean_failure(result, option)
    assert list(tmp_path.iterdir()) == []


def test_a_mimic_joint_is_one_line_naming_it(tmp_path):
    text = DOUBLE_PENDULUM_URDF.read_text()
    second = text.index('<joint name="joint2"')
    mimic = '<axis xyz="0 -1 0"/><mimic joint="joint1"/>'
    path = tmp_path / "mimic.urdf"
    path.write_text(text[:second] + text[second:].replace('<axis xyz="0 -1 0"/>', mimic, 1))
    result = run("plan", str(path), "--start", "0", "0", "--goal", "0.1", "0.1")
    assert_clean_failure(result, "joint 'joint2' mimics joint 'joint1'")


def test_an_internal_error_is_one_line_without_a_traceback(monkeypatch, capsys):
    import lagbang.cli.plan as cli

    def broken(*_args):  # noqa: ANN002, ANN202
        raise ZeroDivisionError("a bug\nover two lines")

    monkeypatch.setattr(cli, "load_robot", broken)
    assert main(["plan", str(DOUBLE_PENDULUM_URDF), "--start", "0", "0", "--goal", "0", "0"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "internal error (ZeroDivisionError: a bug over two lines); please report" in err
