"""Simulation: terminal Jacobian vs finite differences, step-size convergence, eq. (2.16)."""

from pathlib import Path

import numpy as np
import pytest

from lagbang import (
    ControlAffineSystem,
    InvalidInputError,
    LinearSystem,
    Robot,
    Schedule,
    sample_states,
    simulate,
    thesis,
)
from lagbang.simulate import Arcs

# Interior schedules (no switch at 0 or t_f, none coincident) so that central
# differences stay admissible.
CASES = {
    "double integrator": (thesis.double_integrator, [1.0, 1.0], Schedule([-1], [[2.0]], 3.2)),
    "harmonic oscillator": (
        thesis.harmonic_oscillator,
        [4.0, 4.0],
        Schedule([-1], [[0.8, 3.9, 7.1]], 9.0),
    ),
    "r-theta": (
        thesis.r_theta,
        [1.0, 0.0, 0.0, 0.0],
        Schedule([1, 1], [[0.3, 0.87, 1.1], [0.33, 0.98]], 1.96),
    ),
    "satellite": (
        thesis.satellite,
        [0.1, 0.1, 0.1, 0, 0, 0],
        Schedule([1, -1, 1], [[3.1, 6.8], [3.5], [0.2, 3.6, 7.0]], 7.2),
    ),
    "double pendulum": (
        thesis.double_pendulum,
        [0.0, 0.0, 0.0, 0.0],
        Schedule([-1, 1], [[0.054], [0.319, 0.453]], 0.46),
    ),
}


def central_difference(system, x0, schedule, h=1e-6):
    T = schedule.to_vector()
    columns = []
    for k in range(T.size):
        step = np.zeros(T.size)
        step[k] = h
        plus = simulate(system, x0, schedule.with_vector(T + step)).terminal_state
        minus = simulate(system, x0, schedule.with_vector(T - step)).terminal_state
        columns.append((plus - minus) / (2 * h))
    return np.column_stack(columns)


@pytest.mark.parametrize("name", list(CASES))
def test_terminal_jacobian_matches_central_differences(name):
    factory, x0, schedule = CASES[name]
    system = factory()
    jacobian = simulate(system, x0, schedule, sensitivities=True).jacobian
    fd = central_difference(system, x0, schedule)
    scale = np.abs(fd).max()
    np.testing.assert_allclose(jacobian, fd, rtol=1e-6, atol=1e-6 * scale)


@pytest.mark.parametrize("name", ["r-theta", "satellite", "double pendulum"])
def test_terminal_state_is_converged_in_step_size(name):
    """Tightening the integrator tolerance 100x moves X(t_f) by less than 1e-9."""
    factory, x0, schedule = CASES[name]
    system = factory()
    default = simulate(system, x0, schedule).terminal_state
    tighter = simulate(system, x0, schedule, rtol=1e-14, atol=1e-15).terminal_state
    np.testing.assert_allclose(default, tighter, rtol=0, atol=1e-9)


def test_final_time_column_is_the_state_velocity_not_eq_2_16():
    """The thesis prints dX/dt_f = -F U (eq. 2.16); finite differences say G + F U."""
    factory, x0, schedule = CASES["r-theta"]
    system = factory()
    result = simulate(system, x0, schedule, sensitivities=True)
    xf = result.terminal_state
    u = system.control(schedule.signs(schedule.final_time))
    fd = central_difference(system, x0, schedule)[:, -1]
    np.testing.assert_allclose(result.jacobian[:, -1], system.dynamics(xf, u), atol=1e-12)
    np.testing.assert_allclose(result.jacobian[:, -1], fd, rtol=1e-6, atol=1e-7)
    printed = -system.input_matrix(xf) @ u
    assert np.linalg.norm(printed - fd) > 0.1


def test_coincident_switches_cancel():
    system = thesis.double_integrator()
    with_pair = Schedule([-1], [[0.7, 0.7, 2.0]], 3.0)
    without = Schedule([-1], [[2.0]], 3.0)
    np.testing.assert_allclose(
        simulate(system, [1, 1], with_pair).terminal_state,
        simulate(system, [1, 1], without).terminal_state,
        atol=1e-14,
    )
    jac = simulate(system, [1, 1], with_pair, sensitivities=True).jacobian
    np.testing.assert_allclose(jac[:, 0], -jac[:, 1], atol=1e-14)


def test_samples_agree_with_terminal_state_and_switch_nodes():
    factory, x0, schedule = CASES["r-theta"]
    system = factory()
    result = simulate(system, x0, schedule)
    nodes = result.arcs.nodes
    states = sample_states(system, x0, schedule, nodes[::-1])[::-1]
    np.testing.assert_allclose(states, result.node_states, atol=1e-10)


def test_double_integrator_closed_form():
    system = thesis.double_integrator()
    ts = 1 + np.sqrt(1.5)
    result = simulate(system, [1, 1], Schedule([-1], [[ts]], 2 * ts - 1))
    np.testing.assert_allclose(result.terminal_state, [0, 0], atol=1e-14)


def test_bad_input():
    system = thesis.double_integrator()
    schedule = Schedule([-1], [[1.0]], 2.0)
    with pytest.raises(InvalidInputError, match="expected 2 values"):
        simulate(system, [1, 1, 1], schedule)
    with pytest.raises(InvalidInputError, match="NaN"):
        simulate(system, [np.nan, 1], schedule)
    with pytest.raises(InvalidInputError, match="1 controls but the system has 2"):
        simulate(thesis.r_theta(), [1, 0, 0, 0], schedule)
    with pytest.raises(InvalidInputError, match="lie in"):
        sample_states(system, [1, 1], schedule, [0.5, 3.0])


