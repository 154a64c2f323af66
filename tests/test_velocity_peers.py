"""The velocity-limit peers of ``benchmarks/`` (issue 18): symbolic dynamics against
Pinocchio, the motion list, both peers on the small robots, and the README's tables."""

import json
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="module", autouse=True)
def benchmarks_on_path():
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(BENCHMARKS))
        yield


def motion(name):
    from velocity_motions import VELOCITY_MOTIONS

    return next(m for m in VELOCITY_MOTIONS if m.name == name)


@pytest.mark.slow  # loads the four robots: ~8 s on the shared machine
def test_motions_are_inside_the_position_limits_with_positive_velocity_limits():
    from velocity_motions import VELOCITY_MOTIONS

    assert len({m.name for m in VELOCITY_MOTIONS}) == len(VELOCITY_MOTIONS)
    robots = {m.robot: m.load_robot() for m in VELOCITY_MOTIONS}  # one load per robot
    for m in VELOCITY_MOTIONS:
        robot = robots[m.robot]
        for q in (m.start_array, m.goal_array):
            assert q.shape == (robot.n_joints,)
            assert np.all(q >= robot.position_lower) and np.all(q <= robot.position_upper)
        limits = m.velocity_limit(robot)
        assert np.all(limits > 0) and np.all(np.isfinite(limits))


@pytest.mark.parametrize("name", ["ur5", "panda", "double_pendulum", "r_theta"])
def test_symbolic_dynamics_equal_pinocchio(name):
    pytest.importorskip("casadi")
    from _velocity_peers.casadi_dynamics import check_against_pinocchio
    from velocity_motions import VelocityMotion

    robot = VelocityMotion("", name, (), ()).load_robot()
    rnea_error, aba_error = check_against_pinocchio(robot.model, samples=10)
    np.testing.assert_allclose([rnea_error, aba_error], 0.0, atol=1e-10)


def test_toppra_and_the_transcription_honour_both_limits_on_r_theta():
    pytest.importorskip("toppra")
    pytest.importorskip("casadi")
    from _velocity_peers.toppra_ import solve_toppra
    from _velocity_peers.transcription import (
        VelocityTranscription,
        initial_guesses,
        solve_transcription,
    )

    m = motion("r_theta-5.2")
    robot = m.load_robot()
    model, tau_max, v_max = robot.model, robot.upper, m.velocity_limit(robot)
    toppra, trajectory = solve_toppra(model, m.start_array, m.goal_array, tau_max, v_max)
    assert toppra.success and toppra.check.within(ratio_tol=1e-6, goal_tol=1e-9)
    guesses = initial_guesses(model, trajectory, toppra.final_time, tau_max)
    direct, controls = solve_transcription(
        VelocityTranscription(model), m.start_array, m.goal_array, tau_max, v_max, guesses
    )
    assert direct.success, direct.message
    assert controls.shape == (100, 2)
    # the velocity bound holds at the nodes only: the replay may exceed it slightly between
    assert direct.check.within(ratio_tol=2e-3, goal_tol=1e-6)
    # the free path is faster than the straight one (the torque-only optimum: 1.9644 s)
    assert 1.9644 < direct.final_time < toppra.final_time


def test_readme_and_doc_quote_the_committed_velocity_limits_json():
    from _quotes import quoted
    from velocity_report import BEGIN, DOC, END, README, RESULTS, arms_block, readme_block

    results = json.loads(RESULTS.read_text())
    stale = "is stale: run `python benchmarks/velocity_report.py`"
    assert quoted(README, BEGIN, END) == readme_block(results), f"benchmarks/README.md {stale}"
    assert quoted(DOC, BEGIN, END) == arms_block(results), f"docs/velocity-limits.md {stale}"


def test_unknown_start_is_refused_with_the_valid_choices():
    pytest.importorskip("casadi")
    from _velocity_peers.transcription import initial_guesses

    with pytest.raises(ValueError, match="toppra_faster"):
        initial_guesses(None, None, 1.0, np.ones(2), starts=["straight"])


def test_the_doc_quotes_the_committed_position_limits_json():
    pytest.importorskip("toppra")
    pytest.importorskip("casadi")
    import bench_position_limits as bench
    from _quotes import quoted

    results = json.loads(bench.RESULTS.read_text())
    assert quoted(bench.DOC, bench.BEGIN, bench.END) == bench.summary_block(results), (
        "docs/velocity-limits.md is stale: run `python benchmarks/bench_position_limits.py "
        "--report`"
    )


def test_random_panda_motions_are_inside_the_box_and_seeded():
    pytest.importorskip("toppra")
    pytest.importorskip("casadi")
    from bench_position_limits import DISPLACEMENT, MARGIN, random_motions

    from lagbang import Robot

    robot = Robot.from_example_robot_data("panda")
    first, again = random_motions(robot, 5, 18), random_motions(robot, 5, 18)
    inset = MARGIN * (robot.position_upper - robot.position_lower)
    for (start, goal), (start_again, goal_again) in zip(first, again):
        np.testing.assert_array_equal(start, start_again)
        np.testing.assert_array_equal(goal, goal_again)
        for q in (start, goal):
            assert np.all(q >= robot.position_lower + inset)
            assert np.all(q <= robot.position_upper - inset)
        assert np.all(np.abs(goal - start) <= DISPLACEMENT)
