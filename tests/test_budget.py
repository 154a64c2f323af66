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


def test_a_checked_right_hand_side_raises_past_the_deadline():
    from lagbang._budget import checked
    from lagbang.exceptions import OutOfTime

    def rhs(t, y):
        return -y

    assert checked(rhs) is rhs  # no budget: the function itself
    with time_budget(10.0):
        assert checked(rhs)(0.0, 1.0) == -1.0
    with time_budget(0.0):
        late = checked(rhs)
        time.sleep(0.01)
        with pytest.raises(OutOfTime, match="ran past its wall-time budget"):
            late(0.0, 1.0)
