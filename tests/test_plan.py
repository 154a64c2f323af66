"""Plans: input validation, joint-level accessors, sampling, and joint-limit checks."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from lagbang import InvalidInputError, LimitViolationError, Robot
from lagbang.plans import LimitViolation, plan
from lagbang.plans.limits import check_limits
from lagbang.plans.sampling import MAX_SAMPLES, sample_count, sample_times
from tests.plans import (
    PENDULUM_GOAL,
    PENDULUM_GUESS,
    PENDULUM_START,
    R_THETA_GOAL,
    R_THETA_START,
    R_THETA_URDF,
    needs_minimum_time,
    pendulum_robot,
    solved_plan,
    use_engine_solver,
)


@pytest.fixture(scope="module")
def pendulum_plan():
    return solved_plan()


# -- validation -----------------------------------------------------------------
@pytest.mark.parametrize(
    ("start", "goal", "match"),
    [
        ([0.0], PENDULUM_GOAL, "start: expected 2 values"),
        ([0.0, np.nan], PENDULUM_GOAL, "start: contains NaN"),
        (PENDULUM_START, [[1.0, 2.0]], "goal: expected a 1-D vector"),
        (
            PENDULUM_START,
            [0.0, 4.0],
            r"goal: joint 'joint2' = 4.0 rad is 0.858 rad above its URDF",
        ),
        ([-3.5, 0.0], PENDULUM_GOAL, r"start: joint 'joint1' = -3.5 rad is 0.358 rad below"),
    ],
)
def test_plan_rejects_bad_start_and_goal(start, goal, match):
    with pytest.raises(InvalidInputError, match=match):
        plan(pendulum_robot(), start, goal)


def test_plan_rejects_goal_outside_prismatic_limit_in_metres():
    robot = Robot.from_urdf(R_THETA_URDF)
    with pytest.raises(InvalidInputError, match=r"joint 'r' = 2.5 m .* \[0.2, 2.0\] m"):
        plan(robot, R_THETA_START, [0.0, 2.5])


def test_plan_rejects_velocity_above_the_limit():
    with pytest.raises(InvalidInputError, match=r"goal_velocity: joint 'joint1' speed 25"):
        plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, goal_velocity=[-25.0, 0.0])


def test_plan_rejects_too_few_limit_samples():
    with pytest.raises(InvalidInputError, match="limit_samples"):
        plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, limit_samples=1)


# -- accessors ------------------------------------------------------------------
def test_switch_times_and_initial_torque_are_per_joint(pendulum_plan):
    assert list(pendulum_plan.switch_times) == ["joint1", "joint2"]
    np.testing.assert_allclose(pendulum_plan.switch_times["joint1"], [0.0541], atol=1e-3)
    np.testing.assert_allclose(pendulum_plan.switch_times["joint2"], [0.319, 0.453], atol=2e-3)
    assert pendulum_plan.initial_torque == {"joint1": -350.0, "joint2": 100.0}
    assert pendulum_plan.final_time == pendulum_plan.schedule.final_time
    assert pendulum_plan.success and pendulum_plan.status == pendulum_plan.solver.status


def test_torque_is_vectorised_and_right_continuous(pendulum_plan):
    t1 = pendulum_plan.switch_times["joint1"][0]
    t2 = pendulum_plan.switch_times["joint2"]
    tau = pendulum_plan.torque([0.0, t1, t2[0], t2[1], pendulum_plan.final_time])
    assert tau.shape == (5, 2)
    np.testing.assert_array_equal(tau[:, 0], [-350.0, 350.0, 350.0, 350.0, 350.0])
    np.testing.assert_array_equal(tau[:, 1], [100.0, 100.0, -100.0, 100.0, 100.0])
    np.testing.assert_array_equal(pendulum_plan.torque(0.0), [-350.0, 100.0])


def test_state_reaches_the_goal_and_is_vectorised(pendulum_plan):
    states = pendulum_plan.state([0.0, pendulum_plan.final_time])
    assert states.shape == (2, 4)
    np.testing.assert_allclose(states[0], pendulum_plan.start, atol=0)
    np.testing.assert_allclose(states[1], pendulum_plan.goal, atol=1e-8)
    np.testing.assert_allclose(pendulum_plan.state(pendulum_plan.final_time), states[1], atol=0)


def test_sample_steps_by_dt_and_ends_at_the_final_time(pendulum_plan):
    times, q, v, tau = pendulum_plan.sample(0.1)
    np.testing.assert_allclose(times[:-1], 0.1 * np.arange(5), atol=1e-15)
    assert times[-1] == pendulum_plan.final_time
    assert q.shape == v.shape == tau.shape == (6, 2)
    np.testing.assert_allclose(np.hstack((q, v)), pendulum_plan.state(times), atol=0)


def test_sample_times_rejects_a_bad_step():
    with pytest.raises(InvalidInputError, match="dt: must be a finite number > 0 s"):
        sample_times(1.0, 0.0)


def test_sample_count_is_the_length_of_sample_times():
    for final_time, dt in ((1.0, 0.3), (1.0, 0.25), (0.0, 0.1), (2.0, 1.0), (0.46, 1e-3)):
        assert sample_count(final_time, dt) == sample_times(final_time, dt).size


def test_more_samples_than_the_bound_are_refused_before_any_is_made(pendulum_plan):
    """Issue 23: --dt 1e-9 ran > 150 s, then MemoryError; t_f = 1.8e149 raised numpy's
    'Maximum allowed size exceeded'. The refusal names the step and the one to use."""
    with pytest.raises(InvalidInputError, match=r"dt: a step of 1e-09 s .* more than "):
        pendulum_plan.sample(1e-9)
    with pytest.raises(InvalidInputError, match=r"--dt: .* raise --dt to at least 1.8e\+143 s"):
        sample_times(1.8e149, 1e-3, "--dt")
    assert sample_count(MAX_SAMPLES - 1.0, 1.0) == MAX_SAMPLES  # the bound itself is fine
    with pytest.raises(InvalidInputError, match="final_time: must be a finite duration"):
        sample_count(np.inf, 1.0)


def test_unactuated_joint_gets_zero_torque():
    robot = Robot.from_urdf(R_THETA_URDF, actuated=["r"])
    made = solved_plan(pendulum_robot())  # any plan: only the torque mapping is checked
    object.__setattr__(made, "robot", robot)
    object.__setattr__(made, "schedule", type(made.schedule)([1], [[0.5]], 1.0))
    np.testing.assert_array_equal(made.torque([0.0, 0.7]), [[0.0, 1.0], [0.0, -1.0]])


# -- limit checks ---------------------------------------------------------------
def test_check_limits_reports_each_stretch_at_its_worst_sample():
    robot = pendulum_robot()
    times = np.linspace(0.0, 1.0, 11)
    states = np.zeros((11, 4))
    states[2:4, 3] = [21.0, 22.0]  # joint2 too fast twice, separately
    states[7, 3] = -30.0
    states[5, 0] = 3.5  # joint1 above pi
    found = check_limits(robot, times, states)
    assert [(v.joint, v.kind) for v in found] == [
        ("joint2", "velocity"),
        ("joint1", "position_upper"),
        ("joint2", "velocity"),
    ]
    assert found[0] == LimitViolation(
        "joint2", "velocity", times[3], 22.0, 20.0, times[2], times[3]
    )
    assert found[2].value == -30.0 and found[2].time == times[7]
    assert found[1].bound == np.pi


def test_velocity_violation_warns_with_joint_time_and_value(monkeypatch, tmp_path):
    use_engine_solver(monkeypatch)
    robot = pendulum_robot(tmp_path, velocity_limit=3.0)
    with pytest.warns(UserWarning, match=r"joint 'joint2' speed [0-9.]+ rad/s > limit 3 rad/s"):
        made = plan(robot, PENDULUM_START, PENDULUM_GOAL, guess=PENDULUM_GUESS)
    assert made.solver.success and not made.success
    assert made.status == "limit_violation"
    assert {(v.joint, v.kind) for v in made.limit_violations} == {
        ("joint1", "velocity"),
        ("joint2", "velocity"),
    }
    worst = max(made.limit_violations, key=lambda v: abs(v.value))
    assert worst.joint == "joint2" and worst.bound == 3.0 and abs(worst.value) > 5.0
    assert 0.0 < worst.start <= worst.time <= worst.end < made.final_time
    np.testing.assert_allclose(abs(made.state(worst.time)[3]), abs(worst.value), rtol=1e-9)
    assert "raise the URDF limits" in made.message


@pytest.mark.parametrize(
    ("kinds", "held", "advice", "not_said"),
    [
        (["position_upper"], False, "Move the start/goal away", "raise max_time"),
        (["velocity"], False, "Plan with velocity_limits", "move the start/goal"),
        (["torque", "velocity"], True, "raise max_time", "Plan with velocity_limits"),
        (["position_lower", "velocity"], True, "; the search found no schedule", "URDF"),
    ],
)
def test_the_limit_message_advises_by_the_kind_of_violation(
    pendulum_plan, kinds, held, advice, not_said
):
    """A position limit is the start's and goal's business; a speed or torque limit that a
    velocity-limited plan crosses is its search's (raise max_time); a torque-only plan
    that crosses a speed limit should hold it."""
    from dataclasses import replace

    from lagbang.bounded import velocity_bounds
    from lagbang.plans.motion import limit_message

    violations = [LimitViolation("joint1", kind, 0.1, 9.0, 3.0, 0.05, 0.15) for kind in kinds]
    bounds = velocity_bounds(2, [0, 1], [3.0, 3.0]) if held else None
    made = replace(pendulum_plan, limit_violations=violations, velocity_bounds=bounds)
    text = limit_message(made)
    assert text.startswith(f"the trajectory violates {len(kinds)} joint limit(s)")
    assert advice in text and not_said not in text


def test_strict_limits_raise(monkeypatch, tmp_path):
    use_engine_solver(monkeypatch)
    robot = pendulum_robot(tmp_path, velocity_limit=3.0)
    with pytest.raises(LimitViolationError, match=r"joint 'joint2' speed .* at t = ") as error:
        plan(robot, PENDULUM_START, PENDULUM_GOAL, strict_limits=True, guess=PENDULUM_GUESS)
    assert error.value.violations and error.value.violations[0].joint == "joint2"


def test_plan_within_limits_does_not_warn(monkeypatch):
    use_engine_solver(monkeypatch)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        made = plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, guess=PENDULUM_GUESS)
    assert made.success and made.limit_violations == []


# -- end to end -----------------------------------------------------------------
@needs_minimum_time
@pytest.mark.slow
def test_plan_r_theta_with_minimum_time():
    robot = Robot.from_urdf(R_THETA_URDF)
    made = plan(robot, R_THETA_START, R_THETA_GOAL)
    assert made.success, made.message
    np.testing.assert_allclose(made.final_time, 1.9644, atol=1e-3)  # Ex. 5.2
    np.testing.assert_allclose(made.state(made.final_time), made.goal, atol=1e-6)
    assert made.certificate.ok, made.certificate.message


@needs_minimum_time
def test_plan_double_pendulum_from_the_thesis_guess():
    made = plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, guess=PENDULUM_GUESS)
    assert made.success, made.message
    assert made.certificate.ok, made.certificate.message
    np.testing.assert_allclose(made.final_time, 0.459974, atol=1e-5)  # Ex. 5.4 (a)
    np.testing.assert_allclose(made.state(made.final_time), made.goal, atol=1e-6)


@needs_minimum_time
@pytest.mark.slow
def test_plan_double_pendulum_with_minimum_time():
    made = plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL)
    assert made.success, made.message
    assert made.final_time < 0.4601  # Ex. 5.4 (a): 0.45997 s
    np.testing.assert_allclose(made.state(made.final_time), made.goal, atol=1e-6)


@pytest.fixture(scope="module")
def speed_limited_plan():
    """The Ex. 5.4 motion holding |v| <= (4, 6) rad/s (the torque-only plan peaks at 6.1)."""
    return plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, velocity_limits=[4.0, 6.0])


def test_plan_with_velocity_limits_holds_them(speed_limited_plan, tmp_path):
    made = speed_limited_plan
    assert made.status == "certified" and made.success, made.message
    kinds = [kind for kind, _, _ in made.arcs["joint2"]]
    assert kinds == ["+", "V+", "+", "-", "+"]
    _, start, end = made.arcs["joint2"][1]
    times = np.linspace(start, end, 7)[1:-1]
    np.testing.assert_allclose(made.state(times)[:, 3], 6.0, atol=1e-9)
    tau = made.torque(times)[:, 1]  # the holding torque, inside the elbow's 100 N·m
    assert np.all(np.abs(tau) < 100.0) and np.ptp(tau) > 0.0
    t, _, v, _ = made.sample(1e-3)
    assert np.abs(v[:, 1]).max() == pytest.approx(6.0, abs=1e-9)
    assert (np.abs(v) <= [4.0 + 1e-9, 6.0 + 1e-9]).all()
    path = tmp_path / "plan.json"
    made.to_json(path)
    loaded = type(made).from_json(path)
    assert loaded.schedule == made.schedule
    np.testing.assert_array_equal(loaded.velocity_bounds.limits, [4.0, 6.0])
    np.testing.assert_allclose(loaded.torque(times), made.torque(times), rtol=1e-12)


@pytest.mark.parametrize(
    ("limits", "match"),
    [
        ([4.0, 0.0], "speeds > 0"),
        ([4.0, -1.0], "speeds > 0"),
        ([4.0, np.nan], "speeds > 0"),
        ([4.0], "expected 2 speeds"),
        ("fast", '"urdf"'),
    ],
)
def test_plan_rejects_bad_velocity_limits(limits, match):
    with pytest.raises(InvalidInputError, match=match):
        plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, velocity_limits=limits)


def test_plan_rejects_a_start_velocity_outside_the_velocity_limits():
    with pytest.raises(InvalidInputError, match="start_velocity"):
        plan(
            pendulum_robot(),
            PENDULUM_START,
            PENDULUM_GOAL,
            start_velocity=[5.0, 0.0],
            velocity_limits=[4.0, 6.0],
        )


def test_plan_needs_urdf_velocity_limits_when_asked_for_them(tmp_path):
    text = (R_THETA_URDF.parent / "double_pendulum.urdf").read_text()
    path = tmp_path / "no_speed.urdf"
    path.write_text(text.replace('velocity="20"', 'velocity="0"'))
    robot = Robot.from_urdf(path)
    with pytest.raises(InvalidInputError, match="no <limit velocity>"):
        plan(robot, PENDULUM_START, PENDULUM_GOAL, velocity_limits="urdf")


def test_the_limit_check_after_the_solve_is_inside_max_time(monkeypatch):
    """A 'solve' that returns a schedule of 1e6 s: sampling it for the limit check would
    take minutes; plan(max_time=0.5) returns within the budget plus 1 s, status
    time_limit (the limits were not checked: no success), not an exception."""
    import sys
    import time
    import types

    from lagbang import Schedule

    result = types.SimpleNamespace(
        schedule=Schedule([1, 1], [[3e5], [6e5]], 1e6),
        certificate=types.SimpleNamespace(ok=True, worst_violation=0.0, message="a stand-in"),
        terminal_error=np.zeros(4),
        status="certified",
        message="",
        success=True,
        iterations=0,
        wall_time=0.0,
        extremals=[],
        starts=1,
    )
    module = types.ModuleType("lagbang.search.minimum_time")
    module.minimum_time = lambda *args, **options: result  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "lagbang.search.minimum_time", module)
    started = time.perf_counter()
    made = plan(pendulum_robot(), PENDULUM_START, [0.1, 0.1], max_time=0.5)
    assert time.perf_counter() - started < 0.5 + 1.0
    assert made.status == "time_limit" and not made.success and not made.limits_checked
    assert "the joint limits were not checked" in made.message


# -- issue 23: honest results and typed errors ----------------------------------------
@needs_minimum_time
def test_limits_are_checked_on_an_attempt_that_misses_the_goal():
    """--goal-velocity 19 19: no start reaches it; the nearest attempt leaves the limits.
    The quick effort's first start is the joint-space guess, simulated at once; the global
    phase would first take up to a quarter of the 2 s (the test flaked under load)."""
    with pytest.warns(UserWarning, match="the nearest attempt violates"):
        made = plan(
            pendulum_robot(),
            [0.0, 0.0],
            [0.0, 0.0],
            goal_velocity=[19.0, 19.0],
            max_time=2.0,
            effort="quick",
        )
    assert made.solver.status == made.status == "unreachable"
    assert made.limits_checked and made.limit_violations
    assert not made.success


@needs_minimum_time
def test_a_goal_equal_to_the_start_is_a_plan_of_zero_duration():
    made = plan(pendulum_robot(), PENDULUM_START, PENDULUM_START)
    assert (made.status, made.success, made.final_time) == ("at_target", True, 0.0)
    assert made.certificate is None and made.limits_checked and not made.limit_violations
    np.testing.assert_array_equal(made.terminal_error, np.zeros(4))
    assert [times.size for times in made.switch_times.values()] == [0, 0]
    times, q, v, tau = made.sample(0.01)
    np.testing.assert_array_equal(times, [0.0])
    np.testing.assert_array_equal(np.hstack((q, v)), [np.zeros(4)])
    assert tau.shape == (1, 2)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"limit_tol": np.nan}, "limit_tol: must be a finite number >= 0"),
        ({"limit_tol": -1e-9}, "limit_tol: must be a finite number >= 0"),
        ({"limit_samples": np.nan}, "limit_samples: must be an integer >= 2"),
        ({"limit_samples": 100.5}, "limit_samples: must be an integer >= 2"),
        ({"max_time": "5"}, "max_time: must be a finite number > 0 s, got '5'"),
        ({"rtol": np.nan}, "rtol: must be a finite number > 0"),
        ({"max_switches": 0}, "max_switches: must be an integer >= 1"),
        ({"maxiters": 10}, r"solver_options: unknown option\(s\) \['maxiters'\]"),
    ],
)
def test_plan_refuses_bad_options_before_solving(options, match):
    with pytest.raises(InvalidInputError, match=match):
        plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, **options)


@pytest.mark.parametrize("t", [np.nan, -1e-9, 1.0, [0.0, np.inf], "0.1"])
def test_torque_refuses_times_outside_the_motion_as_state_does(pendulum_plan, t):
    with pytest.raises(InvalidInputError, match=r"^t: "):
        pendulum_plan.torque(t)
    with pytest.raises(InvalidInputError, match=r"^t: "):
        pendulum_plan.state(t)


def test_a_position_just_outside_a_limit_says_by_how_much():
    """180.0000001deg: the value and the bound must not print alike."""
    goal = [np.deg2rad(180.0000001), 0.0]
    with pytest.raises(InvalidInputError, match=r"= 3.1415926553\d* rad is 1.75e-09 rad above"):
        plan(pendulum_robot(), PENDULUM_START, goal)


def test_plan_refuses_what_is_not_a_robot():
    with pytest.raises(InvalidInputError, match="robot: must be a lagbang.Robot"):
        plan("robots/double_pendulum.urdf", PENDULUM_START, PENDULUM_GOAL)  # type: ignore[arg-type]


@needs_minimum_time
def test_a_goal_equal_to_the_start_takes_zero_seconds_with_velocity_limits_too():
    made = plan(pendulum_robot(), PENDULUM_START, PENDULUM_START, velocity_limits="urdf")
    assert (made.status, made.success, made.final_time) == ("at_target", True, 0.0)


def test_check_limits_reports_holding_torques_beyond_the_torque_limits():
    robot = pendulum_robot()  # 350 and 100 N·m
    times = np.linspace(0.0, 1.0, 5)
    states = np.zeros((5, 4))
    torques = np.array([[0, 50], [0, 99], [0, 120], [0, 101], [-360, 0]], dtype=float)
    found = check_limits(robot, times, states, torques=torques)
    assert [(v.joint, v.kind, v.time, v.value, v.bound) for v in found] == [
        ("joint2", "torque", 0.5, 120.0, 100.0),
        ("joint1", "torque", 1.0, -360.0, -350.0),
    ]
    assert "holding torque 120 N·m beyond limit 100 N·m" in found[0].describe("rad")


# -- issue 19: bounded time -----------------------------------------------------------
@pytest.mark.slow
def test_the_default_budget_query_returns_within_its_budget():
    """The double pendulum, [1.838, 1.165] -> [-1.312, 1.803] rad rest to rest with
    gravity: no result after 8 minutes without a budget. With max_time=5 s, plan
    returns within 10 % of it, with a result (not an exception) that says what it is."""
    import time

    started = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        made = plan(pendulum_robot(), [1.838, 1.165], [-1.312, 1.803], max_time=5.0)
    elapsed = time.perf_counter() - started
    assert elapsed < 5.0 * 1.1, elapsed
    assert made.status in ("certified", "not_certified", "unreachable", "time_limit")
    assert made.success == (made.status == "certified")


@pytest.mark.parametrize("budget", [0.0, -1.0, float("nan"), "60"])
def test_a_budget_that_is_no_duration_is_refused(budget):
    with pytest.raises(InvalidInputError, match="max_time"):
        plan(pendulum_robot(), PENDULUM_START, [0.1, 0.1], max_time=budget)
    with pytest.raises(InvalidInputError, match="max_time"):
        plan(pendulum_robot(), PENDULUM_START, [0.1, 0.1], velocity_limits="urdf", max_time=budget)
