"""The event margins of the SLSQP stage (lagbang.bounded.margins): values from the
simulated trajectory, gradients against central differences."""

from __future__ import annotations

import numpy as np
import pytest

import lagbang
from lagbang.bounded import velocity_bounds
from lagbang.bounded.flow import ArcField
from lagbang.bounded.problem import BoundedProblem
from lagbang.bounded.sampling import sample_bounded
from lagbang.schedule import COAST, HOLD_UPPER

VMAX = np.array([2.5, 4.0])
X0 = np.zeros(4)
GOAL = np.array([-np.pi / 3, 2 * np.pi / 3, 0, 0])
#: Ex. 5.4's arm: joint 1 coasts, joint 2 holds +4 rad/s (``pendulum-5.4``'s structure)
SCHEDULE = lagbang.Schedule(
    [-1, 1], [[0.04, 0.48], [0.045, 0.49]], 0.5924, kinds=[[-1, COAST, 1], [1, HOLD_UPPER, -1]]
)


def _problem(schedule: lagbang.Schedule, with_margins: bool = True) -> BoundedProblem:
    robot = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
    return BoundedProblem(
        robot,
        X0,
        GOAL,
        schedule,
        np.ones(4),
        rtol=1e-12,
        atol=1e-12,
        bounds=velocity_bounds(2, [0, 1], VMAX),
        with_margins=with_margins,
    )


def test_margins_are_the_holding_torques_and_speeds_at_the_events() -> None:
    """Each event's 6 m rows: holding margins on the arc before and after it, then the
    speed margins; placeholders (1, zero gradient) where a row does not apply."""
    problem = _problem(SCHEDULE)
    T = SCHEDULE.to_vector()
    found = problem.margins(T)
    assert found is not None
    g, G = found
    m = 2
    assert g.shape == (6 * m * T.size,) and G.shape == (g.size, T.size)
    rows = g.reshape(T.size, 6 * m)
    robot, bounds = problem.system, problem.bounds
    # the event at 0.045 s (joint 2 enters +4 rad/s): after it, joint 2 holds and joint 1
    # coasts; the holding torques from the closed-loop field at the simulated state
    t = 0.045
    state = sample_bounded(robot, bounds, X0, SCHEDULE, np.array([t]), 1e-12)[0][0]
    u = ArcField(robot, bounds, np.array([COAST, HOLD_UPPER])).control(state)
    e = 2  # T = (0.04, 0.48, 0.045, 0.49, t_f): the third entry
    np.testing.assert_allclose(rows[e, 2 * m : 2 * m + 2], robot.upper - u, rtol=1e-7)
    np.testing.assert_allclose(rows[e, 3 * m : 3 * m + 2], u - robot.lower, rtol=1e-7)
    # before it joint 2 is at +100 N·m (no holding row) and joint 1 coasts
    assert rows[e, 1] == 1.0 and rows[e, m + 1] == 1.0
    # speeds: joint 1's (coasting on both sides) kept, joint 2's (it enters) not
    np.testing.assert_allclose(rows[e, 4 * m], VMAX[0] - state[2], rtol=1e-7)
    np.testing.assert_allclose(rows[e, 5 * m], VMAX[0] + state[2], rtol=1e-7)
    assert rows[e, 4 * m + 1] == rows[e, 5 * m + 1] == 1.0
    assert problem.margins.__self__ is problem and _problem(SCHEDULE, False).margins(T) is None


@pytest.mark.parametrize("k", range(5))
def test_margin_gradients_equal_central_differences(k: int) -> None:
    """Column k of the margins' Jacobian against central differences of the margins."""
    problem = _problem(SCHEDULE)
    T = SCHEDULE.to_vector()
    found = problem.margins(T)
    assert found is not None
    G = found[1]
    h = 1e-6
    up, down = T.copy(), T.copy()
    up[k] += h
    down[k] -= h
    g_up, g_down = (problem.margins(v) for v in (up, down))
    assert g_up is not None and g_down is not None
    numeric = (g_up[0] - g_down[0]) / (2 * h)
    scale = max(1.0, float(np.abs(numeric).max()))
    np.testing.assert_allclose(G[:, k], numeric, rtol=0, atol=1e-5 * scale)
    # every switch moves some margin; t_f none (both controls end on bang arcs)
    assert bool(np.abs(G[:, k]).max() > 0.0) == (k < T.size - 1)


