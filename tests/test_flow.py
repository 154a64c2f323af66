"""Tests of the compiled arc integrator (lagbang._flow, via robot._arc_flow) against Python."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from lagbang import Robot
from lagbang._flow import JOINT_KINDS
from lagbang.robot._arc_flow import arc_flow
from lagbang.system import ControlAffineSystem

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


@pytest.mark.parametrize("name", NAMES)
def test_propagate_matches_python_dop853(robots: dict[str, Robot], name: str) -> None:
    robot = robots[name]
    rng = np.random.default_rng(2)
    for duration in (0.01, 0.1, 0.3):
        x, u = random_arc(robot, rng)
        x_py, phi_py = ControlAffineSystem.propagate(robot, x, u, duration, True)
        x_c, phi_c = robot.propagate(x, u, duration, True)
        x_state, none = robot.propagate(x, u, duration)
        assert none is None
        # Both integrators hold each step to atol + rtol |y| (rtol = 1e-10), so the
        # two agree to about 1e-8 relative to the size of what they integrate.
        for compiled, python in ((x_c, x_py), (phi_c, phi_py), (x_state, x_py)):
            atol = 1e-8 * max(1.0, np.abs(python).max())
            np.testing.assert_allclose(compiled, python, rtol=0, atol=atol)


@pytest.mark.parametrize("name", NAMES)
def test_transition_is_the_derivative_of_the_flow(robots: dict[str, Robot], name: str) -> None:
    robot = robots[name]
    x, u = random_arc(robot, np.random.default_rng(3))
    duration, h = 0.2, 1e-5
    _, phi = robot.propagate(x, u, duration, True)
    columns = []
    for k in range(x.size):
        step = np.zeros(x.size)
        step[k] = h
        plus, _ = robot.propagate(x + step, u, duration)
        minus, _ = robot.propagate(x - step, u, duration)
        columns.append((plus - minus) / (2 * h))
    np.testing.assert_allclose(
        phi, np.column_stack(columns), rtol=0, atol=1e-6 * max(1.0, np.abs(phi).max())
    )


def test_zero_duration_is_the_identity(robots: dict[str, Robot]) -> None:
    robot = robots["ur5"]
    x, u = random_arc(robot, np.random.default_rng(4))
    x_end, phi = robot.propagate(x, u, 0.0, True)
    np.testing.assert_array_equal(x_end, x)
    np.testing.assert_array_equal(phi, np.eye(x.size))


@pytest.mark.parametrize("name", ["double_pendulum", "ur5", "double_pendulum_continuous"])
def test_sample_arc_contract(robots: dict[str, Robot], name: str) -> None:
    robot = robots[name]
    x, u = random_arc(robot, np.random.default_rng(5))
    duration, samples = 0.4, 25
    times, states, transitions = robot.sample_arc(x, u, duration, samples)
    n = x.size
    np.testing.assert_array_equal(times, np.linspace(0.0, duration, samples + 1))
    assert states.shape == (times.size, n) and transitions.shape == (times.size, n, n)
    assert times[0] == 0.0 and times[-1] == duration
    np.testing.assert_array_equal(states[0], x)
    np.testing.assert_array_equal(transitions[0], np.eye(n))
    x_end, phi_end = robot.propagate(x, u, duration, True)
    np.testing.assert_allclose(states[-1], x_end, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        transitions[-1], phi_end, rtol=0, atol=1e-9 * max(1.0, np.abs(phi_end).max())
    )
    middle = times.size // 2
    x_mid, phi_mid = robot.propagate(x, u, times[middle], True)
    np.testing.assert_allclose(states[middle], x_mid, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        transitions[middle], phi_mid, rtol=0, atol=1e-9 * max(1.0, np.abs(phi_mid).max())
    )
    py_times, py_states, py_transitions = ControlAffineSystem.sample_arc(
        robot, x, u, duration, samples
    )
    np.testing.assert_array_equal(py_times, times)
    np.testing.assert_allclose(py_states, states, rtol=0, atol=1e-8)
    np.testing.assert_allclose(
        py_transitions, transitions, rtol=0, atol=1e-8 * max(1.0, np.abs(phi_end).max())
    )


def test_non_finite_state_raises_floating_point_error(robots: dict[str, Robot]) -> None:
    robot = robots["double_pendulum"]
    x = np.array([0.1, np.nan, 0.0, 0.0])
    with pytest.raises(FloatingPointError, match="integration failed over an interval of 0.1 s"):
        robot.propagate(x, np.zeros(2), 0.1, True)


def test_invalid_arguments_are_refused(robots: dict[str, Robot]) -> None:
    robot = robots["double_pendulum"]
    with pytest.raises(ValueError, match="x needs 2 nv = 4 entries"):
        robot.propagate(np.zeros(3), np.zeros(2), 0.1)
    with pytest.raises(ValueError, match="duration > 0 and samples >= 1"):
        robot.sample_arc(np.zeros(4), np.zeros(2), 0.1, 0)


def test_sample_arc_ends_arcs_whose_steps_sum_to_just_below_duration(
    robots: dict[str, Robot],
) -> None:
    """Steps add up to duration only within round-off; the arc must end there, not
    fail on a remainder of 1e-18 s (seen on UR5 arcs when steps were capped)."""
    robot = robots["double_pendulum"]
    x = np.array([0.1, 0.2, 0.0, 0.0])
    u = robot.control(np.array([1, -1]))
    for duration in np.linspace(0.001, 0.01, 25):
        for samples in (3, 7, 10, 32):
            times, _, _ = robot.sample_arc(x, u, float(duration), samples, 1e-3, 1e-3)
            assert times[-1] == duration and times.size == samples + 1
            assert np.all(np.diff(times) > 0.0)


UNALIGNED_URDF = """<robot name="unaligned">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 -0.25"/><mass value="1"/>
    <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0 -0.25"/><mass value="1"/>
    <inertia ixx="0.02" iyy="0.02" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="continuous" type="continuous"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0.6 0.8"/><limit effort="10" velocity="10"/></joint>
  <joint name="revolute" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 -0.5"/><axis xyz="0.6 0 0.8"/>
    <limit effort="10" velocity="10" lower="-3" upper="3"/></joint>
  <joint name="prismatic" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0 -0.5"/><axis xyz="0.6 0.8 0"/>
    <limit effort="10" velocity="10" lower="-1" upper="1"/></joint>
