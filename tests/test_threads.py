"""The engine's entry points run BLAS single-threaded (lagbang/_threads.py)."""

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from lagbang import ControlAffineSystem, Schedule, solve_switching_times


def blas_threads() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]


def test_blas_is_single_threaded_inside_and_restored_after():
    seen: list[list[int]] = []

    def drift(x):
        if not seen:
            seen.append(blas_threads())
        return np.array([x[1], 0.0])

    system = ControlAffineSystem(
        drift,
        lambda x: np.array([[0.0], [1.0]]),
        [-1.0],
        [1.0],
        drift_jacobian=lambda x: np.array([[0.0, 1.0], [0.0, 0.0]]),
        input_jacobian=lambda x: np.zeros((2, 1, 2)),
        state_dimension=2,
    )
    before = blas_threads()
    assert before, "numpy's BLAS should be visible to threadpoolctl"
    solve_switching_times(system, [1.0, 1.0], [0.0, 0.0], Schedule([-1], [[2.0]], 3.5))
    assert seen[0] and all(n == 1 for n in seen[0])
    assert blas_threads() == before


def test_no_limit_is_set_when_every_pool_already_runs_one_thread(monkeypatch):
    """With every BLAS pool at one thread (OPENBLAS_NUM_THREADS=1, or an outer
    threadpool_limits) the entry points run without setting a limit of their own."""
    from threadpoolctl import threadpool_limits

    from lagbang import _threads

    @_threads.single_threaded_blas
    def entry() -> list[int]:
        return blas_threads()

    entry()  # the controller sees this process's BLAS libraries
    calls: list[int] = []
    limit = _threads._controller().limit

    def counted(*args, **kwargs):
        calls.append(1)
        return limit(*args, **kwargs)

    monkeypatch.setattr(_threads._controller(), "limit", counted)
    with threadpool_limits(limits=1, user_api="blas"):
        assert all(n == 1 for n in entry())
    assert calls == []
    if any(n > 1 for n in blas_threads()):  # a machine with more than one core
        assert all(n == 1 for n in entry())
        assert calls == [1]


def test_the_limit_holds_until_the_last_thread_leaves():
    """OpenBLAS has one thread count per process: a thread that finishes first must
    not restore it under another still running (which made plans in a thread pool
    differ from plans made one after the other)."""
    import threading

    from lagbang import _threads

    if all(n == 1 for n in blas_threads()):
        pytest.skip("every BLAS pool runs one thread already")
    before = blas_threads()
    first_inside, second_inside, first_left = (threading.Event() for _ in range(3))
    seen: list[list[int]] = []

    @_threads.single_threaded_blas
    def first() -> None:
        first_inside.set()
        second_inside.wait(10)

    @_threads.single_threaded_blas
    def second() -> None:
        second_inside.set()
        first_left.wait(10)
        seen.append(blas_threads())

    worker = threading.Thread(target=second)
    waiter = threading.Thread(target=lambda: (first_inside.wait(10), worker.start()))
    waiter.start()
    first()
    first_left.set()
    waiter.join(10)
    worker.join(10)
    assert seen and all(n == 1 for n in seen[0])
    assert blas_threads() == before
