"""Repairs of a schedule against its state bounds (lagbang/bounded/repairs.py)."""

from __future__ import annotations

import numpy as np

import lagbang
from lagbang.bounded import StateBounds
from lagbang.bounded.repairs import crossings, saturations, with_arc
from lagbang.bounded.sampling import sample_bounded


def test_a_bang_bang_peak_above_the_bound_becomes_a_held_arc() -> None:
    """Double integrator |u| <= 1 rest to rest over 4 in 4 s: v peaks at 2 at t = 2; with
    |v| <= 1.5 the crossings are at 1.5 and 2.5 s (v = t, then 4 - t)."""
    di = lagbang.LinearSystem([[0, 1], [0, 0]], [[0], [1]], lower=[-1], upper=[1])
    bounds = StateBounds([1], [1.5], [0])
    schedule = lagbang.Schedule([1], [[2.0]], 4.0)
    times = np.linspace(0.0, 4.0, 4001)
    states, _ = sample_bounded(di, bounds, np.zeros(2), schedule, times)
    (found,) = crossings(bounds, schedule, times, states, 1e-9)
    assert (found.control, found.sign) == (0, 1)
    np.testing.assert_allclose([found.start, found.end], [1.5, 2.5], atol=1e-9)
    held = with_arc(schedule, 0, found.start, found.end, 2 * found.sign)
    np.testing.assert_array_equal(held.arc_kinds(0), [1, 2, -1])
    np.testing.assert_allclose(held.switch_times[0], [1.5, 2.5], atol=1e-9)


def test_a_holding_control_beyond_its_bound_becomes_that_bang_arc() -> None:
    """x' = x + u, |u| <= 1, from x = -3: after 1 s at u = +1, x = -2e - 1; coasting
    there needs u = 2e + 1 > 1 on the whole coast, which becomes the upper bang arc."""
    system = lagbang.LinearSystem([[1.0]], [[1.0]], lower=[-1], upper=[1])
    bounds = StateBounds([0], [np.inf], [0])
    coasting = lagbang.Schedule([1], [[1.0]], 2.0, kinds=[[1, 3]])
    times = np.linspace(0.0, 2.0, 201)
    _, controls = sample_bounded(system, bounds, np.array([-3.0]), coasting, times)
    np.testing.assert_allclose(controls[times >= 1.0, 0], 2 * np.e + 1, rtol=1e-9)
    (found,) = saturations(system, coasting, times, controls)
    assert found.sign == 1 and found.start == 1.0 and found.end == 2.0
    repaired = with_arc(coasting, 0, found.start, found.end, found.sign)
    assert repaired.kinds is None and repaired.switch_counts == (0,)  # one +1 arc


def test_a_stretch_whose_ends_cross_leaves_the_schedule_as_it_is() -> None:
    """On UR5-M4 (benchmarks/velocity_motions.py) a saturation's interpolated end fell
    8e-7 s before its start and with_arc built unsorted switch times
    (InvalidScheduleError out of plan); such a stretch is no repair."""
    schedule = lagbang.Schedule([1], [[0.2, 0.6]], 1.0, kinds=[[1, 3, -1]])
    assert with_arc(schedule, 0, 0.62600145, 0.62600067, 1) is schedule
    assert with_arc(schedule, 0, 0.5, 0.5, 1) is schedule


def test_a_coast_whose_switching_function_does_not_vanish_is_reshaped() -> None:
    """A coast on [0.2, 0.8] s whose sigma is positive becomes - C + C - with bang arcs
    of fraction * 0.6 s at its ends and twice that in its middle; a coast whose sigma
    vanishes (to tol) is left alone."""
    from lagbang.bounded.repairs import reshaped_coasts
    from lagbang.schedule import COAST

    schedule = lagbang.Schedule([1], [[0.2, 0.8]], 1.0, kinds=[[1, COAST, -1]])
    times = np.linspace(0.0, 1.0, 101)
    sigma = np.where((times > 0.2) & (times < 0.8), 0.5, -1.0)[:, None]
    reshaped = reshaped_coasts(schedule, times, sigma, tol=1e-3, fraction=0.1)
    assert reshaped is not None
    # the last bang arc of the reshape merges with the - arc after the coast
    np.testing.assert_array_equal(reshaped.arc_kinds(0), [1, -1, COAST, 1, COAST, -1])
    np.testing.assert_allclose(reshaped.switch_times[0], [0.2, 0.26, 0.44, 0.56, 0.74])
    flat = np.where((times > 0.2) & (times < 0.8), 1e-9, -1.0)[:, None]
    assert reshaped_coasts(schedule, times, flat, tol=1e-3, fraction=0.1) is None


def _oscillator_coast(
    x1: float, coast_end: float
) -> tuple[lagbang.Schedule, np.ndarray, np.ndarray, np.ndarray]:
    """x1' = x2, x2' = -x1 + u, |u| <= 1, from (x1, 1): +1 for 0.1 s, then x2 coasts
    (held by u = x1, which grows as x2 t) until ``coast_end``, then -1 until 2 s."""
    system = lagbang.LinearSystem([[0, 1], [-1, 0]], [[0], [1]], lower=[-1], upper=[1])
    bounds = StateBounds([1], [np.inf], [0])
    schedule = lagbang.Schedule([1], [[0.1, coast_end]], 2.0, kinds=[[1, 3, -1]])
    times = np.linspace(0.0, 2.0, 2001)
    states, controls = sample_bounded(system, bounds, np.array([x1, 1.0]), schedule, times)
    found = saturations(system, schedule, times, controls)
    return schedule, np.array([[c.start, c.end, c.sign] for c in found]), states, times


def test_a_coast_saturated_on_most_of_its_length_becomes_the_bang_arc_whole() -> None:
    """u = x1 passes +1 a third into the coast: a repair over the saturated stretch only
    would leave a coast sliver whose end still needs u > 1 (the solve regrows it, UR5-M1
    went round twelve rounds); the stretch is widened to the coast's start."""
    schedule, found, states, times = _oscillator_coast(0.4, 1.5)
    np.testing.assert_array_equal(found, [[0.1, 1.5, 1]])
    repaired = with_arc(schedule, 0, 0.1, 1.5, 1)
    np.testing.assert_array_equal(repaired.arc_kinds(0), [1, -1])
    np.testing.assert_array_equal(repaired.switch_times[0], [1.5])


def test_a_coast_saturated_near_its_end_keeps_its_start() -> None:
    """From x1 = -0.5, u = x1 reaches +1 late in the coast (0.1 to 1.9 s): the stretch
    starts where u = 1 on the coast, x1(a) + x2(a) (t - a) = 1, and ends at the coast's end."""
    schedule, found, states, times = _oscillator_coast(-0.5, 1.9)
    a = int(np.searchsorted(times, 0.1 + 1e-12))
    x1, x2 = states[a]
    crossing = times[a] + (1.0 - x1) / x2
    assert 0.1 + 0.5 < crossing < 1.9 - 0.1
    assert found.shape == (1, 3) and found[0, 2] == 1
    np.testing.assert_allclose(found[0, :2], [crossing, 1.9], atol=1e-9)
