"""``lagbang batch``: the query file, the results file, interrupted runs that resume,
and the default process pool surviving a worker that dies."""

from __future__ import annotations

import io
import json
import multiprocessing
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import lagbang
from lagbang.batch import FailureStatus, Query, plans_as_completed
from lagbang.batch.command import dask_client
from lagbang.batch.progress import Progress
from lagbang.batch.queries import read_queries
from lagbang.batch.results import read_done
from lagbang.cli import main
from lagbang.plans.motion import plan_from_dict
from tests.plans import BAD_PENDULUM_QUERIES, DOUBLE_PENDULUM_URDF, short_motions
from tests.test_cli import assert_clean_failure, run

HEADER = "start_joint1,start_joint2,goal_joint1,goal_joint2"
#: Queries of the CLI runs: short motions, then rows that are no query or a bad one.
COUNT = 10


def write_queries(path: Path) -> Path:
    starts, goals = short_motions(COUNT, seed=3)
    rows = [",".join(repr(float(v)) for v in (*a, *b)) for a, b in zip(starts, goals)]
    rows += ["0,0,0.1", "0,0,abc,0.1", "0,0,nan,0.1", "0,0,4.0,0.1"]
    path.write_text(HEADER + "\n" + "\n".join(rows) + "\n")
    return path


def records(path: Path, times: bool = False) -> list[dict]:
    """The records of a results file in query order; without their solve times (the one
    field that differs between two runs of the same batch) unless ``times``."""
    out = [json.loads(line) for line in path.read_text().splitlines()]
    for item in out:
        if item["plan"] is not None and not times:
            del item["plan"]["solver"]["wall_time"]
    return sorted(out, key=lambda item: item["index"])


def batch(queries: Path, out: Path, *options: str) -> list[str]:
    robot = str(DOUBLE_PENDULUM_URDF)
    return [sys.executable, "-m", "lagbang", "batch", robot, str(queries), "--out", str(out),
            *options]  # fmt: skip


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> tuple[Path, Path]:
    """The query file and the results of one run of it that nothing interrupted."""
    folder = tmp_path_factory.mktemp("batch")
    queries, out = write_queries(folder / "queries.csv"), folder / "results.jsonl"
    result = subprocess.run(batch(queries, out, "--workers", "2"), capture_output=True,
                            text=True, timeout=120, check=False)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert f"{COUNT + 4} queries: {COUNT} succeeded, 4 failed" in result.stdout
    assert f"({COUNT} certified, 4 invalid_input)" in result.stdout
    return queries, out


def test_every_row_has_one_record_and_the_plans_check_out(uninterrupted):
    queries, out = uninterrupted
    found = records(out, times=True)
    assert [item["index"] for item in found] == list(range(COUNT + 4))
    robot = lagbang.Robot.from_urdf(DOUBLE_PENDULUM_URDF)
    starts, goals = short_motions(COUNT, seed=3)
    for item, start, goal in zip(found, starts, goals):
        alone = lagbang.plan(robot, start, goal, max_time=60.0)
        assert item["status"] == alone.status == "certified" and item["success"]
        assert item["plan"]["final_time"] == alone.final_time
        again = plan_from_dict(item["plan"], robot)  # re-simulated, re-certified
        assert again.status == "certified"
    messages = [item["message"] for item in found[COUNT:]]
    assert "line 12 has 3 cells where the header has 4" in messages[0]
    assert "line 13, column 'goal_joint1': 'abc' is not a number" in messages[1]
    for message, (_, _, fragment) in zip(messages[2:], BAD_PENDULUM_QUERIES[1:]):
        assert fragment in message
    assert {item["status"] for item in found[COUNT:]} == {FailureStatus.INVALID_INPUT}