def test_arcs_of_two_controls_with_coincident_and_boundary_switches():
    """Nodes in time order, each control's sign flipped at its own switches only (a
    switch at 0 and two coincident ones give zero-length arcs), and every T entry
    mapped to the node where it switches."""
    from lagbang.simulate import Arcs

    schedule = Schedule([1, -1], [[0.0, 0.5, 0.5], [0.3, 0.5]], 1.0)
    arcs = Arcs.of(schedule)
    np.testing.assert_array_equal(arcs.nodes, [0.0, 0.0, 0.3, 0.5, 0.5, 0.5, 1.0])
    np.testing.assert_array_equal(
        arcs.signs, [[1, -1], [-1, -1], [-1, 1], [1, 1], [-1, 1], [-1, -1]]
    )
    # T = [0.0, 0.5, 0.5 | 0.3, 0.5 | 1.0]: stable time order 0.0, 0.3, 0.5 (u1), 0.5, 0.5 (u2)
    np.testing.assert_array_equal(arcs.switch_node, [1, 3, 4, 2, 5])
    np.testing.assert_array_equal(arcs.switch_control, [0, 0, 0, 1, 1])


def _compiled_cases():
    """(id, system, x0, schedule): every compiled kind, an under-actuated robot and
    coincident switches (a zero-length arc between them)."""
    robots = Path(__file__).resolve().parents[1] / "robots"
    joint2 = Robot.from_urdf(robots / "double_pendulum.urdf", actuated=["joint2"])
    for key in ("2.1a", "5.1b-1", "5.3a", "5.2-urdf"):
        ex = next(e for e in thesis.EXAMPLES + thesis.URDF_EXAMPLES if e.key == key)
        yield key, ex.system(), ex.x0, ex.guess
    yield "joint2", joint2, np.array([0.1, -0.2, 0.3, 0.0]), Schedule([1], [[0.2, 0.5]], 0.8)
    yield (
        "coincident",
        thesis.r_theta(),
        np.array([1.0, 0.0, 0.0, 0.0]),
        Schedule([1, -1], [[0.4], [0.4, 0.9]], 1.2),
    )


@pytest.mark.parametrize("case", list(_compiled_cases()), ids=lambda case: case[0])
def test_compiled_terminal_jacobian_is_the_base_class_assembly(case):
    """The one-call C++ assembly against the base class's numpy loop on the same arcs."""
    _, system, x0, schedule = case
    arcs = Arcs.of(schedule)
    controls = system.control(arcs.signs)
    nodes, phis = system.propagate_arcs(x0, controls, np.diff(arcs.nodes), True, 1e-9, 1e-11)
    compiled = system.terminal_jacobian(nodes, phis, controls, arcs.switch_node)
    loop = ControlAffineSystem.terminal_jacobian(system, nodes, phis, controls, arcs.switch_node)
    assert compiled.shape == (system.n_states, schedule.to_vector().size)
    np.testing.assert_allclose(compiled, loop, rtol=1e-13, atol=1e-13 * np.abs(loop).max())


def test_compiled_terminal_jacobian_refuses_inconsistent_arcs():
    system = thesis.r_theta()
    nodes, phis = system.propagate_arcs(
        np.array([1.0, 0.0, 0.0, 0.0]), np.ones((2, 2)), np.array([0.1, 0.2]), True
    )
    with pytest.raises(ValueError, match=r"nodes \(K \+ 1, n\), transitions \(K, n, n\)"):
        system.terminal_jacobian(nodes, phis[:1], np.ones((2, 2)), np.array([1]))
    with pytest.raises(ValueError, match=r"switch nodes must lie in \[1, K - 1\]"):
        system.terminal_jacobian(nodes, phis, np.ones((2, 2)), np.array([2]))
    with pytest.raises(ValueError, match=r"nodes \(K \+ 1, n\), transitions \(K, n, n\)"):
        system.terminal_jacobian(nodes[:1], phis[:0], np.ones((0, 2)), np.array([], dtype=int))
    with pytest.raises(ValueError, match=r"nodes of shape \(K \+ 1, 4\)"):
        system.terminal_jacobian(nodes[:, :3], phis, np.ones((2, 2)), np.array([1]))


# -- issue 23: typed errors for wrong-typed arguments --------------------------------------
def test_simulate_and_sample_states_refuse_wrong_typed_arguments():
    system = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [0.0, 1.0], [-1.0], [1.0])
    schedule = Schedule([1], [[1.0]], 2.0)
    with pytest.raises(InvalidInputError, match="system: must be a lagbang.ControlAffineSystem"):
        simulate("double integrator", [0.0, 0.0], schedule)  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="schedule: must be a lagbang.Schedule, got list"):
        simulate(system, [0.0, 0.0], [1.0, 2.0])  # type: ignore[arg-type]
    for rtol in (np.nan, "1e-9", None):
        with pytest.raises(InvalidInputError, match="rtol: must be a finite number > 0"):
            simulate(system, [0.0, 0.0], schedule, rtol=rtol)  # type: ignore[arg-type]
        with pytest.raises(InvalidInputError, match="rtol: must be a finite number > 0"):
            sample_states(system, [0.0, 0.0], schedule, [0.5], rtol=rtol)  # type: ignore[arg-type]
    for times in ("0.5", [0.5j], [0.1, "a"]):
        with pytest.raises(InvalidInputError, match="times: expected numbers"):
            sample_states(system, [0.0, 0.0], schedule, times)
