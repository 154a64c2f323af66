"""The compiled thesis systems (lagbang._thesis on lagbang._equations): arcs against SciPy,
arguments, failures."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.integrate._ivp import dop853_coefficients

from lagbang import ControlAffineSystem, thesis

COEFFICIENTS = Path(__file__).resolve().parents[1] / "src" / "dop853_coefficients.hpp"

SYSTEMS = {
    "r-theta (5.4)": thesis.r_theta,
    "satellite (5.5)": thesis.satellite,
    "double pendulum (5.6)": thesis.double_pendulum,
    "double pendulum (5.6), no gravity": lambda: thesis.double_pendulum(0.0),
}


def arcs(system: ControlAffineSystem, count: int = 3, seed: int = 5):
    """Random states (r > 0.5 for r-theta), controls inside the bounds and durations [s]."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        x = rng.uniform(-1.0, 1.0, system.n_states)
        x[0] = abs(x[0]) + 0.5
        yield x, rng.uniform(system.lower, system.upper), rng.uniform(0.05, 0.5)


@pytest.mark.parametrize("factory", SYSTEMS.values(), ids=SYSTEMS.keys())
def test_compiled_arc_and_transition_match_scipy_dop853(factory):
    """One C++ call against SciPy's DOP853 on the same right-hand side (the base class's path)."""
    system = factory()
    for x, u, duration in arcs(system):
        x_end, phi = system.propagate(x, u, duration, True, 1e-11, 1e-13)
        x_ref, phi_ref = ControlAffineSystem.propagate(system, x, u, duration, True, 1e-11, 1e-13)
        np.testing.assert_allclose(x_end, x_ref, rtol=0, atol=1e-9)
        np.testing.assert_allclose(phi, phi_ref, rtol=0, atol=1e-8)
        state_only, none = system.propagate(x, u, duration, False, 1e-11, 1e-13)
        assert none is None
        np.testing.assert_allclose(state_only, x_ref, rtol=0, atol=1e-9)


def test_the_compiled_tableau_is_scipys_dop853():
    """src/dop853_coefficients.hpp holds SciPy's arrays, every double exactly."""
    text = COEFFICIENTS.read_text()
    for name in ("A", "B", "C", "E3", "E5", "D"):
        expected = np.asarray(getattr(dop853_coefficients, name), dtype=float)
        match = re.search(rf"double {name}(\[\d+\])+ = \{{(.*?)\}};", text, re.S)
        assert match is not None, name
        values = np.array([float(v) for v in re.findall(r"[-+0-9.e]+", match.group(2))])
        np.testing.assert_array_equal(values, expected.ravel(), err_msg=name)


@pytest.mark.parametrize("factory", SYSTEMS.values(), ids=SYSTEMS.keys())
@pytest.mark.parametrize("transition", [False, True])
def test_compiled_arcs_take_solve_ivps_dop853_steps(factory, transition):
    """A different step sequence would differ by about rtol (1e-8); the port of
    SciPy's DOP853 (tableau, error norm, controller, first step) agrees to round-off,
    at the arc's end and at the samples read off the dense output."""
    system = factory()
    n = system.n_states
    steps = 0
    for x, u, duration in arcs(system):
        rhs = ControlAffineSystem._flow_rhs(system, u, transition)
        y0 = np.concatenate([x, np.eye(n).ravel()]) if transition else x
        reference = solve_ivp(
            rhs, (0.0, duration), y0, "DOP853", rtol=1e-8, atol=1e-10, dense_output=True
        )
        steps += reference.t.size - 1
        x_end, phi = system.propagate(x, u, duration, transition, 1e-8, 1e-10)
        end = x_end if phi is None else np.concatenate([x_end, phi.ravel()])
        scale = np.abs(reference.y).max()
        np.testing.assert_allclose(end, reference.y[:, -1], rtol=0, atol=1e-12 * scale)
        if transition:
            times, states, transitions = system.sample_arc(x, u, duration, 7, 1e-8, 1e-10)
            dense = reference.sol(times).T
            sampled = np.hstack([states, transitions.reshape(times.size, -1)])
            np.testing.assert_allclose(sampled, dense, rtol=0, atol=1e-12 * scale)
    assert steps >= 6  # several steps per arc: the step sequence matters


