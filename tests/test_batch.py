"""plan_many on a real Dask LocalCluster (two worker processes) and on thread pools:
the same plans as planning one query after the other, whatever dies on the way."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import lagbang
from lagbang.batch import FailureStatus, PlanFailure, Query, plan_many, plans_as_completed
from lagbang.batch.worker import RobotSource
from lagbang.robot.fingerprint import robot_fingerprint
from tests.plans import BAD_PENDULUM_QUERIES, DOUBLE_PENDULUM_URDF, short_motions
from tests.test_cli import run

distributed = pytest.importorskip("distributed", reason='pip install "lagbang[cluster]"')

#: Budget [s] of each plan.
MAX_TIME = 20.0


@pytest.fixture(scope="module")
def robot() -> lagbang.Robot:
    return lagbang.Robot.from_urdf(DOUBLE_PENDULUM_URDF)


@pytest.fixture(scope="module")
def queries() -> tuple[list, list]:
    """Twelve short motions, then the bad queries."""
    starts, goals = short_motions(12, seed=21)
    starts += [start for start, _, _ in BAD_PENDULUM_QUERIES]
    goals += [goal for _, goal, _ in BAD_PENDULUM_QUERIES]
    return starts, goals


@pytest.fixture(scope="module")
def sequential(robot, queries) -> list[lagbang.Plan | Exception]:
    """Each query planned in this process with lagbang.plan, or the error it raised."""
    out: list[lagbang.Plan | Exception] = []
    for start, goal in zip(*queries):
        try:
            out.append(lagbang.plan(robot, start, goal, max_time=MAX_TIME))
        except lagbang.InvalidInputError as error:
            out.append(error)
    return out


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with cluster, distributed.Client(cluster) as client:
        yield client


def assert_same(result: lagbang.Plan | PlanFailure, expected: lagbang.Plan | Exception) -> None:
    """``result`` of a batch is what planning alone gave: the same plan (t_f, status and
    switch times), or a failure with the message of the error planning alone raised."""
    if isinstance(expected, Exception):
        assert isinstance(result, PlanFailure), result
        assert result.status == FailureStatus.INVALID_INPUT
        assert result.message == str(expected) and result.error == "InvalidInputError"
        return
    assert isinstance(result, lagbang.Plan), result
    assert result.status == expected.status == "certified"
    np.testing.assert_allclose(result.final_time, expected.final_time, rtol=1e-12)
    assert result.switch_times.keys() == expected.switch_times.keys()
    for name, times in expected.switch_times.items():
        np.testing.assert_allclose(result.switch_times[name], times, rtol=1e-12, atol=1e-15)


def test_a_local_cluster_gives_the_sequential_plans(robot, queries, sequential, client):
    results = plan_many(robot, *queries, executor=client, max_time=MAX_TIME)
    assert len(results) == len(sequential)
    for result, expected in zip(results, sequential):
        assert_same(result, expected)
    for result, (_, _, fragment) in zip(results[-3:], BAD_PENDULUM_QUERIES):
        assert fragment in result.message
    pids = set(client.run(os.getpid).values())
    assert len(pids) == 2 and os.getpid() not in pids  # two worker processes did it


def test_any_executor_runs_a_batch_and_the_robot_is_not_shared(robot, queries, sequential):
    with ThreadPoolExecutor(2) as pool:
        results = plan_many(robot, *queries, executor=pool, max_time=MAX_TIME)
    for result, expected in zip(results, sequential):
        assert_same(result, expected)
        if isinstance(result, lagbang.Plan):
            assert result.robot is robot  # rebuilt around the caller's robot


def test_misuse_is_refused_before_anything_runs(robot):
    with pytest.raises(lagbang.InvalidInputError, match="goals: expected one per start"):
        plan_many(robot, [[0.0, 0.0]], [], workers=1)
    with pytest.raises(lagbang.InvalidInputError, match="cannot be pickled"):
        plan_many(robot, [[0.0, 0.0]], [[0.1, 0.1]], workers=1, progress=lambda text: None)
    with pytest.raises(lagbang.InvalidInputError, match="executor: must be"):
        plan_many(robot, [[0.0, 0.0]], [[0.1, 0.1]], executor="tcp://127.0.0.1:8786")
    in_memory = lagbang.Robot(robot.model)
    with pytest.raises(lagbang.InvalidInputError, match="has no URDF file"):
        plan_many(in_memory, [[0.0, 0.0]], [[0.1, 0.1]], workers=1)


def test_lagbang_batch_runs_on_a_scheduler(tmp_path, client, queries, sequential):
    starts, goals = short_motions(12, seed=21)
    path = tmp_path / "queries.csv"
    rows = [",".join(repr(float(v)) for v in (*a, *b)) for a, b in zip(starts, goals)]
    path.write_text("start_joint1,start_joint2,goal_joint1,goal_joint2\n" + "\n".join(rows))
    out = tmp_path / "results.jsonl"
    address = client.scheduler.address
    result = run(
        "batch", str(DOUBLE_PENDULUM_URDF), str(path), "--out", str(out), "--scheduler", address
    )
    assert result.returncode == 0, result.stderr
    assert "12 queries: 12 succeeded, 0 failed (12 certified)" in result.stdout
    records = sorted(
        (json.loads(line) for line in out.read_text().splitlines()), key=lambda item: item["index"]
    )
    assert [item["index"] for item in records] == list(range(12))
    for item, expected in zip(records, sequential):
        assert item["plan"]["final_time"] == pytest.approx(expected.final_time, rel=1e-12)


@pytest.mark.slow
def test_a_worker_killed_mid_batch_loses_and_repeats_nothing(robot, queries, sequential, client):
    count = 12  # the good queries
    starts, goals = queries
    batch = [Query(i, start, goal) for i, (start, goal) in enumerate(zip(starts[:count], goals))]
    workers = client.run(os.getpid)
    victim = next(iter(workers.values()))
    seen = []
    for index, result in plans_as_completed(robot, batch, executor=client, max_time=MAX_TIME):
        if not seen:  # the other queries are queued or running on both workers
            os.kill(victim, signal.SIGKILL)
        seen.append(index)
        assert_same(result, sequential[index])
    assert sorted(seen) == list(range(count))  # each once
    deadline = time.monotonic() + 30.0
    while victim in client.run(os.getpid).values() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert victim not in client.run(os.getpid).values()  # it did die


def test_a_worker_without_the_urdf_file_loads_it_from_its_text(robot):
    source = dataclasses.replace(RobotSource.of(robot), urdf="/nowhere/double_pendulum.urdf")
    loaded = source.load()
    assert robot_fingerprint(loaded) == robot_fingerprint(robot) == source.fingerprint
    assert loaded.joint_names == robot.joint_names
    np.testing.assert_array_equal(loaded.upper, robot.upper)
    with pytest.raises(lagbang.RobotModelError):
        dataclasses.replace(source, urdf_text=None).load()
    assert source.urdf_text is not None
    heavier = source.urdf_text.replace('<mass value="50"/>', '<mass value="51"/>')
    with pytest.raises(lagbang.RobotModelError, match="has other dynamics"):
        dataclasses.replace(source, urdf_text=heavier).load()
