"""The thesis's examples: the generated right-hand sides against derivatives and independent
models, and the URDF rows against the equations."""

import itertools

import numpy as np
import pytest

from lagbang import ControlAffineSystem, InvalidInputError, Robot, solve_switching_times, thesis
from tests.resimulate import resimulate


@pytest.mark.parametrize("key", ["5.2", "5.4a-1", "5.4a-2", "5.4b"])
def test_urdf_and_thesis_equations_give_the_same_schedule(key):
    equations, urdf = thesis.example(key), thesis.example(key + "-urdf")
    by_equations = solve_switching_times(
        equations.system(), equations.x0, equations.target, equations.guess
    )
    robot = urdf.system()
    by_urdf = solve_switching_times(robot, urdf.x0, urdf.target, urdf.guess)
    assert by_urdf.status == by_equations.status
    np.testing.assert_allclose(
        urdf.to_thesis_order(by_urdf.schedule).to_vector(),
        by_equations.schedule.to_vector(),
        atol=1e-6,
    )
    if by_urdf.success:
        np.testing.assert_allclose(
            resimulate(robot, urdf.x0, by_urdf.schedule), urdf.target, atol=1e-7
        )


def test_ex_5_2_through_the_urdf_reaches_the_thesis_final_time_from_near_it():
    urdf = thesis.example("5.2-urdf")
    near = urdf.guess.with_vector(
        # torque switches (u2), then force switches (u1), then t_f: thesis order swapped
        [0.34, 0.34, 0.98, 0.0, 0.87, 1.10, 1.96]
    )
    result = solve_switching_times(urdf.system(), urdf.x0, urdf.target, near)
    assert result.success
    assert result.schedule.final_time == pytest.approx(1.9644, abs=1e-3)


def test_example_lookup_lists_valid_keys():
    with pytest.raises(KeyError, match="valid keys"):
        thesis.example("9.9")


EQUATIONS = {
    "r-theta (5.4)": thesis.r_theta,
    "satellite (5.5)": thesis.satellite,
    "double pendulum (5.6)": thesis.double_pendulum,
    "double pendulum (5.6), no gravity": lambda: thesis.double_pendulum(0.0),
}


def states_and_controls(system, count=4, seed=3):
    """Random states (``x[0] > 0``: r-theta's radius) with u = 0 and every bang-bang control."""
    rng = np.random.default_rng(seed)
    states = rng.uniform(-1.0, 1.0, (count, system.n_states))
    states[:, 0] = np.abs(states[:, 0]) + 0.5
    controls = [np.zeros(system.n_controls)] + [
        system.control(signs) for signs in itertools.product([-1, 1], repeat=system.n_controls)
    ]
    return list(itertools.product(states, controls))


