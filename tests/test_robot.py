"""Tests of lagbang.robot: URDF loading, thesis dynamics, analytic derivatives, errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from lagbang import InvalidInputError, Robot, RobotModelError
from lagbang.robot import EXAMPLE_ROBOTS

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
DOUBLE_PENDULUM_URDF = ROBOTS_DIR / "double_pendulum.urdf"
R_THETA_URDF = ROBOTS_DIR / "r_theta.urdf"

# Example 5.4 parameters
L1 = L2 = 0.5
M1, M2 = 50.0, 30.0
I1, I2 = 5.0, 3.0


def thesis_double_pendulum(q: np.ndarray, v: np.ndarray, g: float) -> tuple:
    """M and H of eq. (5.6), H on the left-hand side (NOTES.md): M q'' + H = u."""
    c1, c2, s2, c12 = np.cos(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[0] + q[1])
    m11 = I1 + I2 + 0.25 * (M1 * L1**2 + M2 * L2**2) + M2 * L1**2 + M2 * L1 * L2 * c2
    m12 = I2 + 0.25 * M2 * L2**2 + 0.5 * M2 * L1 * L2 * c2
    m22 = I2 + 0.25 * M2 * L2**2
    h1 = (
        -M2 * L1 * L2 * s2 * (0.5 * v[1] ** 2 + v[0] * v[1])
        + (0.5 * M2 * L2 * c12 + L1 * (0.5 * M1 + M2) * c1) * g
    )
    h2 = 0.5 * M2 * L2 * L1 * s2 * v[0] ** 2 + 0.5 * M2 * L2 * c12 * g
    return np.array([[m11, m12], [m12, m22]]), np.array([h1, h2])


def thesis_r_theta(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Right-hand side of eq. (5.4), state [r, r', theta, theta'], controls [u1, u2]."""
    x1, x2, _, x4 = x
    return np.array([x2, x1 * x4**2 + u[0], x4, -2.0 * x2 * x4 / x1 + u[1] / x1**2])


@pytest.fixture(scope="module")
def pendulum() -> Robot:
    return Robot.from_urdf(DOUBLE_PENDULUM_URDF)


@pytest.fixture(scope="module")
def r_theta() -> Robot:
    return Robot.from_urdf(R_THETA_URDF)


@pytest.fixture(scope="module")
def example_robots() -> dict[str, Robot]:
    return {
        "ur5": Robot.from_example_robot_data("ur5"),
        "panda": Robot.from_example_robot_data("panda"),
        "double_pendulum_continuous": Robot.from_example_robot_data(
            "double_pendulum_continuous", torque_limits=5.0
        ),
    }


def random_state(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    lo = np.maximum(robot.position_lower, -np.pi)
    hi = np.minimum(robot.position_upper, np.pi)
    q = lo + (hi - lo) * rng.uniform(0.1, 0.9, robot.n_joints)
    v = rng.uniform(-1.5, 1.5, robot.n_joints)
    return np.concatenate([q, v])


def symmetric(upper: np.ndarray) -> np.ndarray:
    return np.triu(upper) + np.triu(upper, 1).T


# -- the thesis robots ---------------------------------------------------------
@pytest.mark.parametrize("g", [9.81, 0.0])
def test_double_pendulum_urdf_matches_eq_5_6(g: float) -> None:
    robot = Robot.from_urdf(DOUBLE_PENDULUM_URDF, gravity=g)
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(54)
    for _ in range(20):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-5.0, 5.0, 2)
        mass, bias = thesis_double_pendulum(q, v, g)
        np.testing.assert_allclose(symmetric(pin.crba(model, data, q)), mass, rtol=0, atol=1e-10)
        np.testing.assert_allclose(pin.rnea(model, data, q, v, np.zeros(2)), bias, atol=1e-10)


