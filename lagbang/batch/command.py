"""``lagbang batch ROBOT QUERIES.csv --out RESULTS.jsonl``: many plans, resumable.

The queries (:mod:`lagbang.batch.queries`) run on a local process pool or,
with ``--scheduler ADDRESS``, on a Dask cluster (:func:`~lagbang.batch.plans_as_completed`);
each result is appended to the results file as it arrives
(:mod:`lagbang.batch.results`). Run again, the same command plans only the
queries the file does not hold yet: an interrupted batch loses nothing that
finished. The command-line options are :mod:`lagbang.cli`'s.
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
from collections.abc import Iterator, Mapping
from typing import Any, TextIO

from .._files import check_path
from ..exceptions import InvalidInputError
from ..robot import Robot
from .many import plans_as_completed
from .progress import Progress
from .queries import read_queries
from .results import ResultsFile, read_done, record
from .worker import RobotSource

#: Seconds [s] a Dask client waits for the scheduler before giving up.
CONNECT_TIMEOUT = 30.0


@dataclasses.dataclass(frozen=True)
class BatchSummary:
    """What a run of a batch did.

    Attributes
    ----------
    total : int
        Queries in the file.
    resumed : int
        Of them, already in the results file before this run.
    statuses : dict of str to int
        Number of queries of each status, over the whole results file.
    failed : int
        Queries that did not give a successful plan, over the whole results file.
    """

    total: int
    resumed: int
    statuses: dict[str, int]
    failed: int

    def describe(self, path: str) -> str:
        """One line: counts, statuses, and where the results are."""
        listing = ", ".join(f"{n} {status}" for status, n in sorted(self.statuses.items()))
        earlier = f"; {self.resumed} from an earlier run" if self.resumed else ""
        return (
            f"{self.total} queries: {self.total - self.failed} succeeded, {self.failed} failed "
            f"({listing or 'none'}){earlier}; results in {path}"
        )


@contextlib.contextmanager
def dask_client(address: str | None) -> Iterator[Any]:
    """A ``dask.distributed.Client`` of the scheduler at ``address`` (None: yields None).

    Raises
    ------
    InvalidInputError
        If dask.distributed is not installed (the message says how to install it).
    OSError
        If the scheduler cannot be reached in :data:`CONNECT_TIMEOUT` seconds.
    """
    if address is None:
        yield None
        return
    try:
        from distributed import Client
    except ImportError as error:
        raise InvalidInputError(
            "--scheduler",
            "a Dask cluster needs dask.distributed: install it by "
            '`pip install "lagbang[cluster]"`',
        ) from error
    client = Client(address, timeout=f"{CONNECT_TIMEOUT}s")
    try:
        yield client
    finally:
        client.close()


def run_batch(
    robot: Robot,
    queries: str,
    out: str,
    options: Mapping[str, Any],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    stream: TextIO,
) -> BatchSummary:
    """Plan every query of ``queries`` not yet in ``out``, appending each result to it.

    Parameters
    ----------
    robot
        The robot, loaded from a URDF or example-robot-data.
    queries
        The CSV query file.
    out
        The JSON Lines results file; created, or resumed.
    options
        Keyword options of :func:`lagbang.plan` for every query (JSON-ready values:
        they are part of each query's key).
    scheduler
        Address of a Dask scheduler; None runs a local pool of ``workers`` processes.
    workers
        Size of the local pool (default every core).
    stream
        Where the progress is shown.

    Raises
    ------
    InvalidInputError
        A malformed query file; a results file of another batch.
    ExecutorError
        If the pool or cluster fails: what finished is in ``out``, run again to resume.
    """
    check_path(out, "--out")
    batch = {"robot": dataclasses.asdict(RobotSource.of(robot)), "options": dict(options)}
    rows = read_queries(queries, robot.joint_names, batch)
    keys = [row.key for row in rows]
    done = read_done(out, keys)
    statuses = collections.Counter(str(item["status"]) for item in done.values())
    failed = sum(not item["success"] for item in done.values())
    progress = Progress(len(rows), len(done), failed, stream)
    with ResultsFile(out) as results:
        for row in rows:  # rows that are no query are recorded at once
            if row.index not in done and row.failure is not None:
                results.append(record(row.index, row.key, row.failure))
                statuses[str(row.failure.status)] += 1
                progress.add(False)
        todo = [row.query for row in rows if row.index not in done and row.query is not None]
        if todo:
            with dask_client(scheduler) as client:
                for index, result in plans_as_completed(
                    robot, todo, executor=client, workers=workers, **options
                ):
                    results.append(record(index, keys[index], result))
                    statuses[str(result.status)] += 1
                    progress.add(result.success)
    progress.close()
    return BatchSummary(len(rows), len(done), dict(statuses), progress.failed)
