"""A singular optimum is recognised and named (lagbang/singular_arcs.py, issue 19)."""

from __future__ import annotations

import time

import numpy as np

import lagbang
from lagbang.certificate.singular_arcs import singular_stretches


def speed_loss() -> lagbang.ControlAffineSystem:
    """x1' = 1 - x2^2, x2' = u, |u| <= 1: x1 grows fastest with x2 held at 0 (u = 0)."""
    return lagbang.ControlAffineSystem(
        lambda x: np.array([1.0 - x[1] ** 2, 0.0]),
        lambda x: np.array([[0.0], [1.0]]),
        [-1.0],
        [1.0],
        drift_jacobian=lambda x: np.array([[0.0, -2.0 * x[1]], [0.0, 0.0]]),
        input_jacobian=lambda x: np.zeros((2, 1, 2)),
    )


def test_a_singular_optimum_comes_back_named_within_its_budget() -> None:
    """From (0, 0.5) to (1, 0) the optimum is u = -1 for 0.5 s (x1 gains 0.5 - 1/24),
    then the singular arc u = 0 for the rest: t_f = 1 + 1/24 s. No bang-bang schedule
    is an extremal; the result is the best bang-bang approximation, not certified,
    and its message names the singular stretch."""
    started = time.perf_counter()
    result = lagbang.minimum_time(speed_loss(), [0.0, 0.5], [1.0, 0.0], max_time=10.0)
    assert time.perf_counter() - started < 10.0 * 1.1
    assert result.status == "not_certified"
    assert abs(result.terminal_error).max() <= 1e-6
    optimum = 1.0 + 1.0 / 24.0
    assert optimum <= result.final_time <= optimum * 1.01
    assert "u1's switching function stays within" in result.message
    assert "singular arc" in result.message
    assert result.certificate is not None
    (stretch,) = singular_stretches(result.certificate)
    assert stretch.control == 0 and stretch.start < 0.6 and stretch.end > 1.0
