"""Plan factories shared by the plan, export, CLI and plot tests.

``solved_plan`` builds a :class:`lagbang.Plan` from the switching-time
engine alone (a thesis guess, no minimum-time search), so export and plot tests
do not depend on :func:`lagbang.minimum_time`. ``use_engine_solver`` makes
:func:`lagbang.plan` use the same engine, for tests of the limit checks.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from lagbang import Robot, Schedule, solve_switching_times
from lagbang.plans import Plan, SolverReport
from lagbang.plans.limits import check_limits
from lagbang.simulate import sample_states

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
DOUBLE_PENDULUM_URDF = ROBOTS_DIR / "double_pendulum.urdf"
R_THETA_URDF = ROBOTS_DIR / "r_theta.urdf"

#: Ex. 5.4 in joint terms: start, goal [rad] and the thesis's case (a)-2 guess.
PENDULUM_START = np.zeros(2)
PENDULUM_GOAL = np.array([-np.pi / 3, 2 * np.pi / 3])
PENDULUM_GUESS = Schedule([-1, 1], [[0.054], [0.319, 0.453]], 0.46)

#: Ex. 5.2 in joint order [theta, r]: start, goal and the thesis's guess.
R_THETA_START = np.array([0.0, 1.0])
R_THETA_GOAL = np.array([np.pi / 2, 1.0])
R_THETA_GUESS = Schedule([1, 1], [[0.0, 0.5, 1.0], [0.0, 0.5, 1.0]], 1.0)

#: Skip marker for tests that need the minimum-time search.
needs_minimum_time = pytest.mark.skipif(
    importlib.util.find_spec("lagbang.search.minimum_time") is None,
    reason="lagbang.search.minimum_time (the minimum-time search) is not written yet",
)


def pendulum_robot(tmp_path: Path | None = None, velocity_limit: float | None = None) -> Robot:
    """The Ex. 5.4 robot; with ``velocity_limit`` [rad/s], from a copy of its URDF using it."""
    if velocity_limit is None:
        return Robot.from_urdf(DOUBLE_PENDULUM_URDF)
    assert tmp_path is not None
    text = DOUBLE_PENDULUM_URDF.read_text().replace(
        'velocity="20"', f'velocity="{velocity_limit}"'
    )
    path = tmp_path / "slow_pendulum.urdf"
    path.write_text(text)
    return Robot.from_urdf(path)


def solve(
    robot: Robot, x0: np.ndarray, target: np.ndarray, guess: Schedule
) -> types.SimpleNamespace:
    """A result with the fields of ``MinimumTimeResult``, from the switching-time engine."""
    result = solve_switching_times(robot, x0, target, guess)
    return types.SimpleNamespace(
        schedule=result.schedule,
        final_time=result.schedule.final_time,
        certificate=types.SimpleNamespace(
            ok=True, worst_violation=0.0, message="switching-time engine only (test)"
        ),
        iterations=result.iterations,
        wall_time=result.wall_time,
        success=result.success,
        status=result.status,
        message=result.message,
        terminal_error=result.terminal_error,
        extremals=[],
        starts=1,
    )


def solved_plan(robot: Robot | None = None) -> Plan:
    """The converged Ex. 5.4 plan (t_f ~ 0.46 s), limits checked on 2001 samples."""
    robot = pendulum_robot() if robot is None else robot
    x0 = np.concatenate((PENDULUM_START, np.zeros(2)))
    target = np.concatenate((PENDULUM_GOAL, np.zeros(2)))
    result = solve(robot, x0, target, PENDULUM_GUESS)
    assert result.success, result.message
    times = np.linspace(0.0, result.final_time, 2001)
    return Plan(
        robot=robot,
        start=x0,
        goal=target,
        schedule=result.schedule,
        certificate=result.certificate,
        terminal_error=result.terminal_error,
        solver=SolverReport.of(result),
        limit_violations=check_limits(
            robot, times, sample_states(robot, x0, result.schedule, times)
        ),
    )


def use_engine_solver(monkeypatch: pytest.MonkeyPatch, default: Schedule | None = None) -> None:
    """Make ``lagbang.plan`` solve with the engine from ``default`` (or the guess it passes)."""

    def minimum_time(system, x0, target, guess=None, **options):  # noqa: ANN001, ANN202
        return solve(system, x0, target, guess if default is None else default)

    module = types.ModuleType("lagbang.search.minimum_time")
    module.minimum_time = minimum_time  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "lagbang.search.minimum_time", module)


def short_motions(count: int, seed: int = 0) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """``count`` seeded rest-to-rest double-pendulum motions of at most 0.3 rad per joint
    from starts within 0.5 rad of zero [rad]: each plans in about 0.1 s."""
    rng = np.random.default_rng(seed)
    starts = [rng.uniform(-0.5, 0.5, 2) for _ in range(count)]
    goals = [start + rng.uniform(-0.3, 0.3, 2) for start in starts]
    return starts, goals


#: Double-pendulum queries that cannot be planned: (start, goal) [rad], and a fragment of
#: the message that says why.
BAD_PENDULUM_QUERIES = [
    ([0.0], [0.1, 0.1], "expected 2 values, got 1"),
    ([0.0, 0.0], [float("nan"), 0.1], "NaN"),
    ([0.0, 0.0], [4.0, 0.1], "above its URDF position limits"),
]