@pytest.mark.parametrize("factory", SYSTEMS.values(), ids=SYSTEMS.keys())
def test_transition_matrix_is_the_derivative_of_the_compiled_flow(factory, h=1e-6):
    system = factory()
    x, u, duration = next(arcs(system))
    _, phi = system.propagate(x, u, duration, True, 1e-12, 1e-14)
    columns = [
        (
            system.propagate(x + e, u, duration, False, 1e-12, 1e-14)[0]
            - system.propagate(x - e, u, duration, False, 1e-12, 1e-14)[0]
        )
        / (2 * h)
        for e in h * np.eye(system.n_states)
    ]
    np.testing.assert_allclose(phi, np.stack(columns, axis=1), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("factory", SYSTEMS.values(), ids=SYSTEMS.keys())
def test_sampled_arc_runs_from_zero_to_the_end_of_propagate(factory):
    system = factory()
    x, u, duration = next(arcs(system))
    times, states, transitions = system.sample_arc(x, u, duration, 16)
    assert times[0] == 0.0 and times[-1] == duration
    np.testing.assert_array_equal(times, np.linspace(0.0, duration, 17))
    np.testing.assert_array_equal(states[0], x)
    np.testing.assert_array_equal(transitions[0], np.eye(system.n_states))
    x_end, phi = system.propagate(x, u, duration, True)
    np.testing.assert_allclose(states[-1], x_end, rtol=0, atol=1e-8)
    np.testing.assert_allclose(transitions[-1], phi, rtol=0, atol=1e-7)


def test_zero_duration_returns_the_start_and_the_identity():
    system = thesis.satellite()
    x = np.linspace(0.1, 0.6, 6)
    x_end, phi = system.propagate(x, np.ones(3), 0.0, True)
    np.testing.assert_array_equal(x_end, x)
    np.testing.assert_array_equal(phi, np.eye(6))


def test_wrong_sizes_are_refused_with_the_expected_sizes():
    system = thesis.r_theta()
    with pytest.raises(ValueError, match="x needs n = 4 entries and u m = 2"):
        system.propagate(np.ones(3), np.zeros(2), 0.1)
    with pytest.raises(ValueError, match="x needs n = 4 entries and u m = 2"):
        system.dynamics(np.ones(4), np.zeros(3))
    with pytest.raises(ValueError, match="x needs n = 4 entries"):
        system.input_matrix(np.ones(5))
    with pytest.raises(ValueError, match="duration > 0 and samples >= 1"):
        system.sample_arc(np.ones(4), np.zeros(2), 0.1, 0)


def test_singular_arc_start_raises_floating_point_error_with_the_state():
    """r = 0 puts u2 / r^2 at infinity: the arc fails, it does not return NaN."""
    system = thesis.r_theta()
    with pytest.raises(FloatingPointError, match="integration failed over an interval of 0.1 s"):
        system.propagate(np.array([0.0, 0.0, 0.0, 0.0]), np.array([0.0, 1.0]), 0.1, True)


@pytest.mark.parametrize("factory", SYSTEMS.values(), ids=SYSTEMS.keys())
def test_arcs_in_one_call_match_scipy_arc_by_arc(factory):
    """propagate_arcs (the step carried from arc to arc) against the base class's loop."""
    system = factory()
    rng = np.random.default_rng(8)
    x = next(arcs(system))[0]
    controls = system.control(rng.choice([-1, 1], (4, system.n_controls)))
    durations = np.array([0.2, 0.0, 0.05, 0.4])
    nodes, phis = system.propagate_arcs(x, controls, durations, True, 1e-11, 1e-13)
    ref_nodes, ref_phis = ControlAffineSystem.propagate_arcs(
        system, x, controls, durations, True, 1e-11, 1e-13
    )
    np.testing.assert_allclose(nodes, ref_nodes, rtol=0, atol=1e-8)
    np.testing.assert_allclose(phis, ref_phis, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(phis[1], np.eye(system.n_states))


@pytest.mark.parametrize("factory", SYSTEMS.values(), ids=SYSTEMS.keys())
def test_batched_input_matrices_and_velocities_match_one_state_at_a_time(factory):
    """The certificate's batched F(x_k) and x'_k against the one-state calls."""
    system = factory()
    samples = list(arcs(system, count=4, seed=8))
    states = np.array([x for x, _, _ in samples])
    controls = np.array([u for _, u, _ in samples])
    F = system.input_matrices(states)
    assert F.shape == (4, system.n_states, system.n_controls)
    for k, (x, u, _) in enumerate(samples):
        np.testing.assert_array_equal(F[k], system.input_matrix(x))
        np.testing.assert_allclose(
            system.velocities(states, controls)[k], system.dynamics(x, u), rtol=1e-15, atol=0
        )
    assert system.input_matrices(np.empty((0, system.n_states))).shape == (
        0,
        system.n_states,
        system.n_controls,
    )
    no_controls = np.empty((0, system.n_controls))
    assert system.velocities(np.empty((0, system.n_states)), no_controls).shape == (
        0,
        system.n_states,
    )


def test_batched_calls_refuse_wrong_shapes_with_the_expected_sizes():
    system = thesis.r_theta()
    with pytest.raises(ValueError, match=r"input_matrices needs states of shape \(K, 4\)"):
        system.input_matrices(np.ones((2, 3)))
    with pytest.raises(ValueError, match="one row per state"):
        system.velocities(np.ones((2, 4)), np.zeros((3, 2)))
    with pytest.raises(ValueError, match="u m = 2"):
        system.velocities(np.ones((2, 4)), np.zeros((2, 3)))


def test_compiled_equations_and_linear_arcs_stop_at_a_spent_budget():
    """With no time left, the first step (equations) or arc (matrix exponential) raises
    the library's OutOfTime; without a budget the same calls run."""
    from lagbang import _thesis
    from lagbang._equations import GeneratedFlow, LinearFlow
    from lagbang.exceptions import OutOfTime

    flow = GeneratedFlow(*_thesis.EQUATIONS["r_theta"])
    x, u = np.array([1.0, 0.0, 0.0, 0.0]), np.array([1.0, 1.0])
    with pytest.raises(OutOfTime):
        flow.propagate(x, u, 1.0, False, 1e-10, 1e-12, 0.0)
    with pytest.raises(OutOfTime):
        flow.sample_arc(x, u, 1.0, 4, 1e-10, 1e-12, 0.0)
    linear = LinearFlow(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]))
    with pytest.raises(OutOfTime):
        linear.propagate_arcs(np.zeros(2), np.ones((2, 1)), np.ones(2), False, 0.0, 0.0, 0.0)
    nodes, _ = linear.propagate_arcs(np.zeros(2), np.ones((2, 1)), np.ones(2), False, 0.0, 0.0)
    np.testing.assert_allclose(nodes[-1], [2.0, 2.0], atol=1e-12)
