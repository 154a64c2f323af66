"""Plan files are evidence: a tampered plan re-simulates to its real terminal error.

Each tampering of the issue-23 fuzzing run is its own test: the loaded plan is
not certified, and its terminal error is the one an independent integration
(``tests/resimulate.py``, SciPy's RK45) gives for the tampered file.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

import lagbang
from lagbang import Plan, PlanFileError, Robot
from lagbang.plans import recheck as recheck_module
from lagbang.plans.check import CheckStatus
from tests.plans import (
    DOUBLE_PENDULUM_URDF,
    PENDULUM_GOAL,
    PENDULUM_START,
    pendulum_robot,
    solved_plan,
)
from tests.resimulate import resimulate


@pytest.fixture(scope="module")
def plan_file(tmp_path_factory) -> dict:
    """The Ex. 5.4 plan, made on a copy of the URDF that tests may swap, as a dict."""
    folder = tmp_path_factory.mktemp("recheck")
    urdf = folder / "double_pendulum.urdf"
    urdf.write_text(DOUBLE_PENDULUM_URDF.read_text())
    path = folder / "plan.json"
    solved_plan(Robot.from_urdf(urdf)).to_json(path)
    return json.loads(path.read_text())


def load(data: dict, tmp_path: Path, **options) -> Plan:
    path = tmp_path / "tampered.json"
    path.write_text(json.dumps(data))
    return Plan.from_json(path, **options)


def independent_error(plan: Plan) -> np.ndarray:
    """X(t_f) - X_d of ``plan``'s (file) schedule from its start, by solve_ivp."""
    return resimulate(plan.robot, plan.start, plan.schedule) - plan.goal


def assert_goal_missed(plan: Plan, at_least: float) -> None:
    """Not certified, not a success, and the recomputed error is the real one."""
    assert plan.status == "goal_missed" and not plan.success, plan.message
    assert plan.check.status is CheckStatus.GOAL_MISSED and plan.certificate is None
    assert plan.check.claimed_status == "converged"  # what the file said
    np.testing.assert_allclose(plan.terminal_error, independent_error(plan), atol=1e-6)
    assert plan.check.goal_error == np.max(np.abs(plan.terminal_error)) >= at_least
    assert "the schedule ends" in plan.message and "plan the motion again" in plan.message


def copy(data: dict) -> dict:
    return json.loads(json.dumps(data))


# -- a genuine file ---------------------------------------------------------------------
def test_a_genuine_plan_is_certified_after_re_checking(plan_file, tmp_path):
    loaded = load(plan_file, tmp_path)
    assert loaded.status == "certified" and loaded.success
    assert loaded.check.robot_differences == () and loaded.check.fingerprint_checked
    assert loaded.certificate.ok  # re-checked with lagbang.certify, not the file's
    assert loaded.check.goal_error < 1e-9
    assert "re-checked" in loaded.message


def older(data: dict, version: str) -> dict:
    """``data`` as a file of an earlier ``version``: /2 has no fingerprint, /1 neither
    arc kinds nor velocity limits."""
    data = copy(data)
    data["format"] = f"lagbang.plan/{version}"
    del data["robot"]["fingerprint"]
    if version == "1":
        del data["velocity_limits"]
        for control in data["controls"]:
            del control["kinds"]
    return data


@pytest.mark.parametrize("version", ["1", "2"])
def test_an_older_file_without_fingerprint_is_decided_by_re_simulation(
    plan_file, tmp_path, version
):
    data = older(plan_file, version)
    loaded = load(data, tmp_path)
    assert loaded.status == "certified" and not loaded.check.fingerprint_checked
    assert f"a lagbang.plan/{version} file has no robot fingerprint" in loaded.message
    data["final_time"] *= 2
    assert load(data, tmp_path).status == "goal_missed"


# -- each tampering -------------------------------------------------------------------------
def test_doubled_final_time(plan_file, tmp_path):
    data = copy(plan_file)
    data["final_time"] *= 2
    assert_goal_missed(load(data, tmp_path), at_least=1.0)


def test_moved_switch(plan_file, tmp_path):
    data = copy(plan_file)
    data["controls"][1]["switch_times"][0] += 0.05
    assert_goal_missed(load(data, tmp_path), at_least=0.1)


