"""Schedule: thesis vectors, constraint matrix, sampling, JSON and validation."""

import re

import numpy as np
import pytest

from lagbang import InvalidScheduleError, Schedule
from lagbang.thesis import example


def test_vectors_round_trip_through_thesis_T_and_S():
    guess = example("5.2").guess
    np.testing.assert_array_equal(guess.to_vector(), [0, 0.5, 1, 0, 0.5, 1, 1])
    np.testing.assert_array_equal(guess.control_vector(), [1, 1, 1, 2, 2, 2, 0])
    again = Schedule.from_vector(guess.initial, guess.to_vector(), guess.control_vector())
    assert again == guess


def test_constraint_matrix_is_eq_3_3():
    schedule = Schedule([1], [[0.3, 0.6]], 2.0)
    c = 1.0 / np.sqrt(2.0)
    expected = np.array([[-1, 0, 0], [c, -c, 0], [0, c, -c]])
    np.testing.assert_allclose(schedule.constraint_matrix(), expected, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(schedule.constraint_matrix(), axis=1), 1.0)


def test_constraints_do_not_couple_controls():
    """Fig. 5.6: switches of different controls may cross; only t_f is shared."""
    B = example("5.2").guess.constraint_matrix()
    assert B.shape == (8, 7)
    for row in B:
        used = np.flatnonzero(row[:-1])
        assert np.all(used < 3) or np.all(used >= 3)
    assert np.all(B @ example("5.2").guess.to_vector() <= 1e-15)


def test_switch_free_control_constrains_final_time_once():
    B = Schedule([1, -1, 1], [[], [], [0.5]], 1.0).constraint_matrix()
    assert sum(np.array_equal(row, [0.0, -1.0]) for row in B) == 1


def test_signs_are_right_continuous_and_flip_at_each_switch():
    schedule = Schedule([1, -1], [[0.5, 0.5, 1.0], [0.0]], 2.0)
    np.testing.assert_array_equal(
        schedule.signs([0.0, 0.25, 0.5, 0.75, 1.0, 2.0]),
        [[1, 1], [1, 1], [1, 1], [1, 1], [-1, 1], [-1, 1]],
    )
    np.testing.assert_array_equal(
        schedule.controls([0.1, 1.5], [-2, -3], [5, 7]), [[5, 7], [-2, 7]]
    )


def test_json_round_trip_is_exact():
    schedule = Schedule([1, -1], [[0.1 + 0.2, 1 / 3], [np.pi / 7]], 2.0**0.5)
    assert Schedule.from_json(schedule.to_json()) == schedule


@pytest.mark.parametrize(
    ("initial", "switches", "tf", "fix"),
    [
        ([1], [[0.6, 0.3]], 1.0, "sorted ascending"),
        ([1], [[-0.1]], 1.0, "lie in [0, final_time"),
        ([1], [[1.5]], 1.0, "lie in [0, final_time"),
        ([1], [[0.5]], 0.0, "lie in [0, final_time=0.0]"),
        ([1], [[0.5]], -1.0, "final_time: must be a finite time >= 0"),
        ([1], [[np.nan]], 1.0, "NaN"),
        ([0], [[0.5]], 1.0, "+1 (upper bound) or -1"),
        ([1, 1], [[0.5]], 1.0, "one sequence of switch times per control"),
    ],
)
def test_bad_schedules_raise_with_the_fix(initial, switches, tf, fix):
    with pytest.raises(InvalidScheduleError, match=re.escape(fix)):
        Schedule(initial, switches, tf)


def test_boundary_and_coincident_switches_are_admissible():
    schedule = Schedule([1], [[0.0, 0.4, 0.4, 1.0]], 1.0)
    assert schedule.switch_counts == (4,)


def test_void_switches_are_those_that_change_nothing():
    """A switch at 0 flips the initial sign, one at t_f and a coincident pair vanish;
    the mask over to_vector marks exactly the removed entries."""
    schedule = Schedule([1, -1], [[0.0, 0.3, 0.5, 0.5 + 1e-9], [0.2, 1.0 - 1e-9]], 1.0)
    void = schedule.void_switches(1e-6)
    np.testing.assert_array_equal(void, [True, False, True, True, False, True, False])
    simplified, removed = schedule.without_void_switches(1e-6)
    assert removed == 4
    np.testing.assert_array_equal(simplified.initial, [-1, -1])
    np.testing.assert_array_equal(simplified.to_vector(), schedule.to_vector()[~void])
    assert schedule.without_void_switches(1e-12)[1] == 1  # only the switch at 0
    plain = Schedule([1], [[0.3, 0.6]], 1.0)
    assert plain.without_void_switches(1e-6) == (plain, 0)
    assert not plain.void_switches(1e-6).any()


# -- issue 23: typed errors for wrong-typed arguments; t_f = 0 ------------------------------
@pytest.mark.parametrize(
    ("initial", "switches", "tf", "name"),
    [
        ("a", [[]], 1.0, "initial"),
        ([1 + 0j], [[0.5]], 1.0, "initial"),
        ([], [], 1.0, "initial"),
        ([True], [[0.5]], 1.0, "initial"),
        ([1], "ab", 1.0, "switch_times"),
        ([1], 0.5, 1.0, "switch_times"),
        ([1], [["0.5"]], 1.0, "switch_times"),
        ([1], [[0.5j]], 1.0, "switch_times"),
        ([1], [[0.1, [0.2, 0.3]]], 1.0, "switch_times"),
        ([1], [[0.5]], "1.0", "final_time"),
        ([1], [[0.5]], 1j, "final_time"),
        ([1], [[0.5]], None, "final_time"),
    ],
)
def test_wrong_typed_arguments_raise_a_schedule_error(initial, switches, tf, name):
    with pytest.raises(InvalidScheduleError, match=f"^{name}: "):
        Schedule(initial, switches, tf)


def test_a_zero_length_schedule_is_no_motion():
    stay = Schedule([1, -1], [[], [0.0]], 0.0)
    assert stay.final_time == 0.0
    np.testing.assert_array_equal(stay.signs(0.0), [1, 1])
    assert Schedule.from_json(stay.to_json()) == stay


@pytest.mark.parametrize("text", ["not json", "[1, 2]", '{"initial": [1]}'])
def test_bad_schedule_json_raises_a_schedule_error(text):
    with pytest.raises(InvalidScheduleError, match="^schedule: "):
        Schedule.from_json(text)


def test_schedule_methods_refuse_wrong_typed_arguments():
    schedule = Schedule([1], [[0.5]], 1.0)
    with pytest.raises(InvalidScheduleError, match="^T: expected real numbers"):
        Schedule.from_vector([1], "abc", [1, 0])
    with pytest.raises(InvalidScheduleError, match="^T: expected 2 times"):
        schedule.with_vector([0.5])
    with pytest.raises(InvalidScheduleError, match="^t: expected real numbers"):
        schedule.signs("0.5")
    with pytest.raises(InvalidScheduleError, match="^tol: must be a real number"):
        schedule.without_void_switches("1e-9")
