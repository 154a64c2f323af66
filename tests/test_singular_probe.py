"""The singular-arc probe (``benchmarks/singular_probe.py``): on an r-theta motion that
``plan`` does not certify, a bang-singular extremal satisfies every necessary condition,
``pinocchio.aba`` driven by its controls reaches the goal, and it is faster than ``plan``'s
best bang-bang schedule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import lagbang

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"

pytest.importorskip("casadi")


@pytest.fixture(scope="module")
def probe_module():
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(BENCHMARKS))
        import singular_probe

        yield singular_probe


# r_theta, the double pendulum and the arms: tests/test_velocity_peers.py
@pytest.mark.parametrize("name", ["three_link", "three_link_no_gravity"])
def test_the_probe_fields_are_pinocchios(probe_module, name):
    import casadi as ca

    robot = probe_module.ROBOTS[name][0]()
    x, u, f = probe_module.robot_field(robot)
    rates = ca.Function("f", [x, u], [f])
    data = robot.model.createData()
    rng = np.random.default_rng(3)
    n = robot.model.nv
    for _ in range(5):
        q = rng.uniform(np.maximum(robot.position_lower, -2), np.minimum(robot.position_upper, 2))
        v, tau = rng.normal(size=n), rng.uniform(robot.lower, robot.upper)
        expected = pin.aba(robot.model, data, q, v, tau)
        got = np.asarray(rates(np.concatenate([q, v]), tau)).ravel()
        np.testing.assert_allclose(got, np.concatenate([v, expected]), rtol=1e-10, atol=1e-10)


def test_a_chattering_cluster_becomes_one_singular_arc(probe_module):
    schedule = lagbang.Schedule([1, -1], [[0.1, 0.12, 0.14, 0.16, 0.6], [0.7]], 1.0)
    structure = probe_module.singular_structure(schedule)
    assert structure.arcs == [[1, -1], ["S", -1], [1, -1], [-1, -1], [-1, 1]]
    assert structure.events == [(0, "entry"), (0, "exit"), (0, "switch"), (1, "switch")]
    assert structure.times == [0.1, 0.16, 0.6, 0.7, 1.0]


def test_a_cluster_needs_enough_switches_each_close_to_the_next(probe_module):
    gap = probe_module.CLUSTER_GAP
    two = lagbang.Schedule([1], [[0.1, 0.1 + gap / 2]], 1.0)
    assert "S" not in sum(probe_module.singular_structure(two).arcs, [])
    spread = lagbang.Schedule([1], [[0.1, 0.1 + gap, 0.1 + 2 * gap]], 1.0)  # not closer
    assert "S" not in sum(probe_module.singular_structure(spread).arcs, [])
    three = lagbang.Schedule([1], [[0.1, 0.1 + gap / 2, 0.1 + gap]], 1.0)
    assert probe_module.singular_structure(three).arcs == [[1], ["S"], [-1]]


def test_an_extremal_needs_every_condition(probe_module):
    check = {
        "wrong_sign": 0.0,
        "sigma_on_singular": 0.0,
        "hamiltonian": 0.0,
        "terminal_error": 0.0,
        "singular_control": 0.5,
        "kelley": -0.3,
        "shortest_arc": 0.1,
    }
    row = {"residual": 0.0, "replay_terminal_error": 0.0, "check": check}
    assert probe_module.is_extremal(row)
    for key, bad in [
        ("wrong_sign", 1e-6),
        ("singular_control", 1.01),
        ("kelley", 0.0),
        ("shortest_arc", -1e-9),
    ]:
        assert not probe_module.is_extremal(row | {"check": check | {key: bad}}), key
    assert not probe_module.is_extremal(row | {"residual": 1e-9})
    assert not probe_module.is_extremal(row | {"replay_terminal_error": 1e-7})


@pytest.mark.slow
def test_a_singular_extremal_beats_the_best_bang_bang_plan(probe_module):
    # r-theta motion #1 of benchmarks/results/global.json, which no run certified
    from bench_global import ROBOTS, motions

    start, goal = motions(ROBOTS["r_theta"][0](), "r_theta", 2)[1]
    row = probe_module.probe(ROBOTS["r_theta"][0](), np.array(start), np.array(goal))
    assert row["plan"]["status"] == "not_certified"
    assert any(kinds[0] == "S" for kinds in row["structure"])  # tau_theta's chattering
    assert all(kinds[1] != "S" for kinds in row["structure"])
    check = row["check"]
    assert row["residual"] < 1e-10
    assert check["terminal_error"] < 1e-8 and row["replay_terminal_error"] < 1e-8
    assert check["wrong_sign"] < 1e-8 and check["sigma_on_singular"] < 1e-8
    assert check["hamiltonian"] < 1e-8 and check["shortest_arc"] > 0
    assert check["singular_control"] < 1 and check["kelley"] < 0
    assert row["final_time"] < row["plan"]["final_time"] - 1e-4
    # the check sees a bang arc of F_r on the wrong bound
    robot = ROBOTS["r_theta"][0]()
    model = probe_module.Model.of(*probe_module.robot_field(robot), robot.lower, robot.upper)
    arcs = [[k if k == "S" else int(k) for k in kinds] for kinds in row["structure"]]
    events = [tuple(e) for e in row["events"]]
    p = np.concatenate([row["costate_0"], np.diff([0.0, *row["arc_ends"]])])
    x0, xg = np.concatenate([start, [0, 0]]), np.concatenate([goal, [0, 0]])
    flipped = [list(kinds) for kinds in arcs]
    flipped[0][1] = -flipped[0][1]
    wrong = probe_module.Structure(flipped, events, row["arc_ends"])
    arcs = probe_module.trajectory(model, wrong, p, x0)
    assert probe_module.check(model, arcs, xg)["wrong_sign"] > 1e-3
