"""Systems: validation, Jacobian fallback, exact linear propagation."""

import time

import numpy as np
import pytest

from lagbang import ControlAffineSystem, InvalidInputError, LinearSystem, thesis


def double_integrator_callables():
    return (lambda x: np.array([x[1], 0.0]), lambda x: np.array([[0.0], [1.0]]))


def test_state_dimension_is_inferred():
    drift, F = double_integrator_callables()
    system = ControlAffineSystem(drift, F, [-1], [1])
    assert (system.n_states, system.n_controls) == (2, 1)
    assert system.state_names == ["x1", "x2"]


@pytest.mark.parametrize(
    ("lower", "upper", "fix"),
    [
        ([1.0], [1.0], "lower must be < upper"),
        ([2.0], [1.0], "lower must be < upper"),
        ([np.nan], [1.0], "NaN"),
        ([-1.0, -1.0], [1.0], "expected 2 values"),
        ([[-1.0]], [[1.0]], "1-D vector"),
    ],
)
def test_bad_bounds(lower, upper, fix):
    drift, F = double_integrator_callables()
    with pytest.raises(InvalidInputError, match=fix):
        ControlAffineSystem(drift, F, lower, upper)


def test_linear_system_validates_shapes():
    with pytest.raises(InvalidInputError, match="square"):
        LinearSystem(np.zeros((2, 3)), np.zeros((2, 1)), [-1], [1])
    with pytest.raises(InvalidInputError, match="shape 2x"):
        LinearSystem(np.zeros((2, 2)), np.zeros((3, 1)), [-1], [1])
    with pytest.raises(InvalidInputError, match="NaN"):
        LinearSystem([[0, np.nan], [0, 0]], [[0], [1]], [-1], [1])


@pytest.mark.parametrize("factory", [thesis.r_theta, thesis.satellite, thesis.double_pendulum])
def test_hand_coded_jacobians_match_the_numerical_fallback(factory):
    """Analytic Jacobians of the thesis systems vs the central-difference fallback."""
    system = factory()
    fallback = ControlAffineSystem(
        system.drift,
        system.input_matrix,
        system.lower,
        system.upper,
        state_dimension=system.n_states,
    )
    rng = np.random.default_rng(1)
    for _ in range(3):
        x = rng.uniform(-1.0, 1.0, system.n_states)
        x[0] = abs(x[0]) + 0.5  # r > 0 for the r-theta arm
        u = rng.uniform(system.lower, system.upper)
        np.testing.assert_allclose(
            system.state_jacobian(x, u), fallback.state_jacobian(x, u), rtol=1e-8, atol=1e-9
        )


def test_numerical_fallback_is_accurate_against_analytic_derivative():
    system = ControlAffineSystem(
        lambda x: np.array([np.sin(x[0]) * x[1], np.exp(x[0])]),
        lambda x: np.array([[x[1] ** 2], [1.0]]),
        [-1],
        [1],
    )
    x, u = np.array([0.3, -0.7]), np.array([0.4])
    expected = np.array([[np.cos(0.3) * -0.7, np.sin(0.3) + 2 * -0.7 * 0.4], [np.exp(0.3), 0.0]])
    np.testing.assert_allclose(system.state_jacobian(x, u), expected, rtol=1e-9, atol=1e-10)


def test_linear_propagation_is_exact():
    """expm propagation of the harmonic oscillator vs its closed form (rotation about (u, 0))."""
    system = thesis.harmonic_oscillator()
    x0, u, t = np.array([3.0, 0.5]), np.array([1.0]), 2.3
    x, phi = system.propagate(x0, u, t, transition=True)
    c, s = np.cos(t), np.sin(t)
    rotation = np.array([[c, s], [-s, c]])
    np.testing.assert_allclose(x, rotation @ (x0 - [1.0, 0.0]) + [1.0, 0.0], atol=1e-13)
    np.testing.assert_allclose(phi, rotation, atol=1e-14)


def test_generic_integrator_agrees_with_exact_linear_flow():
    linear = thesis.harmonic_oscillator()
    generic = ControlAffineSystem(
        linear.drift,
        linear.input_matrix,
        linear.lower,
        linear.upper,
        lambda x: linear.A,
        lambda x: np.zeros((2, 1, 2)),
    )
    x0, u = np.array([3.0, 0.5]), np.array([-1.0])
    exact, phi_exact = linear.propagate(x0, u, 5.0, transition=True)
    numeric, phi_numeric = generic.propagate(x0, u, 5.0, transition=True)
    np.testing.assert_allclose(numeric, exact, atol=1e-11)
    np.testing.assert_allclose(phi_numeric, phi_exact, atol=1e-11)


