"""The robot fingerprint: the same dynamics give the same hash, any other inertia another."""

from __future__ import annotations

import pytest

from lagbang import Robot
from lagbang.robot.fingerprint import robot_fingerprint
from tests.plans import DOUBLE_PENDULUM_URDF, R_THETA_URDF


def _variant(tmp_path, old: str, new: str) -> Robot:
    text = DOUBLE_PENDULUM_URDF.read_text()
    assert old in text
    path = tmp_path / "variant.urdf"
    path.write_text(text.replace(old, new))
    return Robot.from_urdf(path)


def test_the_same_dynamics_give_the_same_fingerprint(tmp_path):
    pendulum = robot_fingerprint(Robot.from_urdf(DOUBLE_PENDULUM_URDF))
    assert pendulum.startswith("sha256:") and len(pendulum) == 7 + 64
    assert robot_fingerprint(Robot.from_urdf(DOUBLE_PENDULUM_URDF)) == pendulum
    # options stored in plan files as fields of their own do not enter it
    other = Robot.from_urdf(DOUBLE_PENDULUM_URDF, gravity=1.0, torque_limits=5.0)
    assert robot_fingerprint(other) == pendulum
    # nor do comments, names of links, visuals or limits
    assert robot_fingerprint(_variant(tmp_path, "<robot name=", "<!-- x --><robot name=")) == (
        pendulum
    )
    assert robot_fingerprint(_variant(tmp_path, '"link2"', '"forearm"')) == pendulum
    assert robot_fingerprint(_variant(tmp_path, 'velocity="20"', 'velocity="5"')) == pendulum


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ('<mass value="50"/>', '<mass value="40"/>'),
        ('ixx="0.05"', 'ixx="0.06"'),
        ('<origin xyz="0.5 0 0" rpy="0 0 0"/>', '<origin xyz="0.6 0 0" rpy="0 0 0"/>'),
        ('<axis xyz="0 -1 0"/>', '<axis xyz="0 1 0"/>'),
    ],
    ids=["mass", "inertia", "length", "axis"],
)
def test_other_dynamics_give_another_fingerprint(tmp_path, old, new):
    pendulum = robot_fingerprint(Robot.from_urdf(DOUBLE_PENDULUM_URDF))
    assert robot_fingerprint(_variant(tmp_path, old, new)) != pendulum


def test_another_robot_has_another_fingerprint():
    assert robot_fingerprint(Robot.from_urdf(R_THETA_URDF)) != robot_fingerprint(
        Robot.from_urdf(DOUBLE_PENDULUM_URDF)
    )
