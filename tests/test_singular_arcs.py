"""A singular optimum is recognised and named (lagbang/singular_arcs.py, issue 19)."""

from __future__ import annotations

import time

import numpy as np
import pytest

import lagbang
from lagbang.certificate.singular_arcs import singular_stretches


def speed_loss() -> lagbang.ControlAffineSystem:
    """x1' = 1 - x2^2, x2' = u, |u| <= 1: x1 grows fastest with x2 held at 0 (u = 0)."""
    return lagbang.ControlAffineSystem(
        lambda x: np.array([1.0 - x[1] ** 2, 0.0]),
        lambda x: np.array([[0.0], [1.0]]),
        [-1.0],
        [1.0],
        drift_jacobian=lambda x: np.array([[0.0, -2.0 * x[1]], [0.0, 0.0]]),
        input_jacobian=lambda x: np.zeros((2, 1, 2)),
    )


def test_a_singular_optimum_comes_back_named_within_its_budget() -> None:
    """From (0, 0.5) to (1, 0) the optimum is u = -1 for 0.5 s (x1 gains 0.5 - 1/24),
    then the singular arc u = 0 for the rest: t_f = 1 + 1/24 s. No bang-bang schedule
    is an extremal; the result is the best bang-bang approximation, not certified,
    and its message names the singular stretch."""
    started = time.perf_counter()
    result = lagbang.minimum_time(speed_loss(), [0.0, 0.5], [1.0, 0.0], max_time=10.0)
    assert time.perf_counter() - started < 10.0 * 1.1
    assert result.status == "not_certified"
    assert abs(result.terminal_error).max() <= 1e-6
    optimum = 1.0 + 1.0 / 24.0
    assert optimum <= result.final_time <= optimum * 1.01
    assert "u1's switching function stays within" in result.message
    assert "singular arc" in result.message
    assert result.certificate is not None
    (stretch,) = singular_stretches(result.certificate)
    assert stretch.control == 0 and stretch.start < 0.6 and stretch.end > 1.0


def test_a_singular_arm_optimum_is_reported_well_inside_the_budget() -> None:
    """A three-link motion of the global benchmark (three_link #3) whose first start
    ends on singular stretches of the shoulder and wrist. Every later start missed
    the target, so the search spent the 60 s budget (global.json at commit 4f10160) before
    the default effort stopped :data:`AFTER_UNPROVABLE` starts after it; thorough
    does not stop there."""
    from pathlib import Path

    from lagbang.search.effort import AFTER_UNPROVABLE, EFFORTS

    robot = lagbang.Robot.from_urdf(Path(__file__).parents[1] / "robots" / "three_link.urdf")
    start = [1.1293067054958552, 1.3637675224006194, -0.40146793964716854]
    goal = [0.61959808847035, -1.5956240766832233, 0.12113913317400749]
    began = time.perf_counter()
    with pytest.warns(UserWarning, match="the trajectory violates"):  # torque only: speeds
        made = lagbang.plan(robot, start, goal, velocity_limits=None, strict_limits=False)
    assert time.perf_counter() - began < 30.0  # of the default 60 s
    assert made.solver.status == "not_certified"
    assert "singular arc" in made.message
    assert f"the search stopped {AFTER_UNPROVABLE} starts after the first" in made.message
    assert "stopped at the time budget" not in made.message
    assert made.certificate is not None and singular_stretches(made.certificate)
    assert EFFORTS["thorough"].after_unprovable is None