def test_generic_samples_are_the_exact_flow_on_an_equal_grid_and_failures_are_typed():
    """The Python path's sample_arc (DOP853's dense output) on the harmonic oscillator,
    whose flow is a rotation: exact grid, samples to 1e-9; bad arguments and a
    diverging arc raise what the compiled paths raise."""
    linear = thesis.harmonic_oscillator()
    generic = ControlAffineSystem(
        linear.drift, linear.input_matrix, linear.lower, linear.upper, lambda x: linear.A
    )
    x0, u = np.array([3.0, 0.5]), np.array([-1.0])
    times, states, transitions = generic.sample_arc(x0, u, 5.0, 9)
    exact_times, exact_states, exact_transitions = linear.sample_arc(x0, u, 5.0, 9)
    np.testing.assert_array_equal(times, np.linspace(0.0, 5.0, 10))
    np.testing.assert_array_equal(times, exact_times)
    np.testing.assert_array_equal(states[0], x0)
    np.testing.assert_allclose(states, exact_states, rtol=0, atol=1e-9)
    np.testing.assert_allclose(transitions, exact_transitions, rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="duration > 0 and samples >= 1"):
        generic.sample_arc(x0, u, 5.0, 0)
    with pytest.raises(FloatingPointError, match="integration failed over an interval of 5 s"):
        generic.sample_arc(np.array([np.nan, 0.0]), u, 5.0, 9)
    blowing_up = ControlAffineSystem(  # x' = x^2 from 1, infinite once x > 2 (at t = 1/2)
        lambda x: np.where(x > 2.0, np.inf, x**2),
        lambda x: np.zeros((1, 1)),
        [-1.0],
        [1.0],
        lambda x: np.diag(2 * x),
    )
    with pytest.raises(FloatingPointError, match="integration failed over an interval of 5 s"):
        blowing_up.sample_arc(np.array([1.0]), np.array([0.0]), 5.0, 9)


@pytest.mark.parametrize("factory", [thesis.double_integrator, thesis.harmonic_oscillator])
def test_batched_model_functions_of_linear_and_generic_systems_agree(factory):
    """LinearSystem's closed-form batches and state Jacobian and the base class's loops
    and differences give the same arrays."""
    linear = factory()
    generic = ControlAffineSystem(
        lambda x: linear.A @ x, lambda x: linear.B, linear.lower, linear.upper
    )
    rng = np.random.default_rng(3)
    states = rng.normal(size=(5, linear.n_states))
    controls = rng.uniform(linear.lower, linear.upper, size=(5, linear.n_controls))
    for x, u in zip(states, controls):  # the generic one by finite differences
        np.testing.assert_array_equal(linear.state_jacobian(x, u), linear.A)
        np.testing.assert_allclose(generic.state_jacobian(x, u), linear.A, atol=1e-7)
    for system in (linear, generic):
        F = system.input_matrices(states)
        assert F.shape == (5, linear.n_states, linear.n_controls)
        np.testing.assert_array_equal(F, np.stack([linear.B] * 5))
        np.testing.assert_allclose(
            system.velocities(states, controls),
            [linear.A @ x + linear.B @ u for x, u in zip(states, controls)],
            rtol=1e-15,
            atol=1e-15,
        )


