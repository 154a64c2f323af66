"""Tests of the compiled arc integrator (lagbang._flow via lagbang._arc_flow) against Python."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from lagbang import Robot
from lagbang._arc_flow import arc_flow

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
NAMES = ["double_pendulum", "r_theta", "ur5", "panda", "double_pendulum_continuous"]


@pytest.fixture(scope="module")
def robots() -> dict[str, Robot]:
    return {
        "double_pendulum": Robot.from_urdf(ROBOTS_DIR / "double_pendulum.urdf"),
        "r_theta": Robot.from_urdf(ROBOTS_DIR / "r_theta.urdf"),
        "ur5": Robot.from_example_robot_data("ur5"),
        "panda": Robot.from_example_robot_data("panda"),
        "double_pendulum_continuous": Robot.from_example_robot_data(
            "double_pendulum_continuous", torque_limits=5.0
        ),
    }


def random_arc(robot: Robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A state inside the joint limits (r > 0.5 m for r_theta) and a control inside the bounds."""
    lo = np.maximum(robot.position_lower, -np.pi)
    hi = np.minimum(robot.position_upper, np.pi)
    q = lo + (hi - lo) * rng.uniform(0.1, 0.9, robot.n_joints)
    if robot.name == "r_theta":
        q[0] = rng.uniform(0.5, 1.5)
    v = rng.uniform(-1.5, 1.5, robot.n_joints)
    u = rng.uniform(robot.lower, robot.upper)
    return np.concatenate([q, v]), u


@pytest.mark.parametrize("name", NAMES)
def test_rebuilt_model_reproduces_pinocchio(robots: dict[str, Robot], name: str) -> None:
    robot = robots[name]
    model, data = robot.model, robot.model.createData()
    flow = arc_flow(model)
    assert (flow.nq, flow.nv) == (model.nq, model.nv)
    rng = np.random.default_rng(1)
    for _ in range(5):
        x, u = random_arc(robot, rng)
        q, v, tau = x[: robot.n_joints], x[robot.n_joints :], robot._torque(u).copy()
        q_pin = robot.configuration(q)
        ddq = pin.aba(model, data, q_pin, v, tau).copy()
        ddq_dq, ddq_dv, _ = (
            a.copy() for a in pin.computeABADerivatives(model, data, q_pin, v, tau)
        )
        scale = 1e-12 * max(1.0, np.abs(ddq_dq).max(), np.abs(ddq_dv).max())
        np.testing.assert_allclose(
            flow.acceleration(q, v, tau), ddq, rtol=0, atol=1e-12 * max(1.0, np.abs(ddq).max())
        )
        compiled_dq, compiled_dv = flow.acceleration_derivatives(q, v, tau)
        np.testing.assert_allclose(compiled_dq, ddq_dq, rtol=0, atol=scale)
        np.testing.assert_allclose(compiled_dv, ddq_dv, rtol=0, atol=scale)
