"""Plan files: exact JSON round trip, CSV re-simulated independently, ROS messages, atomicity."""

from __future__ import annotations

import csv
import json

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from lagbang import InvalidInputError, Robot
from lagbang.plans import Plan
from lagbang.plans import files as export_module
from lagbang.plans.files import FORMAT, csv_header
from lagbang.plans.motion import plan_from_dict
from lagbang.robot.fingerprint import robot_fingerprint
from tests.plans import R_THETA_URDF, pendulum_robot, solved_plan


@pytest.fixture(scope="module")
def pendulum_plan():
    return solved_plan()


def _same_floats(a, b):
    """Bitwise equality of float arrays (also distinguishes -0.0 from 0.0)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


# -- JSON ---------------------------------------------------------------------
def test_json_round_trip_is_exact(pendulum_plan, tmp_path):
    """What the file stores reads back bit for bit; what it claims is recomputed, and
    re-writing a loaded plan is a fixed point."""
    path = tmp_path / "plan.json"
    pendulum_plan.to_json(path)
    loaded = Plan.from_json(path)
    for name in ("start", "goal"):
        assert _same_floats(getattr(loaded, name), getattr(pendulum_plan, name)), name
    assert loaded.schedule == pendulum_plan.schedule
    assert loaded.final_time == pendulum_plan.final_time
    assert loaded.solver == pendulum_plan.solver
    assert loaded.limit_violations == pendulum_plan.limit_violations
    np.testing.assert_allclose(loaded.terminal_error, pendulum_plan.terminal_error, atol=1e-10)
    assert loaded.certificate.ok and loaded.status == "certified" and loaded.success
    assert loaded.check.claimed_status == pendulum_plan.status
    robot, original = loaded.robot, pendulum_plan.robot
    assert robot.joint_names == original.joint_names
    assert robot.actuated_joint_names == original.actuated_joint_names
    assert robot.urdf_path == original.urdf_path
    for name in ("lower", "upper", "position_lower", "position_upper", "velocity_limit"):
        assert _same_floats(getattr(robot, name), getattr(original, name)), name
    assert _same_floats(robot.model.gravity.linear, original.model.gravity.linear)
    again, twice = tmp_path / "again.json", tmp_path / "twice.json"
    loaded.to_json(again)
    Plan.from_json(again).to_json(twice)
    assert twice.read_text() == again.read_text()


def test_json_holds_the_documented_fields(pendulum_plan, tmp_path):
    path = tmp_path / "plan.json"
    pendulum_plan.to_json(path)
    data = json.loads(path.read_text())
    assert data["format"] == FORMAT == "lagbang.plan/3"
    assert data["robot"]["fingerprint"] == robot_fingerprint(pendulum_plan.robot)
    assert data["robot"]["name"] == "double_pendulum" and data["robot"]["source"] == "urdf"
    assert data["robot"]["gravity"] == [0.0, 0.0, -9.81]
    assert [joint["name"] for joint in data["joints"]] == ["joint1", "joint2"]
    assert data["controls"][0] == {
        "joint": "joint1",
        "lower": -350.0,
        "upper": 350.0,
        "initial": -1,
        "switch_times": [float(t) for t in pendulum_plan.switch_times["joint1"]],
        "kinds": ["-", "+"],
    }
    assert data["velocity_limits"] is None
    assert data["final_time"] == pendulum_plan.final_time
    assert set(data["certificate"]) == {"ok", "worst_violation", "message"}
    assert data["start"] == {"q": [0.0, 0.0], "v": [0.0, 0.0]}


def test_format_1_files_are_still_read(pendulum_plan, tmp_path):
    """A lagbang.plan/1 file (no arc kinds, no velocity limits) reads as the same plan."""
    data = export_module.plan_to_dict(pendulum_plan)
    data["format"] = "lagbang.plan/1"
    del data["velocity_limits"]
    for control in data["controls"]:
        del control["kinds"]
    loaded = plan_from_dict(data)
    assert loaded.schedule == pendulum_plan.schedule and loaded.velocity_bounds is None


def test_json_of_an_example_robot_rebuilds_it_by_name(tmp_path):
    robot = Robot.from_example_robot_data("double_pendulum", torque_limits=[50.0, 20.0])
    made = solved_plan(pendulum_robot())
    object.__setattr__(made, "robot", robot)  # only the robot description is exercised
    path = tmp_path / "plan.json"
    made.to_json(path)
    assert json.loads(path.read_text())["robot"]["source"] == "example-robot-data"
    loaded = Plan.from_json(path)
    assert loaded.robot.name == "double_pendulum"
    np.testing.assert_array_equal(loaded.robot.upper, [50.0, 20.0])


def test_from_json_rejects_other_files(tmp_path, pendulum_plan):
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    with pytest.raises(InvalidInputError, match="is not valid JSON"):
        Plan.from_json(path)
    path.write_text('{"format": "other/2"}')
    with pytest.raises(InvalidInputError, match=r"'format' must be one of \['lagbang.plan/1'"):
        Plan.from_json(path)
    data = export_module.plan_to_dict(pendulum_plan)
    del data["controls"]
    with pytest.raises(InvalidInputError, match="field 'controls' is missing"):
        plan_from_dict(data)


def test_from_json_rejects_a_robot_with_other_joints(tmp_path, pendulum_plan):
    path = tmp_path / "plan.json"
    pendulum_plan.to_json(path)
    with pytest.raises(InvalidInputError, match="pass the robot the plan was made for"):
        Plan.from_json(path, robot=Robot.from_urdf(R_THETA_URDF))


# -- atomic writes ----------------------------------------------------------------
def test_failed_json_write_leaves_the_old_file(pendulum_plan, tmp_path, monkeypatch):
    path = tmp_path / "plan.json"
    path.write_text("old content")
    real = export_module.plan_to_dict

    def unserialisable_tail(plan):
        return {**real(plan), "zzz": object()}  # json.dump fails after writing the rest

    monkeypatch.setattr(export_module, "plan_to_dict", unserialisable_tail)
    with pytest.raises(TypeError, match="not JSON serializable"):
        pendulum_plan.to_json(path)
    assert path.read_text() == "old content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


def test_failed_csv_write_leaves_no_file(pendulum_plan, tmp_path, monkeypatch):
    real = export_module._csv_lines

    def fail_midway(plan, dt):
        for k, line in enumerate(real(plan, dt)):
            if k == 50:
                raise RuntimeError("disk on fire")
            yield line

    monkeypatch.setattr(export_module, "_csv_lines", fail_midway)
    with pytest.raises(RuntimeError, match="disk on fire"):
        pendulum_plan.to_csv(tmp_path / "plan.csv", 0.001)
    assert list(tmp_path.iterdir()) == []


def test_write_into_a_missing_directory_says_so(pendulum_plan, tmp_path):
    with pytest.raises(InvalidInputError, match="does not exist; create it first"):
        pendulum_plan.to_json(tmp_path / "nowhere" / "plan.json")


# -- CSV ----------------------------------------------------------------------
def _aba_rhs(model, data, tau):
    def rhs(_t, x):
        n = model.nv
        return np.concatenate((x[n:], pin.aba(model, data, x[:n], x[n:], tau)))

    return rhs


def test_csv_torques_drive_an_independent_integration_to_the_goal(pendulum_plan, tmp_path):
    path = tmp_path / "plan.csv"
    pendulum_plan.to_csv(path, 0.001)
    with path.open(newline="") as stream:
        rows = list(csv.reader(stream))
    assert rows[0] == csv_header(pendulum_plan.robot)
    assert rows[0] == [
        "t",
        "q_joint1",
        "q_joint2",
        "v_joint1",
        "v_joint2",
        "tau_joint1",
        "tau_joint2",
    ]
    table = np.array(rows[1:], dtype=float)
    t, tau = table[:, 0], table[:, 5:7]
    assert t[0] == 0.0 and t[-1] == pendulum_plan.final_time
    # arcs from the plan's switch times; on each, the CSV torque must be constant
    model = pendulum_plan.robot.model
    data = model.createData()
    nodes = np.unique(np.concatenate([[0.0], *pendulum_plan.schedule.switch_times, [t[-1]]]))
    x = table[0, 1:5]
    for start, end in zip(nodes[:-1], nodes[1:]):
        inside = tau[(t >= start) & (t < end)]
        assert len(np.unique(inside, axis=0)) == 1, (start, end)
        solution = solve_ivp(
            _aba_rhs(model, data, inside[0]),
            (start, end),
            x,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
        )
        x = solution.y[:, -1]
    np.testing.assert_allclose(x, pendulum_plan.goal, atol=1e-6)
    # the sampled states in the CSV agree with the plan
    np.testing.assert_allclose(table[:, 1:5], pendulum_plan.state(t), atol=1e-12)


# -- ROS ----------------------------------------------------------------------
def test_joint_trajectory_matches_the_ros_message_layout(pendulum_plan):
    message = pendulum_plan.to_joint_trajectory(0.01, frame_id="world")
    assert message["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": "world"}
    assert message["joint_names"] == ["joint1", "joint2"]
    points = message["points"]
    assert len(points) == int(np.ceil(pendulum_plan.final_time / 0.01)) + 1
    first, last = points[0], points[-1]
    assert set(first) == {"positions", "velocities", "accelerations", "effort", "time_from_start"}
    assert first["time_from_start"] == {"sec": 0, "nanosec": 0}
    assert points[1]["time_from_start"] == {"sec": 0, "nanosec": 10_000_000}
    assert last["time_from_start"]["sec"] == 0
    assert last["time_from_start"]["nanosec"] == round(pendulum_plan.final_time * 1e9)
    assert first["effort"] == [-350.0, 100.0]
    np.testing.assert_allclose(last["positions"], pendulum_plan.goal[:2], atol=1e-8)
    np.testing.assert_allclose(last["velocities"], [0.0, 0.0], atol=1e-8)
    # accelerations are the dynamics under the point's torque
    robot = pendulum_plan.robot
    x = np.array(first["positions"] + first["velocities"])
    np.testing.assert_allclose(
        first["accelerations"], robot.dynamics(x, np.array([-350.0, 100.0]))[2:], atol=1e-12
    )
    json.dumps(message)  # plain JSON types only


def test_duration_carries_nanoseconds_into_seconds():
    assert export_module._duration(1.9999999999) == {"sec": 2, "nanosec": 0}
    assert export_module._duration(2.5) == {"sec": 2, "nanosec": 500_000_000}


# -- issue 23: a plan of zero duration (goal = start) exports like any other ----------------
def test_a_zero_duration_plan_round_trips_and_samples_one_row(tmp_path):
    from lagbang import plan

    stay = plan(pendulum_robot(), [0.1, -0.2], [0.1, -0.2])
    assert stay.final_time == 0.0
    stay.to_json(tmp_path / "stay.json")
    loaded = Plan.from_json(tmp_path / "stay.json")
    assert (loaded.final_time, loaded.status, loaded.success) == (0.0, "at_target", True)
    stay.to_csv(tmp_path / "stay.csv", 0.01)
    with open(tmp_path / "stay.csv", newline="") as stream:
        rows = list(csv.reader(stream))
    assert len(rows) == 2
    np.testing.assert_array_equal([float(v) for v in rows[1][:5]], [0.0, 0.1, -0.2, 0.0, 0.0])
    points = stay.to_joint_trajectory(0.01)["points"]
    assert len(points) == 1 and points[0]["time_from_start"] == {"sec": 0, "nanosec": 0}