def test_removed_switch(plan_file, tmp_path):
    data = copy(plan_file)
    del data["controls"][1]["switch_times"][0]
    del data["controls"][1]["kinds"][-1]  # bang-bang kinds alternate
    loaded = load(data, tmp_path)
    assert loaded.schedule.switch_counts == (1, 1)
    assert_goal_missed(loaded, at_least=0.1)


def flip_initial_sign(data: dict, j: int) -> None:
    """Control ``j`` starts at its other bound, and every arc flips with it."""
    control = data["controls"][j]
    control["initial"] *= -1
    control["kinds"] = [{"+": "-", "-": "+"}[kind] for kind in control["kinds"]]


def test_flipped_initial_sign(plan_file, tmp_path):
    data = copy(plan_file)
    flip_initial_sign(data, 0)
    assert_goal_missed(load(data, tmp_path), at_least=1.0)


def test_a_sign_flipped_without_its_arcs_is_a_malformed_file(plan_file, tmp_path):
    data = copy(plan_file)
    data["controls"][0]["initial"] *= -1
    with pytest.raises(PlanFileError, match="'controls' do not make a schedule"):
        load(data, tmp_path)


def test_changed_start(plan_file, tmp_path):
    data = copy(plan_file)
    data["start"]["q"][0] = 0.2
    assert_goal_missed(load(data, tmp_path), at_least=0.1)


def test_changed_goal(plan_file, tmp_path):
    data = copy(plan_file)
    data["goal"]["q"][1] = 1.0
    assert_goal_missed(load(data, tmp_path), at_least=1.0)


def test_changed_gravity(plan_file, tmp_path):
    data = copy(plan_file)
    data["robot"]["gravity"] = [0.0, 0.0, -1.62]  # the Moon
    loaded = load(data, tmp_path)
    np.testing.assert_array_equal(loaded.robot.model.gravity.linear, [0.0, 0.0, -1.62])
    assert_goal_missed(loaded, at_least=1e-3)


def test_changed_torque_limits(plan_file, tmp_path):
    data = copy(plan_file)
    data["robot"]["torque_lower"] = [-300.0, -100.0]
    data["robot"]["torque_upper"] = [300.0, 100.0]
    data["controls"][0]["lower"], data["controls"][0]["upper"] = -300.0, 300.0
    loaded = load(data, tmp_path)
    np.testing.assert_array_equal(loaded.robot.upper, [300.0, 100.0])
    assert_goal_missed(loaded, at_least=1e-2)


def _swap_urdf(data: dict, tmp_path: Path, old: str, new: str) -> None:
    """Rewrite the URDF the plan names with ``old`` replaced by ``new``."""
    swapped = tmp_path / "double_pendulum.urdf"
    text = Path(data["robot"]["urdf"]).read_text()
    assert old in text
    swapped.write_text(text.replace(old, new))
    data["robot"]["urdf"] = str(swapped)


def test_swapped_urdf_with_the_same_joint_names(plan_file, tmp_path):
    """Another robot (lighter links) under the same joint names."""
    data = copy(plan_file)
    _swap_urdf(data, tmp_path, '<mass value="50"/>', '<mass value="40"/>')
    loaded = load(data, tmp_path)
    assert_goal_missed(loaded, at_least=1e-2)
    assert loaded.check.robot_differences[0].startswith("its dynamics")
    assert "differs from the one the plan was made for" in loaded.message


def test_swapped_urdf_of_a_file_without_fingerprint_is_caught_by_re_simulation(
    plan_file, tmp_path
):
    data = older(plan_file, "2")
    _swap_urdf(data, tmp_path, '<mass value="50"/>', '<mass value="40"/>')
    loaded = load(data, tmp_path)
    assert_goal_missed(loaded, at_least=1e-2)
    assert loaded.check.robot_differences == ()


def test_a_changed_robot_that_still_reaches_the_goal_is_not_certified(plan_file, tmp_path):
    """ixx of link 1 does not enter the planar dynamics: same trajectory, other robot."""
    data = copy(plan_file)
    _swap_urdf(data, tmp_path, 'ixx="0.05"', 'ixx="0.06"')
    loaded = load(data, tmp_path)
    assert loaded.status == "robot_changed" and not loaded.success
    assert loaded.check.goal_error < 1e-9
    assert "plan the motion again for this robot" in loaded.message


