"""The global phase's coarse transcription (lagbang/search/transcription.py)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import lagbang
from lagbang import LinearSystem
from lagbang.search.problem import Search
from lagbang.search.transcription import (
    bang_pattern,
    coarse_guesses,
    coarse_terminal,
    solve_coarse,
)

from .plans import pendulum_robot
from .resimulate import resimulate

DOUBLE_INTEGRATOR = LinearSystem([[0, 1], [0, 0]], [[0], [1]], [-1], [1])


def test_the_coarse_jacobian_matches_central_differences() -> None:
    """Two controls, so that a wrong order of the interval and control columns shows."""
    robot = pendulum_robot()
    rng = np.random.default_rng(5)
    x0 = np.array([0.3, -0.2, 0.1, 0.4])
    controls = rng.uniform(robot.lower, robot.upper, size=(4, 2))
    _, jacobian = coarse_terminal(robot, x0, controls, 0.3)
    assert jacobian.shape == (4, 4 * 2 + 1)
    for column in range(9):
        e = 1e-6 * (350.0 if column < 8 else 1.0)
        up, down = controls.copy().ravel(), controls.copy().ravel()
        tf_up = tf_down = 0.3
        if column < 8:
            up[column] += e
            down[column] -= e
        else:
            tf_up, tf_down = 0.3 + e, 0.3 - e
        numeric = (
            coarse_terminal(robot, x0, up.reshape(4, 2), tf_up)[0]
            - coarse_terminal(robot, x0, down.reshape(4, 2), tf_down)[0]
        ) / (2 * e)
        np.testing.assert_allclose(jacobian[:, column], numeric, rtol=1e-5, atol=1e-7)


def test_the_coarse_double_integrator_is_the_analytic_optimum() -> None:
    """Rest-to-rest over 1 with |u| <= 1: t_f = 2, u = -1 then +1, switch at 1 s, a grid
    point of the 20 equal intervals: the discrete optimum is the continuous one."""
    system = DOUBLE_INTEGRATOR
    x0, target = np.array([1.0, 0.0]), np.zeros(2)
    solution = solve_coarse(system, x0, target, final_time=1.3)
    assert solution is not None and solution.success
    assert solution.final_time == pytest.approx(2.0, abs=1e-6)
    assert solution.terminal_error < 1e-8
    pattern = bang_pattern(system, solution.controls, solution.final_time)
    assert list(pattern.initial) == [-1]
    np.testing.assert_allclose(pattern.switch_times[0], [1.0], atol=1e-6)


def test_the_bang_pattern_keeps_each_interval_mean_control() -> None:
    system = LinearSystem(np.zeros((2, 2)), np.eye(2), [-1, 0], [1, 4])
    controls = np.array([[0.95, 4.0], [-0.2, 4.0], [-1.0, 0.0], [0.1, 0.2]])
    pattern = bang_pattern(system, controls, 2.0)
    # u1: at the upper bound (0.95 is within BANG_SHARE), then 40 % of interval 2 up
    # first (it was up), then down, then 55 % of interval 4 up after the low part.
    assert list(pattern.initial) == [1, 1]
    np.testing.assert_allclose(pattern.switch_times[0], [0.7, 1.725])
    np.testing.assert_allclose(pattern.switch_times[1], [1.0])  # 0.2 is within 10 % of 0
    t = (np.arange(4000) + 0.5) * 2.0 / 4000
    means = pattern.controls(t, system.lower, system.upper).reshape(4, 1000, 2).mean(axis=1)
    np.testing.assert_allclose(means[:, 0], [1.0, -0.2, -1.0, 0.1], atol=2e-3)


def test_a_diverging_coarse_problem_gives_no_seed() -> None:
    """An unstable linear system the coarse horizons blow up on: no solution, no error."""
    system = LinearSystem([[300.0]], [[1.0]], [-1], [1])
    assert solve_coarse(system, np.array([1.0]), np.array([0.0]), final_time=20.0) is None


def test_the_coarse_seeds_are_ordered_fastest_first_and_within_the_switch_limit() -> None:
    robot = pendulum_robot()
    x0, target = np.array([1.838, 1.165, 0, 0]), np.array([-1.312, 1.803, 0, 0])
    seeds = list(coarse_guesses(Search(robot, x0, target, limit=8), (1.0, 2.0, 3.0)))
    assert seeds, "no coarse transcription reached the target"
    times = [s.final_time for s in seeds]
    assert times == sorted(times)
    assert all(max(s.switch_counts) <= 8 for s in seeds)
    assert list(coarse_guesses(Search(robot, x0, target, limit=1), (1.0,))) == []


def test_the_global_phase_certifies_the_issue_query() -> None:
    """Issue 19's double pendulum query, which generated starts alone left uncertified
    after 30 s (scratch run): the default plan certifies it within a 5 s budget, and an
    independent re-simulation of its torques reaches the goal."""
    robot = pendulum_robot()
    start, goal = [1.838, 1.165], [-1.312, 1.803]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        made = lagbang.plan(robot, start, goal, max_time=5.0)
    assert made.solver.status == "certified", made.message
    x = resimulate(robot, np.concatenate([start, [0.0, 0.0]]), made.schedule)
    np.testing.assert_allclose(x, np.concatenate([goal, [0.0, 0.0]]), atol=1e-6)