@pytest.mark.parametrize("factory", EQUATIONS.values(), ids=EQUATIONS.keys())
def test_closed_form_right_hand_side_matches_drift_plus_input_matrix(factory):
    """The fused scalar form equals G + F u and dG/dx + u dF/dx assembled generically."""
    system = factory()
    generic = ControlAffineSystem(
        system.drift,
        system.input_matrix,
        system.lower,
        system.upper,
        system.drift_jacobian,
        system.input_jacobian,
        state_dimension=system.n_states,
    )
    for x, u in states_and_controls(system):
        xdot, jacobian = system.dynamics_and_jacobian(x, u)
        np.testing.assert_array_equal(xdot, system.dynamics(x, u))
        np.testing.assert_array_equal(jacobian, system.state_jacobian(x, u))
        np.testing.assert_allclose(xdot, generic.dynamics(x, u), rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(jacobian, generic.state_jacobian(x, u), rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("factory", EQUATIONS.values(), ids=EQUATIONS.keys())
def test_closed_form_state_jacobian_matches_central_differences(factory, h=1e-6):
    system = factory()
    for x, u in states_and_controls(system):
        steps = h * np.eye(system.n_states)
        columns = [
            (system.dynamics(x + e, u) - system.dynamics(x - e, u)) / (2 * h) for e in steps
        ]
        _, jacobian = system.dynamics_and_jacobian(x, u)
        np.testing.assert_allclose(jacobian, np.stack(columns, axis=1), rtol=1e-6, atol=1e-6)


def test_pendulum_mass_and_bias_and_partials_agree_with_the_system():
    """The public M, H and partials agree with the system's F = [0; M^-1] and its Jacobian."""
    system = thesis.double_pendulum()
    x = np.array([0.3, 1.1, -0.7, 0.4])
    q, v = x[[0, 2]], x[[1, 3]]
    M, H = thesis.pendulum_mass_and_bias(q, v, 9.81)
    np.testing.assert_allclose(system.input_matrix(x)[[1, 3]], np.linalg.inv(M), rtol=1e-13)
    np.testing.assert_allclose(system.drift(x)[[1, 3]], -np.linalg.solve(M, H), rtol=1e-12)
    dM, dH = thesis.pendulum_partials(q, v, 9.81)
    accel = -np.linalg.solve(M, H)
    expected = -np.linalg.solve(M, dH + np.outer(dM @ accel, [0.0, 1.0, 0.0, 0.0]))
    np.testing.assert_allclose(
        system.drift_jacobian(x)[np.ix_([1, 3], [0, 2, 1, 3])], expected, rtol=1e-12
    )


@pytest.mark.parametrize(
    ("factory", "urdf", "states", "controls"),
    [
        (thesis.r_theta, ("r_theta", None), [2, 0, 3, 1], [1, 0]),
        (thesis.double_pendulum, ("double_pendulum", 9.81), [0, 2, 1, 3], [0, 1]),
        (lambda: thesis.double_pendulum(0.0), ("double_pendulum", 0.0), [0, 2, 1, 3], [0, 1]),
    ],
    ids=["r-theta (5.4)", "double pendulum (5.6)", "double pendulum (5.6), no gravity"],
)
def test_generated_equations_equal_their_urdf_through_pinocchio(factory, urdf, states, controls):
    """The generated eqs. (5.4) and (5.6) against an independent model: the thesis's robots as
    URDFs, whose dynamics and derivatives are Pinocchio's (ABA and its analytic derivatives);
    ``states`` and ``controls`` reorder the thesis's into the robot's."""
    system = factory()
    name, gravity = urdf
    robot = Robot.from_urdf(thesis.robots_dir() / f"{name}.urdf", gravity=gravity)
    for x, u in states_and_controls(system):
        y, tau = x[states], u[controls]
        np.testing.assert_allclose(
            system.dynamics(x, u)[states], robot.dynamics(y, tau), rtol=0, atol=1e-10
        )
        np.testing.assert_allclose(
            system.state_jacobian(x, u)[np.ix_(states, states)],
            robot.state_jacobian(y, tau),
            rtol=0,
            atol=1e-9,
        )
        np.testing.assert_allclose(
            system.input_matrix(x)[np.ix_(states, controls)],
            robot.input_matrix(y),
            rtol=0,
            atol=1e-12,
        )


def satellite_rates(x, u):
    """Eq. (5.5) in NumPy, written from the thesis (no code shared with the generator)."""
    (I4, I5, I6), k = thesis.SATELLITE_INERTIA, thesis.SATELLITE_GAIN
    w = np.sin(x[0]) * x[4] + np.cos(x[0]) * x[5]
    return np.array(
        [
            x[3] + np.tan(x[1]) * w,
            np.cos(x[0]) * x[4] - np.sin(x[0]) * x[5],
            w / np.cos(x[1]),
            I4 * x[4] * x[5] + k[0] * u[0],
            I5 * x[3] * x[5] + k[1] * u[1],
            I6 * x[3] * x[4] + k[2] * u[2],
        ]
    )


def test_generated_satellite_equals_eq_5_5_in_numpy():
    system = thesis.satellite()
    for x, u in states_and_controls(system):
        np.testing.assert_allclose(system.dynamics(x, u), satellite_rates(x, u), rtol=1e-14)
    np.testing.assert_array_equal(
        system.input_matrix(np.ones(6))[3:], np.diag(thesis.SATELLITE_GAIN)
    )


def test_a_pendulum_gravity_without_compiled_equations_is_refused_with_the_way_out():
    with pytest.raises(InvalidInputError, match=r"examples\.double_pendulum\(gravity\)"):
        thesis.double_pendulum(1.62)