def test_double_pendulum_description(pendulum: Robot) -> None:
    assert pendulum.joint_names == ["joint1", "joint2"]
    np.testing.assert_array_equal(pendulum.upper, [350.0, 100.0])
    np.testing.assert_array_equal(pendulum.lower, [-350.0, -100.0])
    np.testing.assert_array_equal(pendulum.velocity_limit, [20.0, 20.0])
    np.testing.assert_allclose(pendulum.position_upper, [np.pi, np.pi])
    np.testing.assert_array_equal(pendulum.model.gravity.linear, [0.0, 0.0, -9.81])
    assert pendulum.visual_model is not None and pendulum.visual_model.ngeoms > 0
    assert pendulum.n_states == 4 and pendulum.n_controls == 2


def test_r_theta_urdf_matches_eq_5_4(r_theta: Robot) -> None:
    # Robot state [theta, r, theta', r'], controls [torque u2, force u1].
    assert r_theta.joint_names == ["theta", "r"]
    to_robot = [2, 0, 3, 1]  # robot state[i] = thesis state[to_robot[i]]
    rng = np.random.default_rng(52)
    for _ in range(20):
        x = np.array([rng.uniform(0.2, 2.0), rng.normal(), rng.uniform(-3, 3), rng.normal()])
        u = rng.uniform(-1.0, 1.0, 2)
        xdot = r_theta.dynamics(x[to_robot], u[::-1])
        np.testing.assert_allclose(xdot, thesis_r_theta(x, u)[to_robot], rtol=0, atol=1e-10)
    np.testing.assert_array_equal(r_theta.upper, [1.0, 1.0])
    np.testing.assert_allclose(r_theta.position_lower[1], 0.2)