@pytest.mark.slow
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_batch_resumes_to_the_same_results(tmp_path, uninterrupted, stop):
    queries, full = uninterrupted
    out = tmp_path / "results.jsonl"
    process = subprocess.Popen(batch(queries, out, "--workers", "1"), stderr=subprocess.PIPE,
                               stdout=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and (not out.exists() or out.read_text().count("\n") < 6):
        time.sleep(0.05)
    process.send_signal(stop)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 128 + stop, stderr
    assert "Traceback" not in stderr
    written = out.read_text().count("\n")
    assert 6 <= written < COUNT + 4  # stopped part-way
    with out.open("a") as stream:  # and a crash in the middle of a write
        stream.write('{"index": 3, "key": "0123')
    result = subprocess.run(batch(queries, out, "--workers", "2"), capture_output=True,
                            text=True, timeout=120, check=False)  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert f"; {written} from an earlier run" in result.stdout
    assert records(out) == records(full)


@pytest.mark.slow
def test_the_default_pool_survives_a_worker_that_dies():
    robot = lagbang.Robot.from_urdf(DOUBLE_PENDULUM_URDF)
    starts, goals = short_motions(8, seed=8)
    queries = [Query(i, start, goal) for i, (start, goal) in enumerate(zip(starts, goals))]
    before = set(multiprocessing.active_children())
    seen = []
    for index, result in plans_as_completed(robot, queries, workers=2, max_time=60.0):
        if not seen:
            pool = [child for child in multiprocessing.active_children() if child not in before]
            assert len(pool) == 2
            os.kill(pool[0].pid, signal.SIGKILL)
        seen.append(index)
        alone = lagbang.plan(robot, starts[index], goals[index], max_time=60.0)
        assert result.final_time == alone.final_time and result.status == "certified"
    assert sorted(seen) == list(range(len(queries)))


def test_a_malformed_query_file_is_one_clear_error(tmp_path):
    joints = ["joint1", "joint2"]
    cases = {
        "": "is empty; write a header row",
        "start_joint1,goal_joint1,goal_joint2\n": "lacks column(s) ['start_joint2']",
        HEADER + ",speed\n": "has unknown column(s) ['speed']",
        HEADER + ",goal_joint2\n": "repeats ['goal_joint2']",
        HEADER + ",start_velocity_joint1\n": "lacks column(s) ['start_velocity_joint2']",
    }
    for text, fragment in cases.items():
        path = tmp_path / "queries.csv"
        path.write_text(text)
        with pytest.raises(lagbang.InvalidInputError, match=re.escape(fragment)):
            read_queries(path, joints, {})
    path.write_bytes(b"\xff\xfe" + HEADER.encode("utf-16-le"))
    with pytest.raises(lagbang.InvalidInputError, match="is not a CSV text file"):
        read_queries(path, joints, {})
    result = run("batch", str(DOUBLE_PENDULUM_URDF), str(path), "--out", str(tmp_path / "r"))
    assert_clean_failure(result, "lagbang batch: error:", "is not a CSV text file")


def test_velocities_and_a_max_time_column_reach_the_plan(tmp_path):
    path = tmp_path / "queries.csv"
    columns = "start_velocity_joint1,start_velocity_joint2,goal_velocity_joint2,"
    columns += "goal_velocity_joint1,max_time"
    path.write_text(f"{HEADER},{columns}\n0,0,0.2,0.1,0.5,0,-0.25,0.125,7.5\n")
    (row,) = read_queries(path, ["joint1", "joint2"], {"options": {"max_time": 1.0}})
    assert row.query is not None
    np.testing.assert_array_equal(row.query.start_velocity, [0.5, 0.0])
    np.testing.assert_array_equal(row.query.goal_velocity, [0.125, -0.25])
    assert row.query.options == {"max_time": 7.5}


def test_a_results_file_of_another_batch_is_refused(tmp_path, uninterrupted):
    queries, full = uninterrupted
    out = tmp_path / "results.jsonl"
    out.write_text(full.read_text())
    result = run("batch", str(DOUBLE_PENDULUM_URDF), str(queries), "--out", str(out),
                 "--max-time", "30")  # fmt: skip
    assert_clean_failure(result, "holds the result of another batch", "give another --out")
    out.write_text("not json\n")
    keys = [row.key for row in read_queries(queries, ["joint1", "joint2"], {})]
    with pytest.raises(lagbang.InvalidInputError, match="line 1 of .* is not a lagbang batch"):
        read_done(str(out), keys)


def test_progress_is_a_bar_on_a_terminal_and_lines_elsewhere():
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    screen, log = Terminal(), io.StringIO()
    for stream in (screen, log):
        progress = Progress(4, 1, 0, stream)
        progress.add(True)
        progress.add(False)
        progress.add(True)
        progress.close()
    assert "\r\033[K[" + "#" * 12 + "." * 12 + "] 2/4 done, 0 failed" in screen.getvalue()
    assert "ETA" in screen.getvalue() and screen.getvalue().endswith("\n")
    lines = log.getvalue().splitlines()
    assert lines[0].startswith("lagbang batch: 1/4 done, 0 failed, ")
    assert lines[-1].startswith("lagbang batch: 4/4 done, 1 failed, ")
    assert "\r" not in log.getvalue()


def test_the_readmes_quote_the_committed_batch_json(monkeypatch):
    monkeypatch.syspath_prepend(str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from _quotes import quoted
    from bench_batch import BEGIN, END, READMES, RESULTS, readme_block

    expected = readme_block(json.loads(RESULTS.read_text()))
    for readme in READMES:
        assert quoted(readme, BEGIN, END) == expected, (
            f"{readme} is stale: run `python benchmarks/bench_batch.py --report`"
        )


def test_without_dask_the_scheduler_option_says_how_to_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    with pytest.raises(
        lagbang.InvalidInputError, match=re.escape('pip install "lagbang[cluster]"')
    ):
        with dask_client("tcp://127.0.0.1:8786"):
            pass
    queries = write_queries(tmp_path / "queries.csv")
    both = [str(queries), "--out", str(tmp_path / "r.jsonl"), "--scheduler", "tcp://x:1"]
    assert main(["batch", str(DOUBLE_PENDULUM_URDF), *both, "--workers", "2"]) == 1
    assert "--workers: sizes the local pool" in capsys.readouterr().err