def test_holding_control_gradient_equals_central_differences() -> None:
    """du_J/dx = -F_IJ^-1 A0_I against central differences of the holding torques."""
    robot = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
    field = ArcField(robot, velocity_bounds(2, [0, 1], VMAX), np.array([COAST, HOLD_UPPER]))
    x = np.array([-0.3, 0.8, -1.2, 4.0])
    u, du = field.control_and_jacobian(x)
    np.testing.assert_array_equal(u, field.control(x))
    numeric = np.empty((2, 4))
    for i in range(4):
        e = np.zeros(4)
        e[i] = 1e-6
        numeric[:, i] = (field.control(x + e) - field.control(x - e))[field.held] / 2e-6
    np.testing.assert_allclose(du, numeric, rtol=1e-6, atol=1e-6)


def test_a_solve_that_undoes_its_repair_is_recognised() -> None:
    """search._undone: the solve of a repaired candidate returned the previous structure at
    the previous instants (to 1e-3 t_f), or dropped the repair for a structure seen."""
    from lagbang.bounded.rounds import _structure, _undone

    previous = lagbang.Schedule([1], [[0.2, 0.6]], 1.0, kinds=[[1, COAST, -1]])
    candidate = lagbang.Schedule([1], [[0.2, 0.3, 0.6]], 1.0, kinds=[[1, COAST, 1, -1]])
    back = lagbang.Schedule([1], [[0.2003, 0.6]], 1.0002, kinds=[[1, COAST, -1]])
    moved = lagbang.Schedule([1], [[0.25, 0.6]], 1.0, kinds=[[1, COAST, -1]])
    kept = lagbang.Schedule([1], [[0.2, 0.35, 0.6]], 1.0, kinds=[[1, COAST, 1, -1]])
    seen = {_structure(previous)}
    assert _undone(previous, candidate, back, seen)
    assert not _undone(previous, candidate, moved, set())  # the same structure, but moved
    assert _undone(previous, candidate, moved, seen)  # the repair dropped for one seen
    assert not _undone(previous, candidate, kept, seen)  # the repair kept
    same = lagbang.Schedule([1], [[0.2, 0.3, 0.6]], 1.0, kinds=[[1, COAST, 1, -1]])
    assert _undone(candidate, same, same, set()) and not _undone(candidate, same, kept, set())


def test_a_holding_torque_beyond_its_limit_is_no_feasible_plan() -> None:
    """rounds.better ranks certified, then within the bounds *and* the holding controls'
    limits, then the shorter t_f: on UR5-M5 a schedule 1e-3 s shorter whose wrist
    coast needed 3.9 times its torque limit was kept over one within every limit."""
    from types import SimpleNamespace

    from lagbang.bounded.rounds import better

    def cert(*failed: str) -> SimpleNamespace:
        return SimpleNamespace(ok=not failed, failed_checks=failed, terminal_error=np.zeros(4))

    short = lagbang.Schedule([1], [[0.1]], 0.18593)
    long = lagbang.Schedule([1], [[0.1]], 0.18703)
    inside, holding = cert("sign", "coast"), cert("sign", "holding_control")
    assert better(long, inside, "", short, holding, "")  # type: ignore[arg-type]
    assert not better(short, holding, "", long, inside, "")  # type: ignore[arg-type]
    assert better(short, inside, "", long, inside, "")  # type: ignore[arg-type]
    assert better(long, cert(), "", short, inside, "")  # type: ignore[arg-type]
    # a holding torque over its limit beats a crossed speed bound or a missed target
    # (Panda-P4: 1.09 times a torque limit against the torque-only optimum at 20 times
    # the speed limits, 0.05 s shorter)
    crossed, missed = cert("state_bound"), cert("sign")
    missed.terminal_error = np.full(4, 0.1)
    assert better(long, holding, "", short, crossed, "")  # type: ignore[arg-type]
    assert better(long, holding, "", short, missed, "")  # type: ignore[arg-type]
    assert not better(short, crossed, "", long, holding, "")  # type: ignore[arg-type]
