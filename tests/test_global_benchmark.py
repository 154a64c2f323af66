"""The global benchmark of ``benchmarks/`` (issue 19): its motions, the transcription's
starts and bang patterns, the refinement, the reference, and the doc's quote."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

import lagbang

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")  # bench_global sets them


@pytest.fixture(scope="module", autouse=True)
def benchmarks_on_path():
    saved = {key: os.environ.get(key) for key in THREADS}
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(BENCHMARKS))
        yield
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


def test_the_doc_quotes_the_committed_global_json():
    from global_report import BEGIN, DOC, END, RESULTS, summary_block

    block = summary_block(json.loads(RESULTS.read_text()))
    assert block.startswith(BEGIN) and block.endswith(END)
    assert block in DOC.read_text(), (
        "docs/search-effort.md is stale: run `python benchmarks/bench_global.py --report`"
    )


def test_the_readme_quotes_the_committed_global_json():
    from global_report import README, README_BEGIN, README_END, RESULTS, readme_block

    block = readme_block(json.loads(RESULTS.read_text()))
    assert block.startswith(README_BEGIN) and block.endswith(README_END)
    assert block in README.read_text(), (
        "README.md is stale: run `python benchmarks/bench_global.py --report`"
    )


def test_the_bang_pattern_merges_equal_signs_and_switches_at_the_boundaries():
    pytest.importorskip("casadi")
    from global_transcription import bang_pattern

    controls = np.array([[3.0, -1.0], [2.0, 0.0], [-1.0, -2.0], [-3.0, 0.5]])
    schedule = bang_pattern(controls, 2.0)  # intervals of 0.5 s
    assert schedule.initial.tolist() == [1, -1]
    np.testing.assert_allclose(schedule.switch_times[0], [1.0])
    np.testing.assert_allclose(schedule.switch_times[1], [1.5])  # the zero keeps -1
    assert schedule.final_time == 2.0


def test_the_starts_are_rest_to_rest_within_the_limits_and_scale_in_time():
    pytest.importorskip("casadi")
    from global_transcription import GUESSES, guesses

    robot = lagbang.Robot.from_urdf(BENCHMARKS.parent / "robots" / "three_link.urdf", gravity=0.0)
    start, goal = np.array([0.1, -0.2, 0.3]), np.array([0.15, -0.25, 0.32])
    made = {g.name: g for g in guesses(robot, start, goal, 40)}
    assert list(made) == list(GUESSES)
    for guess in made.values():
        np.testing.assert_allclose(guess.states[0], np.r_[start, 0, 0, 0], atol=1e-15)
        np.testing.assert_allclose(guess.states[-1], np.r_[goal, 0, 0, 0], atol=1e-12)
        assert np.all(np.abs(guess.controls) <= robot.upper)
    assert made["line-2"].final_time == pytest.approx(2 * made["line-1"].final_time)
    # without gravity, doubling the duration of the same path quarters every torque
    # (but those clipped to the limits)
    line1, line2 = made["line-1"].controls, made["line-2"].controls
    free = np.abs(line1) < robot.upper
    assert free.mean() > 0.5
    np.testing.assert_allclose(line2[free], line1[free] / 4, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(np.abs(made["bang-1.5"].controls), np.tile(robot.upper, (40, 1)))


def test_a_refined_transcription_certifies_the_plan_of_the_double_pendulum():
    pytest.importorskip("casadi")
    from _velocity_peers.transcription import VelocityTranscription
    from global_transcription import bang_pattern, guesses, refine

    robot = lagbang.Robot.from_urdf(BENCHMARKS.parent / "robots" / "double_pendulum.urdf")
    start, goal = np.array([-0.25, 1.36]), np.array([-0.72, -1.41])
    transcription = VelocityTranscription(robot.model, 100)
    guess = guesses(robot, start, goal, 100)[1]
    solve = transcription.solve_from(start, goal, robot.upper, np.full(2, np.inf), guess)
    assert solve["success"], solve["status"]
    refined = refine(robot, start, goal, bang_pattern(solve["controls"], solve["final_time"]), 30)
    made = lagbang.plan(robot, start, goal, velocity_limits=None)
    assert refined["status"] == made.solver.status == "certified"
    assert refined["final_time"] == pytest.approx(made.final_time, rel=1e-9)
    # piecewise-constant torques on 100 intervals: a little slower than the exact switches
    assert made.final_time < solve["final_time"] < made.final_time * (1 + 1e-3)


def test_the_reference_is_the_fastest_certified_run():
    pytest.importorskip("casadi")
    from bench_global import reference

    def refined(status, final_time):
        return {"refined": {"status": status, "final_time": final_time}}

    row = {
        "plan": {"extremals": [{"final_time": 1.2}]},
        "thorough": {"extremals": [{"final_time": 1.1}, {"final_time": 1.3}]},
        "transcription": [
            {"start": "line-1", **refined("certified", 1.05)},
            {"start": "line-2", **refined("not_certified", 1.0)},
            {"start": "bang-1", **refined("unreachable", 0.9)},
        ],
    }
    assert reference(row) == (1.05, ["transcription line-1"])
    row["transcription"] = [{"start": "line-2", **refined("certified", 1.1 * (1 + 1e-7))}]
    assert reference(row) == (1.1, ["thorough", "transcription line-2"])
    row["plan"]["extremals"] = row["thorough"]["extremals"] = []
    assert reference(row) == (1.1 * (1 + 1e-7), ["transcription line-2"])
    row["transcription"] = []
    assert reference(row) == (None, [])


@pytest.mark.slow  # loads UR5 and Panda
def test_there_are_forty_motions_inside_the_position_limits():
    pytest.importorskip("casadi")
    from bench_global import ROBOTS, motions

    total = 0
    for name, (build, count, _) in ROBOTS.items():
        robot = build()
        for start, goal in motions(robot, name, count):
            for q in (start, goal):
                assert np.all(robot.position_lower < q) and np.all(q < robot.position_upper)
        assert motions(robot, name, 1) == motions(robot, name, count)[:1]  # subsets agree
        total += count
    assert total >= 40


def test_an_uncertified_schedule_below_the_reference_is_named():
    """A refined transcription that reaches the goal faster than the certified
    reference without a certificate bounds the optimum from above: the report says so."""
    from global_report import uncertified_below

    def run(status, final_time):
        return {"solver_status": status, "final_time": final_time}

    row = {
        "index": 1,
        "reference": 0.2562,
        "plan": run("certified", 0.2617),
        "thorough": run("not_certified", 0.2600),  # slower than the reference
        "transcription": [
            {"start": "line-1", "refined": {"status": "certified", "final_time": 0.2562}},
            {"start": "bang-0.75", "refined": {"status": "not_certified", "final_time": 0.2552}},
            {"start": "bang-1.5", "refined": {"status": "unreachable", "final_time": 0.2}},
        ],
    }
    assert uncertified_below("ur5", row) == (
        "ur5 #1 (transcription bang-0.75 refined, t_f 0.2552 s, -3.90e-03)"
    )
    row["transcription"][1]["refined"]["status"] = "certified"
    assert uncertified_below("ur5", row) is None
    assert uncertified_below("ur5", {**row, "reference": None}) is None