def test_linear_arcs_in_one_call_and_samples_match_the_double_integrator_closed_form():
    """x1'' = u: x(t) = [x1 + x2 t + u t^2 / 2, x2 + u t], Phi = [[1, t], [0, 1]]."""
    system = thesis.double_integrator()

    def exact(x, u, t):
        return np.array([x[0] + x[1] * t + 0.5 * u * t * t, x[1] + u * t])

    x0 = np.array([1.5, -0.5])
    controls = np.array([[1.0], [-1.0], [-1.0], [1.0]])
    durations = np.array([0.7, 0.0, 1.3, 2.1])
    nodes, phis = system.propagate_arcs(x0, controls, durations, True)
    x = x0
    for k, (u, t) in enumerate(zip(controls[:, 0], durations)):
        x = exact(x, u, t)
        np.testing.assert_allclose(nodes[k + 1], x, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(phis[k], [[1.0, t], [0.0, 1.0]], rtol=1e-14, atol=1e-14)
    state_only, none = system.propagate_arcs(x0, controls, durations)
    assert none is None
    np.testing.assert_array_equal(state_only, nodes)
    times, states, transitions = system.sample_arc(x0, np.array([-1.0]), 2.0, 8)
    np.testing.assert_array_equal(times, np.linspace(0.0, 2.0, 9))
    for t, state, phi in zip(times, states, transitions):
        np.testing.assert_allclose(state, exact(x0, -1.0, t), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(phi, [[1.0, t], [0.0, 1.0]], rtol=1e-13, atol=1e-13)


def test_linear_arcs_refuse_bad_arguments():
    system = thesis.double_integrator()
    with pytest.raises(ValueError, match="x needs n = 2 entries and u m = 1"):
        system.propagate_arcs(np.zeros(3), np.zeros((1, 1)), np.ones(1))
    with pytest.raises(ValueError, match="one row per duration"):
        system.propagate_arcs(np.zeros(2), np.zeros((2, 1)), np.ones(1))
    with pytest.raises(ValueError, match="finite and >= 0"):
        system.propagate(np.zeros(2), np.zeros(1), -0.1)
    with pytest.raises(ValueError, match="duration > 0 and samples >= 1"):
        system.sample_arc(np.zeros(2), np.zeros(1), 1.0, 0)
    nodes, phis = system.propagate_arcs(np.ones(2), np.zeros((0, 1)), np.zeros(0), True)
    assert nodes.shape == (1, 2) and phis.shape == (0, 2, 2)


def test_the_scipy_integrator_stops_at_its_budget_inside_an_arc():
    """A slow model (1 ms a call, x' = -x + u over 100 s: thousands of calls) under a
    0.5 s budget stops after the first step past the deadline, for the state alone,
    with the transition matrix, and sampled."""
    from lagbang._budget import time_budget
    from lagbang.exceptions import OutOfTime

    def slow_drift(x):
        time.sleep(1e-3)
        return -x

    system = ControlAffineSystem(slow_drift, lambda x: np.ones((1, 1)), [-1.0], [1.0])
    x, u = np.ones(1), np.zeros(1)
    calls = [
        lambda: system.propagate(x, u, 100.0, True),
        lambda: system.propagate_arcs(x, np.zeros((2, 1)), np.array([50.0, 50.0]), True),
        lambda: system.sample_arc(x, u, 100.0, 8),
    ]
    for call in calls:
        started = time.perf_counter()
        with pytest.raises(OutOfTime, match="ran past its wall-time budget"):
            with time_budget(0.5):
                call()
        assert time.perf_counter() - started < 0.5 + 0.5  # the budget, and a margin
    fast = ControlAffineSystem(lambda x: -x, lambda x: np.ones((1, 1)), [-1.0], [1.0])
    x_end, _ = fast.propagate(x, u, 2.0)  # no budget: x = exp(-t)
    np.testing.assert_allclose(x_end, [np.exp(-2.0)], rtol=1e-8)


# -- issue 23: empty systems are refused with a typed error ----------------------------
def test_a_system_without_controls_or_states_is_refused():
    drift, F = double_integrator_callables()
    with pytest.raises(InvalidInputError, match="lower: a system needs at least one control"):
        ControlAffineSystem(drift, lambda x: np.zeros((2, 0)), [], [])
    for dimension in (0, -1, 2.5, "2"):
        with pytest.raises(InvalidInputError, match="state_dimension: must be an integer >= 1"):
            ControlAffineSystem(drift, F, [-1], [1], state_dimension=dimension)
    with pytest.raises(InvalidInputError, match="A: must be square and non-empty"):
        LinearSystem(np.zeros((0, 0)), np.zeros((0, 1)), [-1], [1])
    with pytest.raises(InvalidInputError, match="B: expected 2 values"):
        LinearSystem(np.zeros((2, 2)), [1.0, 2.0, 3.0], [-1], [1])


def test_names_must_be_sequences_of_names():
    drift, F = double_integrator_callables()
    with pytest.raises(InvalidInputError, match="state_names: expected a sequence"):
        ControlAffineSystem(drift, F, [-1], [1], state_names=2)
    with pytest.raises(InvalidInputError, match="control_names: expected a sequence"):
        ControlAffineSystem(drift, F, [-1], [1], control_names="u")


@pytest.mark.parametrize(
    ("drift", "match"),
    [
        (lambda x: x[0], r"drift: must return an array of shape \(2,\), returned shape \(\)"),
        (lambda x: "a", "drift: must return real numbers, returned 'a'"),
    ],
)
def test_a_model_function_returning_the_wrong_thing_is_a_typed_error(drift, match):
    from lagbang import Schedule, simulate

    system = ControlAffineSystem(
        drift, lambda x: np.array([[0.0], [1.0]]), [-1], [1], state_dimension=2
    )
    with pytest.raises(InvalidInputError, match=match):
        simulate(system, [0.0, 0.0], Schedule([1], [[0.5]], 1.0))
