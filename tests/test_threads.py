"""The engine's entry points run BLAS single-threaded (lagbang/_threads.py)."""

import numpy as np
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