# -- analytic derivatives against finite differences -------------------------------
def central_difference(func, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    columns = []
    for k in range(x.size):
        dx = np.zeros_like(x)
        dx[k] = step
        columns.append((func(x + dx) - func(x - dx)) / (2 * step))
    return np.stack(columns, axis=-1)


def check_derivatives(robot: Robot, seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(3):
        x = random_state(robot, rng)
        u = rng.uniform(robot.lower, robot.upper)
        xdot, jac = robot.dynamics_and_jacobian(x, u)
        np.testing.assert_allclose(xdot, robot.dynamics(x, u), rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(jac, robot.state_jacobian(x, u))
        jac_fd = central_difference(lambda y, u=u: robot.dynamics(y, u), x)
        scale = np.abs(jac_fd).max()
        np.testing.assert_allclose(jac, jac_fd, rtol=1e-6, atol=1e-6 * scale)
        f_fd = central_difference(lambda w, x=x: robot.dynamics(x, w), u, step=1e-3)
        f = robot.input_matrix(x)
        np.testing.assert_allclose(f, f_fd, rtol=1e-6, atol=1e-6 * np.abs(f).max())
        np.testing.assert_allclose(robot.drift(x), robot.dynamics(x, np.zeros(u.size)))


def test_thesis_robot_derivatives(pendulum: Robot, r_theta: Robot) -> None:
    check_derivatives(pendulum, 1)
    check_derivatives(r_theta, 2)


@pytest.mark.parametrize("name", ["ur5", "panda", "double_pendulum_continuous"])
def test_example_robot_derivatives(example_robots: dict[str, Robot], name: str) -> None:
    check_derivatives(example_robots[name], 3)


def test_input_jacobian_is_derivative_of_input_matrix(pendulum: Robot) -> None:
    x = np.array([0.3, -1.1, 0.7, 0.2])
    fd = central_difference(pendulum.input_matrix, x)
    np.testing.assert_allclose(pendulum.input_jacobian(x), fd, atol=1e-6 * np.abs(fd).max())


def test_continuous_joints_use_angles(example_robots: dict[str, Robot]) -> None:
    robot = example_robots["double_pendulum_continuous"]
    assert robot.model.nq == 4 and robot.n_states == 4
    q = np.array([0.4, -2.5])
    q_pin = robot.configuration(q)
    np.testing.assert_allclose(q_pin, [np.cos(0.4), np.sin(0.4), np.cos(-2.5), np.sin(-2.5)])
    np.testing.assert_allclose(robot.state_from_configuration(q_pin), q, atol=1e-14)
    assert np.all(np.isinf(robot.position_lower)) and np.all(np.isinf(robot.position_upper))


def test_panda_fingers_are_locked(example_robots: dict[str, Robot]) -> None:
    panda = example_robots["panda"]
    assert panda.n_joints == 7
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    np.testing.assert_array_equal(panda.upper, [87.0] * 4 + [12.0] * 3)
    assert panda.visual_model is not None and panda.visual_model.ngeoms > 0


@pytest.mark.parametrize("name", ["ur3", "ur10", "double_pendulum_simple"])
def test_other_example_robots_load(name: str) -> None:
    robot = Robot.from_example_robot_data(name, torque_limits=10.0)
    assert robot.n_joints == (2 if "pendulum" in name else 6)
    assert robot.visual_model is not None


def test_example_robot_visual_meshes_resolve(example_robots: dict[str, Robot]) -> None:
    visual = example_robots["ur5"].visual_model
    assert visual is not None
    paths = [Path(obj.meshPath) for obj in visual.geometryObjects]
    assert paths and all(path.is_file() for path in paths)


# -- options -----------------------------------------------------------------
def test_gravity_options() -> None:
    def gravity(option) -> np.ndarray:
        return Robot.from_urdf(R_THETA_URDF, gravity=option).model.gravity.linear

    np.testing.assert_array_equal(gravity(None), [0.0, 0.0, -9.81])
    np.testing.assert_array_equal(gravity(1.62), [0.0, 0.0, -1.62])
    np.testing.assert_array_equal(gravity(0), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(gravity([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0])
    with pytest.raises(InvalidInputError, match="3-vector"):
        gravity(-9.81)
    with pytest.raises(InvalidInputError, match="expected 3 values"):
        gravity([0.0, -9.81])


def test_model_is_never_mutated() -> None:
    model = pin.buildModelFromUrdf(str(DOUBLE_PENDULUM_URDF))
    robot = Robot(model, gravity=0.0, torque_limits=[1.0, 2.0])
    np.testing.assert_array_equal(model.gravity.linear, [0.0, 0.0, -9.81])
    np.testing.assert_array_equal(model.effortLimit, [350.0, 100.0])
    returned = robot.model
    returned.gravity.linear = np.array([0.0, 0.0, -1.0])
    np.testing.assert_array_equal(robot.model.gravity.linear, [0.0, 0.0, 0.0])
    x = np.array([0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(robot.drift(x), 0.0, atol=1e-14)


def test_actuated_subset(pendulum: Robot) -> None:
    robot = Robot.from_urdf(DOUBLE_PENDULUM_URDF, actuated=["joint2"])
    assert robot.n_controls == 1 and robot.control_names == ["tau_joint2"]
    np.testing.assert_array_equal(robot.upper, [100.0])
    x = np.array([0.2, -0.5, 1.0, 0.3])
    np.testing.assert_allclose(robot.dynamics(x, np.array([40.0])),
                               pendulum.dynamics(x, np.array([0.0, 40.0])))  # fmt: skip
    np.testing.assert_allclose(robot.input_matrix(x), pendulum.input_matrix(x)[:, [1]])
    check_derivatives(robot, 4)
    with pytest.raises(InvalidInputError, match=r"joint1.*joint2.*elbow"):
        Robot.from_urdf(DOUBLE_PENDULUM_URDF, actuated=["elbow"])


def test_torque_limit_forms() -> None:
    def bounds(limits):
        robot = Robot.from_urdf(DOUBLE_PENDULUM_URDF, torque_limits=limits)
        return robot.lower.tolist(), robot.upper.tolist()

    assert bounds(10.0) == ([-10.0, -10.0], [10.0, 10.0])
    assert bounds([200, 50]) == ([-200.0, -50.0], [200.0, 50.0])
    assert bounds(([-1, -2], [3, 4])) == ([-1.0, -2.0], [3.0, 4.0])
    with pytest.raises(InvalidInputError, match="must be > 0"):
        bounds([200, 0])
    with pytest.raises(InvalidInputError, match="must be > 0"):
        bounds(-5.0)
    with pytest.raises(InvalidInputError, match="lower must be < upper"):
        bounds(([1, -2], [1, 4]))
    with pytest.raises(InvalidInputError, match="expected 2 values"):
        bounds([1, 2, 3])


# -- bad input -----------------------------------------------------------------
def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    return path


BODY = (
    '<link name="body"><inertial><mass value="1"/>'
    '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
)


def joint_urdf(kind: str, limit: str = "") -> str:
    return (
        f'<robot name="r"><link name="world"/>{BODY}<joint name="j" type="{kind}">'
        f'<parent link="world"/><child link="body"/><axis xyz="0 0 1"/>{limit}</joint></robot>'
    )


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(RobotModelError, match=r"does not exist; pass the path"):
        Robot.from_urdf(tmp_path / "nope.urdf")


def test_malformed_xml(tmp_path: Path) -> None:
    with pytest.raises(RobotModelError, match="not well-formed XML.*fix the XML"):
        Robot.from_urdf(write(tmp_path, '<robot name="r"><link name="a"></robot'))
    with pytest.raises(RobotModelError, match="root must be <robot>"):
        Robot.from_urdf(write(tmp_path, "<sdf/>"))


def test_unknown_example_robot_lists_names() -> None:
    with pytest.raises(RobotModelError, match="unknown example robot 'ur6'") as info:
        Robot.from_example_robot_data("ur6")
    for name in EXAMPLE_ROBOTS:
        assert name in str(info.value)


@pytest.mark.parametrize(("kind", "what"), [("floating", "floating base"), ("planar", "planar")])
def test_unsupported_joints(tmp_path: Path, kind: str, what: str) -> None:
    with pytest.raises(RobotModelError, match=f"'j' is a {what}.*fixed joint"):
        Robot.from_urdf(write(tmp_path, joint_urdf(kind)))


def test_joint_without_effort_limit(tmp_path: Path) -> None:
    path = write(tmp_path, joint_urdf("continuous"))
    with pytest.raises(RobotModelError, match=r"'j' \(effort=inf\).*pass torque_limits="):
        Robot.from_urdf(path)
    assert Robot.from_urdf(path, torque_limits=2.0).upper.tolist() == [2.0]
    with pytest.raises(RobotModelError, match=r"'joint1' \(effort=0.0\).*torque_limits="):
        Robot.from_example_robot_data("double_pendulum")


def test_unresolved_meshes_give_no_visual_model(tmp_path: Path) -> None:
    mesh = '<visual><geometry><mesh filename="package://nowhere/x.stl"/></geometry></visual>'
    text = joint_urdf("revolute", '<limit effort="1" lower="-1" upper="1" velocity="1"/>')
    robot = Robot.from_urdf(write(tmp_path, text.replace("</inertial>", "</inertial>" + mesh)))
    assert robot.visual_model is None
    assert robot.n_joints == 1


def test_time_scale_is_the_slowest_joints_double_integrator_time():
    """One joint moving: 2 sqrt(|dq| / a) with a = (M^-1)_jj (u+ - u-)/2, M from CRBA; a
    velocity change adds |dv| / a; a system that need not move has none."""
    robot = Robot.from_example_robot_data("ur5")
    q0 = np.array([0.0, -1.2, 1.0, -0.5, 0.8, 0.3])
    x0 = np.concatenate([q0, np.zeros(6)])
    mass = pin.crba(robot.model, robot.model.createData(), robot.configuration(q0))
    minv = np.linalg.inv(np.triu(mass) + np.triu(mass, 1).T)
    a = np.diag(minv) * 0.5 * (robot.upper - robot.lower)
    target = x0.copy()
    target[2] += 0.4  # the elbow
    assert robot.time_scale(x0, target) == pytest.approx(2 * np.sqrt(0.4 / a[2]), rel=1e-9)
    target[6 + 4] = 1.5  # and wrist 2 ends at 1.5 rad/s
    expected = max(2 * np.sqrt(0.4 / a[2]), 1.5 / a[4])
    assert robot.time_scale(x0, target) == pytest.approx(expected, rel=1e-9)
    assert robot.time_scale(x0, x0) is None


def test_time_scale_is_none_where_the_mass_matrix_is_singular(r_theta: Robot) -> None:
    """r = 0 on the r-theta arm: the rotation's inertia vanishes and M^-1 is not finite."""
    x0 = np.zeros(4)  # theta = 0, r = 0
    target = np.array([1.0, 0.5, 0.0, 0.0])
    assert not np.all(np.isfinite(r_theta.input_matrix(x0)))
    assert r_theta.time_scale(x0, target) is None


# -- physically impossible URDFs (issue 23): named, not "dynamics not finite" ---------
def pendulum_urdf(tmp_path: Path, old: str, new: str) -> Path:
    """A copy of the Ex. 5.4 URDF with ``old`` replaced by ``new`` once."""
    text = DOUBLE_PENDULUM_URDF.read_text()
    assert old in text
    return write(tmp_path, text.replace(old, new, 1))


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('<mass value="30"/>', '<mass value="-30"/>', r"link 'link2' has mass -30.0 kg"),
        ('<mass value="50"/>', '<mass value="nan"/>', r"link 'link1': <mass value='nan'>"),
        ('iyy="5"', 'iyy="-5"', r"link 'link1' has an inertia that is not positive semi"),
        ('ixy="0" ixz="0" iyy="3"', 'ixy="9" ixz="0" iyy="3"', r"link 'link2' has an inertia"),
        ('<axis xyz="0 -1 0"/>', '<axis xyz="0 0 0"/>', r"joint 'joint1' has the zero axis"),
        ('<axis xyz="0 -1 0"/>', '<axis xyz="0 nan 0"/>', r"joint 'joint1': <axis xyz="),
        ('<axis xyz="0 -1 0"/>', '<axis xyz="1e300 1 0"/>', r"'joint1' has an axis too long"),
        ('velocity="20"', 'velocity="nan"', r"joint 'joint1': <limit velocity='nan'>"),
        ('effort="100"', 'effort="-100"', r"joint 'joint2' has <limit effort='-100'>"),
        ('lower="-3.141592653589793"', 'lower="abc"', r"joint 'joint1': <limit lower='abc'>"),
    ],
)
def test_impossible_urdf_elements_are_refused_naming_them(
    tmp_path: Path, old: str, new: str, match: str
) -> None:
    with pytest.raises(RobotModelError, match=match):
        Robot.from_urdf(pendulum_urdf(tmp_path, old, new))


def test_mimic_joints_are_refused_naming_the_joint(tmp_path: Path) -> None:
    mimic = '<axis xyz="0 -1 0"/>\n    <mimic joint="joint1" multiplier="1"/>'
    text = DOUBLE_PENDULUM_URDF.read_text()
    second = text.index('<joint name="joint2"')
    path = write(tmp_path, text[:second] + text[second:].replace('<axis xyz="0 -1 0"/>', mimic))
    with pytest.raises(RobotModelError, match=r"joint 'joint2' mimics joint 'joint1'.*Remove"):
        Robot.from_urdf(path)


def test_a_joint_that_moves_nothing_is_refused(tmp_path: Path) -> None:
    massless = (
        '<mass value="0"/>\n      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
    )
    text = DOUBLE_PENDULUM_URDF.read_text()
    text = text.replace(
        '<mass value="30"/>\n      <inertia ixx="0.03" ixy="0" ixz="0" iyy="3" iyz="0" izz="3"/>',
        massless,
    )
    with pytest.raises(RobotModelError, match=r"joint 'joint2' moves no mass or inertia"):
        Robot.from_urdf(write(tmp_path, text))


def test_a_model_with_a_negative_mass_is_refused_naming_the_joint(pendulum: Robot) -> None:
    model = pendulum.model
    model.inertias[2].mass = -1.0
    with pytest.raises(RobotModelError, match=r"joint 'joint2' has mass -1.0 kg"):
        Robot(model)


@pytest.mark.parametrize(
    ("load", "match"),
    [
        (lambda: Robot.from_urdf(None), "path: must be the path of a .urdf file"),
        (lambda: Robot("model"), "model: must be a pinocchio.Model, got str"),
        (lambda: Robot.from_urdf(DOUBLE_PENDULUM_URDF, gravity="abc"), "gravity: expected"),
        (lambda: Robot.from_urdf(DOUBLE_PENDULUM_URDF, gravity=1j), "gravity: expected"),
        (lambda: Robot.from_urdf(DOUBLE_PENDULUM_URDF, actuated=5), "actuated: expected"),
        (lambda: Robot.from_urdf(DOUBLE_PENDULUM_URDF, package_dirs=0), "package_dirs: must"),
        (lambda: Robot.from_urdf(DOUBLE_PENDULUM_URDF, torque_limits="x"), "torque_limits"),
    ],
)
def test_wrong_typed_robot_arguments_raise_typed_errors(load, match) -> None:
    with pytest.raises(InvalidInputError, match=match):
        load()


def test_an_example_robot_name_that_is_not_a_string_lists_the_names() -> None:
    with pytest.raises(RobotModelError, match="unknown example robot None"):
        Robot.from_example_robot_data(None)  # type: ignore[arg-type]


def test_three_link_urdf_is_the_arm_its_comment_states() -> None:
    """robots/three_link.urdf (issue 19): at the straight horizontal pose the mass matrix
    is the planar chain's, M_ik = sum over links j >= max(i, k) of
    m_j (c_j - p_i)(c_j - p_k) + I_j (c: centres, p: joint positions along x), and
    gravity needs the holding torques its comment quotes."""
    robot = Robot.from_urdf(Path(__file__).resolve().parents[1] / "robots" / "three_link.urdf")
    assert robot.joint_names == ["shoulder", "elbow", "wrist"]
    np.testing.assert_array_equal(robot.upper, [150.0, 80.0, 30.0])
    np.testing.assert_array_equal(robot.velocity_limit, [6.0, 6.0, 6.0])
    lengths, masses = np.array([0.5, 0.4, 0.3]), np.array([8.0, 5.0, 2.0])
    joints = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    centres = joints + lengths / 2
    inertias = masses * lengths**2 / 12
    M = np.zeros((3, 3))
    for i in range(3):
        for k in range(3):
            for j in range(max(i, k), 3):
                M[i, k] += masses[j] * (centres[j] - joints[i]) * (centres[j] - joints[k])
                M[i, k] += inertias[j]
    model, data = robot.model, robot.model.createData()
    q = np.zeros(3)
    np.testing.assert_allclose(pin.crba(model, data, q), M, atol=1e-12)
    gravity = 9.81 * np.array(
        [sum(masses[j] * (centres[j] - joints[i]) for j in range(i, 3)) for i in range(3)]
    )
    np.testing.assert_allclose(pin.rnea(model, data, q, q, q), gravity, atol=1e-9)
    np.testing.assert_allclose(gravity, [74.556, 20.601, 2.943], atol=1e-3)
