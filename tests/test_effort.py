"""Search effort and the optimality report (lagbang/search/effort.py, issue 19)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import lagbang
from lagbang.exceptions import InvalidInputError
from lagbang.search.effort import EFFORTS, Extremal, add_extremal, effort_named
from tests.plans import pendulum_robot
from tests.resimulate import resimulate


def test_an_unknown_effort_is_refused_naming_the_levels() -> None:
    with pytest.raises(InvalidInputError, match=r"\['global', 'quick', 'thorough'\]"):
        effort_named("exhaustive")
    system = lagbang.LinearSystem([[0, 1], [0, 0]], [[0], [1]], lower=[-1], upper=[1])
    with pytest.raises(InvalidInputError, match="effort"):
        lagbang.minimum_time(system, [1, 0], [0, 0], effort=3)
    assert effort_named("quick") is EFFORTS["quick"]


def test_the_report_keeps_distinct_extremals_fastest_first() -> None:
    schedule = lagbang.Schedule([1], [[1.0]], 2.0)
    found: list[Extremal] = []
    add_extremal(found, Extremal(2.0, "u1: +-", schedule))
    add_extremal(found, Extremal(1.5, "u1: -+-", schedule))
    add_extremal(found, Extremal(2.0 * (1 + 1e-6), "u1: +-", schedule))  # the same again
    add_extremal(found, Extremal(2.0, "u1: -+", schedule))  # same t_f, other structure
    assert [(e.final_time, e.structure) for e in found] == [
        (1.5, "u1: -+-"),
        (2.0, "u1: +-"),
        (2.0, "u1: -+"),
    ]


# Double pendulum (robots/double_pendulum.urdf, gravity on) rest-to-rest motions with
# several certified extremals (seeded scan, issue 19); on the first the quick search
# returns a slower one: the thorough search lists them and returns the fastest, and so
# does the default plan (its global phase).
MOTIONS = [
    ([0.4, 0.914], [-1.248, -1.779]),
    ([-0.954, -0.806], [1.257, -1.632]),
]


@pytest.mark.slow
@pytest.mark.parametrize(("start", "goal"), MOTIONS)
def test_a_thorough_plan_reports_every_extremal_and_returns_the_fastest(start, goal) -> None:
    robot = pendulum_robot()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        quick = lagbang.plan(robot, start, goal, effort="quick", max_time=10.0)
        default = lagbang.plan(robot, start, goal, max_time=10.0)  # effort="global"
        thorough = lagbang.plan(robot, start, goal, effort="thorough", max_time=10.0)
    assert quick.status == default.status == thorough.status == "certified", thorough.message
    assert default.final_time <= thorough.final_time * (1 + 1e-6)  # the global phase's
    times = [e.final_time for e in thorough.extremals]
    assert len(times) >= 2 and times == sorted(times)
    assert thorough.final_time == pytest.approx(times[0], rel=1e-12)
    assert thorough.final_time <= quick.final_time * (1 + 1e-6)
    assert thorough.starts > quick.starts
    for extremal in thorough.extremals:  # each one is a motion to the goal
        x0 = np.concatenate([start, [0.0, 0.0]])
        x = resimulate(robot, x0, extremal.schedule)
        np.testing.assert_allclose(x, np.concatenate([goal, [0.0, 0.0]]), atol=1e-6)


def test_the_doc_quotes_the_committed_effort_json(monkeypatch: pytest.MonkeyPatch) -> None:
    import json
    from pathlib import Path

    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import bench_effort
    from _quotes import quoted

    results = json.loads(bench_effort.RESULTS.read_text())
    assert quoted(bench_effort.DOC, bench_effort.BEGIN, bench_effort.END) == (
        bench_effort.summary_block(results)
    ), "docs/search-effort.md is stale: run `python benchmarks/bench_effort.py`"
