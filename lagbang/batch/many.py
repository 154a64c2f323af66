"""Many plans at once: :func:`plan_many` over a process pool, any executor or a Dask cluster.

Each query is one task, :func:`lagbang.batch.worker.plan_query`, sent with the
robot's :class:`~lagbang.batch.worker.RobotSource` (workers load the robot once
per thread and keep it) and :func:`lagbang.plan`'s keyword options. Results come
back as they finish (:func:`plans_as_completed`) or in query order
(:func:`plan_many`).

A worker process that dies is survived: the default pool is started again and
the queries that had not finished are sent again (at most
:data:`MAX_POOL_RESTARTS` times in a batch); a Dask cluster reschedules the
tasks of a lost worker itself, and a query that kills every worker it runs on
(Dask's ``distributed.scheduler.allowed-failures``) becomes a
:class:`~lagbang.batch.worker.PlanFailure` of status ``"worker_lost"``.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import logging
import multiprocessing
import os
import pickle
import signal
import sys
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from numpy.typing import ArrayLike

from ..exceptions import ExecutorError, InvalidInputError
from ..plans import Plan
from ..robot import Robot
from .worker import FailureStatus, PlanFailure, Query, RobotSource, plan_from_fields, plan_query

logger = logging.getLogger(__name__)

#: Times the default process pool is started again in one batch after a worker died.
MAX_POOL_RESTARTS = 3

Result = Plan | PlanFailure


def default_workers() -> int:
    """The number of cores this process may run on (the default pool's size)."""
    return (
        len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    )


def _ignore_interrupts() -> None:
    """Worker start-up: Ctrl-C reaches the whole process group; the parent handles it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A pool of ``workers`` fresh (spawned) processes that leave Ctrl-C to the parent."""
    context = multiprocessing.get_context("spawn")  # forking a threaded parent is unsafe
    return cf.ProcessPoolExecutor(workers, mp_context=context, initializer=_ignore_interrupts)


def _stop_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Stop ``pool``'s processes, whatever they are running, and wait for the pool to close.

    The processes are stopped before the pool is shut down, and its futures are not
    cancelled: the pool marks them broken itself (Python 3.11 raises in the pool's
    thread when a cancelled future's process dies).
    """
    # No public way to stop a pool's processes before Python 3.14 (terminate_workers).
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()
    pool.shutdown(wait=True)


def as_executor(executor: Any) -> cf.Executor:
    """``executor`` as a :class:`concurrent.futures.Executor` (a Dask ``Client``: its executor).

    Raises
    ------
    InvalidInputError
        If ``executor`` is neither.
    """
    if isinstance(executor, cf.Executor):
        return executor
    distributed = sys.modules.get("distributed")  # a Client exists only if it was imported
    if distributed is not None and isinstance(executor, distributed.Client):
        return executor.get_executor(pure=False)
    raise InvalidInputError(
        "executor",
        f"must be a concurrent.futures.Executor or a dask.distributed.Client, got "
        f"{type(executor).__name__}",
    )


def _check_picklable(options: Mapping[str, Any]) -> None:
    try:
        pickle.dumps(dict(options))
    except Exception as error:  # PicklingError, AttributeError, TypeError: all unpicklable
        raise InvalidInputError(
            "options",
            f"every option is sent to worker processes, and {sorted(options)} cannot be "
            f"pickled ({error}); pass plain values (a progress callback cannot be used)",
        ) from error


def plans_as_completed(
    robot: Robot,
    queries: Iterable[Query],
    *,
    executor: Any = None,
    workers: int | None = None,
    **options: Any,
) -> Iterator[tuple[int, Result]]:
    """Plan every query, yielding ``(index, plan or failure)`` as each one finishes.

    Parameters are those of :func:`plan_many`, with the queries as
    :class:`~lagbang.batch.worker.Query` records (distinct indices). Closing the
    iterator (or an exception, Ctrl-C) cancels the queries not started; the default
    pool's processes are stopped.

    Raises
    ------
    InvalidInputError
        At the call, as :func:`plan_many`; or if two queries have the same index.
    ExecutorError
        While iterating, if the executor fails (a Dask scheduler lost, a broken pool
        of the caller's, the default pool's workers dying more than
        :data:`MAX_POOL_RESTARTS` times).
    """
    source = RobotSource.of(robot)
    _check_picklable(options)
    remaining: dict[int, Query] = {}
    for query in queries:
        if query.index in remaining:
            raise InvalidInputError("queries", f"two queries have the index {query.index}")
        remaining[query.index] = query
    if executor is None:
        size = default_workers() if workers is None else workers
        if not (isinstance(size, int) and size >= 1):
            raise InvalidInputError("workers", f"must be a number of processes >= 1, got {size!r}")
        return _Batch(robot, source, remaining, options).on_own_pool(size)
    if workers is not None:
        raise InvalidInputError(
            "workers", "sizes the default process pool; give it or an executor, not both"
        )
    return _Batch(robot, source, remaining, options).on_executor(as_executor(executor))


@dataclasses.dataclass
class _Batch:
    """The queries of a batch not yet returned, and what every worker needs for them."""

    robot: Robot
    source: RobotSource
    remaining: dict[int, Query]
    options: Mapping[str, Any]

    def on_executor(self, executor: cf.Executor) -> Iterator[tuple[int, Result]]:
        """:meth:`run` on the caller's executor, a broken pool being an :class:`ExecutorError`."""
        try:
            yield from self.run(executor, cancel=True)
        except BrokenProcessPool as error:
            raise ExecutorError(
                f"the process pool broke ({error}); {len(self.remaining)} queries were not planned"
            ) from error

    def on_own_pool(self, size: int) -> Iterator[tuple[int, Result]]:
        """:meth:`run` on a pool of ``size`` processes, started again when a worker dies."""
        for attempt in range(MAX_POOL_RESTARTS + 1):
            if not self.remaining:
                return
            pool = _process_pool(min(size, len(self.remaining)))
            try:
                yield from self.run(pool, cancel=False)
                return
            except BrokenProcessPool as error:
                left = len(self.remaining)
                logger.warning("a worker process died (%s); %d queries left", error, left)
                if attempt == MAX_POOL_RESTARTS:
                    raise ExecutorError(
                        f"worker processes died {attempt + 1} times ({error}); {left} queries "
                        "were not planned: a query may crash the planner, or the machine ran "
                        "out of memory (use fewer workers)"
                    ) from error
            finally:
                _stop_pool(pool)

    def run(self, executor: cf.Executor, cancel: bool) -> Iterator[tuple[int, Result]]:
        """Plan the remaining queries on ``executor``, removing each one as it is yielded;
        on the way out, ``cancel`` the queries not returned.

        Raises :class:`BrokenProcessPool` as it comes (the caller restarts its pool) and
        :class:`ExecutorError` for any other failure of the executor.
        """
        futures = {
            executor.submit(plan_query, self.source, query, self.options): index
            for index, query in self.remaining.items()
        }
        try:
            for future in cf.as_completed(futures):
                index = futures[future]
                try:
                    outcome = future.result()
                except BrokenProcessPool:
                    raise
                except Exception as error:  # raised by the executor, never by plan_query
                    if type(error).__name__ != "KilledWorker":  # Dask: it killed every worker
                        raise ExecutorError(
                            f"the executor failed on query {index} ({type(error).__name__}: "
                            f"{error}); the queries not yet returned were not planned"
                        ) from error
                    outcome = PlanFailure(
                        index, FailureStatus.WORKER_LOST, f"every worker that ran it died: {error}"
                    )
                del self.remaining[index]
                yield (
                    index,
                    (
                        outcome
                        if isinstance(outcome, PlanFailure)
                        else plan_from_fields(self.robot, outcome)
                    ),
                )
        finally:
            for future in futures if cancel else ():
                future.cancel()


def plan_many(
    robot: Robot,
    starts: Sequence[ArrayLike],
    goals: Sequence[ArrayLike],
    start_velocities: Sequence[ArrayLike | None] | None = None,
    goal_velocities: Sequence[ArrayLike | None] | None = None,
    *,
    executor: Any = None,
    workers: int | None = None,
    **options: Any,
) -> list[Result]:
    """Plan the motion from ``starts[i]`` to ``goals[i]`` for every ``i``, in parallel.

    Parameters
    ----------
    robot
        Loaded from a URDF file or example-robot-data: each worker loads it again
        from there, once.
    starts, goals : sequence of array_like, each of shape (nv,)
        Joint positions [rad or m] of each query, as :func:`lagbang.plan` takes them.
    start_velocities, goal_velocities : sequence of array_like or None, optional
        Joint velocities [rad/s or m/s] of each query (None: at rest).
    executor
        Where the queries run: None (default) a pool of ``workers`` processes; any
        :class:`concurrent.futures.Executor`; or a ``dask.distributed.Client``
        (``pip install "lagbang[cluster]"``), which runs them on its cluster.
    workers
        Size of the default pool; default every core this process may use.
    **options
        Keyword options of :func:`lagbang.plan` for every query (``max_time`` [s],
        ``velocity_limits``, solver tolerances, ...); picklable values only.

    Returns
    -------
    list of Plan or PlanFailure
        One per query, in query order: a :class:`~lagbang.Plan` (check its
        ``success``; a violated limit is its status, not a warning), or a
        :class:`~lagbang.batch.worker.PlanFailure` for a query that raised (wrong
        length, NaN, outside the joint limits, ...). One bad query never stops
        the batch.

    Raises
    ------
    InvalidInputError
        Different numbers of starts and goals, a robot without a URDF file, an
        unpicklable option.
    ExecutorError
        If the executor itself fails (see :func:`plans_as_completed`).
    """
    count = len(starts)
    given = {"goals": goals, "start_velocities": start_velocities}
    given["goal_velocities"] = goal_velocities
    for name, values in given.items():
        if values is not None and len(values) != count:
            raise InvalidInputError(name, f"expected one per start ({count}), got {len(values)}")
    queries = [
        Query(
            index=i,
            start=starts[i],
            goal=goals[i],
            start_velocity=None if start_velocities is None else start_velocities[i],
            goal_velocity=None if goal_velocities is None else goal_velocities[i],
        )
        for i in range(count)
    ]
    results: list[Result | None] = [None] * count
    for index, result in plans_as_completed(
        robot, queries, executor=executor, workers=workers, **options
    ):
        results[index] = result
    return [result for result in results if result is not None]
