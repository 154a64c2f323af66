"""The wall-time budget scope that every simulation checks (lagbang._budget)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from lagbang._budget import expired, remaining, time_budget
from lagbang.exceptions import InvalidInputError


def test_no_budget_leaves_all_the_time():
    assert remaining() == math.inf and not expired()
    with time_budget(None):
        assert remaining() == math.inf


def test_a_budget_counts_down_and_ends_with_its_block():
    with time_budget(10.0):
        assert 9.0 < remaining() <= 10.0 and not expired()
    assert remaining() == math.inf


def test_nested_budgets_keep_the_earliest_deadline():
    with time_budget(0.5):
        with time_budget(100.0):
            assert remaining() <= 0.5
        with time_budget(0.0):
            time.sleep(0.01)
            assert remaining() == 0.0 and expired()
        assert 0.0 < remaining() <= 0.5


def test_the_clock_is_not_the_one_tests_fake(monkeypatch):
    """The solvers' between-simulation checks read time.perf_counter, which tests replace
    by ticking clocks; the budget inside simulations does not move with them."""
    monkeypatch.setattr(time, "perf_counter", lambda: 1e12)
    with time_budget(10.0):
        assert remaining() > 9.0


@pytest.mark.parametrize("budget", [-1.0, np.nan, np.inf, "5"])
def test_a_budget_that_is_not_a_duration_is_refused(budget):
    with pytest.raises(InvalidInputError, match="max_time: must be a duration >= 0 s"):
        with time_budget(budget):
            pass