def test_a_changed_velocity_limit_is_a_changed_robot(plan_file, tmp_path):
    data = copy(plan_file)
    _swap_urdf(data, tmp_path, 'velocity="20"', 'velocity="25"')
    loaded = load(data, tmp_path)
    assert loaded.status == "robot_changed"
    assert "joint 'joint1'" in loaded.check.robot_differences[0]


def test_a_given_robot_with_other_torque_limits(plan_file, tmp_path):
    robot = Robot.from_urdf(DOUBLE_PENDULUM_URDF, torque_limits=[300.0, 100.0])
    loaded = load(plan_file, tmp_path, robot=robot)
    assert_goal_missed(loaded, at_least=1e-2)
    assert any(item.startswith("torque_upper") for item in loaded.check.robot_differences)


def test_a_diverging_schedule_is_a_missed_goal(plan_file, tmp_path, monkeypatch):
    def diverge(*args, **kwargs):
        raise FloatingPointError("integration failed over an interval of 9999 s")

    monkeypatch.setattr(recheck_module, "simulate", diverge)
    loaded = load(plan_file, tmp_path)
    assert loaded.status == "goal_missed" and loaded.certificate is None
    assert np.all(np.isinf(loaded.terminal_error)) and loaded.limit_violations == []
    assert "re-simulating it failed: integration failed" in loaded.message


def test_a_huge_final_time_is_re_checked_within_max_time(plan_file, tmp_path):
    """t_f = 1e4 s: re-simulating it takes the integrator half a minute to give up."""
    data = copy(plan_file)
    data["final_time"] = 1e4
    started = time.monotonic()
    loaded = load(data, tmp_path, max_time=0.5)
    assert time.monotonic() - started < 0.5 + 3.0  # loading the robot is outside it
    assert loaded.status == "time_limit" and not loaded.success
    assert loaded.certificate is None and np.all(np.isinf(loaded.terminal_error))
    assert "give it more time (max_time=..." in loaded.message


def test_a_schedule_within_a_loose_goal_tol_that_is_no_extremal(plan_file, tmp_path):
    """With goal_tol = 1 an added pair of switches "reaches" the goal, but five
    switches over-determine the multipliers of a 4-state extremal."""
    data = copy(plan_file)
    data["controls"][0]["switch_times"] += [0.3, 0.301]
    data["controls"][0]["kinds"] += ["-", "+"]
    loaded = load(data, tmp_path, goal_tol=1.0)
    assert 1e-3 < loaded.check.goal_error < 1.0 and loaded.check.goal_tol == 1.0
    assert loaded.status == "not_certified" and not loaded.success
    assert "the re-checked certificate fails" in loaded.message


# -- plans that hold speed limits ----------------------------------------------------------------
@pytest.fixture(scope="module")
def speed_limited_file(tmp_path_factory) -> dict:
    """The Ex. 5.4 motion holding |v| <= (4, 6) rad/s (joint 2 rides its limit)."""
    made = lagbang.plan(pendulum_robot(), PENDULUM_START, PENDULUM_GOAL, velocity_limits=[4, 6])
    assert made.status == "certified" and made.schedule.holds, made.message
    path = tmp_path_factory.mktemp("speed") / "plan.json"
    made.to_json(path)
    return json.loads(path.read_text())


def test_a_plan_holding_speed_limits_is_re_certified_on_its_held_arcs(
    speed_limited_file, tmp_path
):
    loaded = load(speed_limited_file, tmp_path)
    assert loaded.status == "certified" and loaded.success, loaded.message
    np.testing.assert_array_equal(loaded.velocity_bounds.limits, [4.0, 6.0])
    assert loaded.check.goal_error < 1e-6 and loaded.certificate.ok
    assert type(loaded.certificate).__name__ == "BoundedCertificate"


def test_a_changed_speed_limit_of_a_plan_that_holds_it(speed_limited_file, tmp_path):
    data = copy(speed_limited_file)
    data["velocity_limits"] = [4.0, 5.0]
    loaded = load(data, tmp_path)
    # the held arc keeps the speed it entered with (6 rad/s): the goal is still
    # reached, but the trajectory breaks the new limit and the certificate fails
    assert loaded.status == "limit_violation" and not loaded.success
    assert loaded.check.status == "not_certified" and loaded.check.goal_error < 1e-6
    assert "joint 'joint2' speed 6 rad/s > limit 5 rad/s" in loaded.message
    assert loaded.check.claimed_status == "certified"