</robot>
"""


def test_unaligned_axes_of_every_kind(tmp_path: Path) -> None:
    """Continuous, revolute and prismatic joints about oblique axes: the compiled
    arc equals the Python DOP853 arc of the same Pinocchio model."""
    path = tmp_path / "unaligned.urdf"
    path.write_text(UNALIGNED_URDF)
    robot = Robot.from_urdf(path)
    kinds = {joint.shortname() for joint in robot.model.joints}
    assert {
        "JointModelRevoluteUnboundedUnaligned",
        "JointModelRevoluteUnaligned",
        "JointModelPrismaticUnaligned",
    } <= kinds
    x = np.array([0.3, 0.2, 0.1, 0.5, -0.2, 0.3])
    u = np.array([1.0, -2.0, 0.5])
    compiled = robot.propagate(x, u, 0.2, True)
    python = ControlAffineSystem.propagate(robot, x, u, 0.2, True)
    np.testing.assert_allclose(compiled[0], python[0], atol=1e-8)
    np.testing.assert_allclose(compiled[1], python[1], atol=1e-7)


def arc_sequence(robot: Robot, rng: np.random.Generator, arcs: int = 5):
    """A start state, ``arcs`` bang-bang controls and durations [s], one of them zero."""
    x, _ = random_arc(robot, rng)
    controls = robot.control(rng.choice([-1, 1], (arcs, robot.n_controls)))
    durations = rng.uniform(0.005, 0.08, arcs)
    durations[2] = 0.0
    return x, controls, durations


@pytest.mark.parametrize("name", ["double_pendulum", "ur5", "r_theta"])
def test_arcs_in_one_call_match_arc_by_arc(robots: dict[str, Robot], name: str) -> None:
    """One propagate_arcs call (each arc starting with the previous arc's step) against
    the arcs one by one and against SciPy's DOP853 path of the base class."""
    robot = robots[name]
    x, controls, durations = arc_sequence(robot, np.random.default_rng(4))
    nodes, phis = robot.propagate_arcs(x, controls, durations, True, 1e-11, 1e-13)
    assert nodes.shape == (6, robot.n_states) and phis.shape == (5, robot.n_states, robot.n_states)
    np.testing.assert_array_equal(nodes[0], x)
    np.testing.assert_array_equal(phis[2], np.eye(robot.n_states))
    np.testing.assert_array_equal(nodes[3], nodes[2])
    ref_nodes, ref_phis = ControlAffineSystem.propagate_arcs(
        robot, x, controls, durations, True, 1e-11, 1e-13
    )
    np.testing.assert_allclose(nodes, ref_nodes, rtol=0, atol=1e-8)
    np.testing.assert_allclose(phis, ref_phis, rtol=0, atol=1e-7)
    for k, (u, duration) in enumerate(zip(controls, durations)):
        x_end, phi = robot.propagate(nodes[k], u, duration, True, 1e-11, 1e-13)
        np.testing.assert_allclose(nodes[k + 1], x_end, rtol=0, atol=1e-9)
        np.testing.assert_allclose(phis[k], phi, rtol=0, atol=1e-8)
    state_only, none = robot.propagate_arcs(x, controls, durations, False, 1e-11, 1e-13)
    assert none is None
    np.testing.assert_allclose(state_only, nodes, rtol=0, atol=1e-9)


def test_arcs_of_an_underactuated_robot_put_the_controls_on_the_actuated_joints() -> None:
    robot = Robot.from_urdf(ROBOTS_DIR / "double_pendulum.urdf", actuated=["joint2"])
    x, controls, durations = arc_sequence(robot, np.random.default_rng(6))
    nodes, _ = robot.propagate_arcs(x, controls, durations)
    for k, (u, duration) in enumerate(zip(controls, durations)):
        np.testing.assert_allclose(
            nodes[k + 1], robot.propagate(nodes[k], u, duration)[0], rtol=0, atol=1e-8
        )


def test_arcs_need_one_control_row_per_duration(robots: dict[str, Robot]) -> None:
    robot = robots["double_pendulum"]
    with pytest.raises(ValueError, match="one row per duration"):
        robot.propagate_arcs(np.zeros(4), np.zeros((3, 2)), np.ones(2) * 0.1)


def test_arcs_in_one_call_raise_floating_point_error_on_a_non_finite_state(
    robots: dict[str, Robot],
) -> None:
    robot = robots["double_pendulum"]
    x = np.array([0.1, np.nan, 0.0, 0.0])
    with pytest.raises(FloatingPointError, match="integration failed over an interval of 0.1 s"):
        robot.propagate_arcs(x, np.zeros((2, 2)), np.array([0.1, 0.2]), True)


@pytest.mark.parametrize(
    "name", ["double_pendulum", "ur5", "double_pendulum_continuous", "joint2"]
)
def test_batched_input_matrices_and_velocities_match_pinocchio(
    robots: dict[str, Robot], name: str
) -> None:
    """F(x_k) = [0; M(q_k)^-1 S] with M from CRBA (not from Minv) and x'_k from ABA;
    'joint2' is the double pendulum actuated at its second joint only."""
    if name == "joint2":
        robot = Robot.from_urdf(ROBOTS_DIR / "double_pendulum.urdf", actuated=["joint2"])
    else:
        robot = robots[name]
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(9)
    samples = [random_arc(robot, rng) for _ in range(4)]
    states = np.array([x for x, _ in samples])
    controls = np.array([u for _, u in samples])
    F = robot.input_matrices(states)
    xdot = robot.velocities(states, controls)
    n = robot.n_joints
    assert F.shape == (4, 2 * n, robot.n_controls)
    for k, (x, u) in enumerate(samples):
        q_pin = robot.configuration(x[:n])
        mass = pin.crba(model, data, q_pin)
        mass = np.triu(mass) + np.triu(mass, 1).T
        selection = np.eye(n)[:, [robot.joint_names.index(j) for j in robot.actuated_joint_names]]
        expected = np.vstack([np.zeros((n, robot.n_controls)), np.linalg.solve(mass, selection)])
        np.testing.assert_allclose(F[k], expected, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(robot.input_matrix(x), expected, rtol=1e-10, atol=1e-12)
        ddq = pin.aba(model, data, q_pin, x[n:], robot._torque(u).copy())
        np.testing.assert_allclose(xdot[k], np.concatenate([x[n:], ddq]), rtol=1e-12, atol=1e-12)


#: URDF joint axis of each Pinocchio joint kind's last letter (RX, PY, RUBZ, ...).
_AXES = {"X": "1 0 0", "Y": "0 1 0", "Z": "0 0 1"}


@pytest.mark.parametrize("kind", sorted(JOINT_KINDS))
def test_every_joint_kind_of_the_table_is_the_joint_pinocchio_builds(kind: str) -> None:
    """src/flow.cpp's table (from which Robot takes the kinds it accepts) maps each name to
    that joint: a two-joint chain of it has the accelerations Pinocchio's aba gives."""
    family, needs_axis = JOINT_KINDS[kind]
    axis = "0.6 0 0.8" if needs_axis else _AXES[kind[-1]]
    limit = '<limit effort="10" velocity="10" lower="-1" upper="1"/>'
    links = "".join(
        f'<link name="l{i}"><inertial><origin xyz="0.1 0.05 -0.2"/><mass value="1.5"/>'
        f'<inertia ixx="0.03" iyy="0.02" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        for i in (1, 2)
    )
    joints = "".join(
        f'<joint name="j{i}" type="{family}"><parent link="{parent}"/><child link="l{i}"/>'
        f'<origin xyz="0 0.1 -0.4" rpy="0.1 -0.2 0.3"/><axis xyz="{axis}"/>{limit}</joint>'
        for i, parent in ((1, "base"), (2, "l1"))
    )
    model = pin.buildModelFromXML(f'<robot name="r"><link name="base"/>{links}{joints}</robot>')
    assert [joint.shortname() for joint in model.joints[1:]] == [kind, kind]
    flow = arc_flow(model)
    angles, v, tau = np.array([0.4, -0.7]), np.array([0.3, -0.5]), np.array([1.0, -2.0])
    q = angles
    if family == "continuous":
        q = np.ravel(np.column_stack([np.cos(angles), np.sin(angles)]))
    expected = pin.aba(model, model.createData(), q, v, tau)
    np.testing.assert_allclose(flow.acceleration(angles, v, tau), expected, rtol=1e-12, atol=1e-12)


#: Time [s] a budgeted call may run past its budget in these tests (a loaded CI machine).
BUDGET_MARGIN = 3.0


@pytest.mark.parametrize("call", ["propagate", "propagate_arcs", "sample_arc"])
def test_a_compiled_arc_stops_at_its_budget_inside_the_integration(
    robots: dict[str, Robot], call: str
) -> None:
    """A 1e6 s arc of the pendulum (millions of steps) under a 0.3 s budget: the compiled
    integrator checks the deadline at every step and raises the library's OutOfTime."""
    from lagbang._budget import time_budget
    from lagbang.exceptions import OutOfTime

    robot = robots["double_pendulum"]
    x, u = np.zeros(4), robot.upper
    calls = {
        "propagate": lambda: robot.propagate(x, u, 1e6, True),
        "propagate_arcs": lambda: robot.propagate_arcs(x, np.array([u, u]), np.array([1.0, 1e6])),
        "sample_arc": lambda: robot.sample_arc(x, u, 1e6, 10),
    }
    started = time.perf_counter()
    with pytest.raises(OutOfTime, match="ran past its wall-time budget") as info:
        with time_budget(0.3):
            calls[call]()
    assert time.perf_counter() - started < 0.3 + BUDGET_MARGIN
    assert 0.0 <= info.value.max_time <= 0.3


def test_a_budget_left_unset_is_no_budget(robots: dict[str, Robot]) -> None:
    robot = robots["double_pendulum"]
    flow = robot._flow
    x_end, _ = flow.propagate(np.zeros(4), np.ones(2), 0.1, False, 1e-10, 1e-12)
    budgeted, _ = flow.propagate(np.zeros(4), np.ones(2), 0.1, False, 1e-10, 1e-12, 1e9)
    np.testing.assert_array_equal(x_end, budgeted)
    with pytest.raises(ValueError, match="max_time must be a duration"):
        flow.propagate(np.zeros(4), np.ones(2), 0.1, False, 1e-10, 1e-12, -1.0)


@pytest.mark.parametrize("name", NAMES)
def test_the_input_matrix_is_m_inverse_whatever_ran_before(
    robots: dict[str, Robot], name: str
) -> None:
    """The compiled flow reuses the M^-1 that the ABA derivatives of its last rhs left,
    at the same q only (src/flow.cpp, fill_input_matrix): Pinocchio's ABA derivatives
    hold M^-1 bit for bit as computeMinverse gives it, so the reuse changes no result,
    and a shooting elsewhere in between does not leak into the input matrix."""
    robot = robots[name]
    model, data, n = robot.model, robot.model.createData(), robot.n_joints
    rng = np.random.default_rng(4)
    (x, u), (y, w) = random_arc(robot, rng), random_arc(robot, rng)
    q = robot.configuration(x[:n])
    pin.computeABADerivatives(model, data, q, x[n:], robot._torque(u).copy())
    by_derivatives = np.triu(data.Minv).copy()
    pin.computeMinverse(model, data, q)
    np.testing.assert_array_equal(by_derivatives, np.triu(data.Minv))
    cold = robot.input_matrices(x[None])[0]
    robot.rk4_shooting(y, np.tile(w, (3, 1)), 1e-3)  # leaves the M^-1 of a state near y
    np.testing.assert_array_equal(robot.input_matrices(x[None])[0], cold)
    robot.rk4_shooting(x, u[None], 0.0)  # every stage at x
    np.testing.assert_array_equal(robot.input_matrices(x[None])[0], cold)
    minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
    selection = np.eye(n)[:, [robot.joint_names.index(j) for j in robot.actuated_joint_names]]
    np.testing.assert_allclose(cold[n:], minv @ selection, rtol=1e-13, atol=1e-15)
