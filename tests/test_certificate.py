"""Tests of lagbang.certificate: the minimum-principle check of a bang-bang schedule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lagbang import (
    InvalidInputError,
    LinearSystem,
    Robot,
    Schedule,
    simulate,
    solve_switching_times,
    thesis,
)
from lagbang.certificate import Certificate, certify
from tests.reference_oscillator import flow, optimal_schedule

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
THESIS_TO_ROBOT = [0, 2, 1, 3]  # thesis [q1, q1d, q2, q2d] -> robot [q1, q2, q1d, q2d]

# Ex. 2.1: from (1, 1) to the origin, u = -1 then +1.
T_SWITCH = 1.0 + np.sqrt(1.5)
T_FINAL = 1.0 + 2.0 * np.sqrt(1.5)

# Ex. 5.1 optima from tests/reference_oscillator.py (switching-curve feedback, eqs. 5.2-5.3).
OSCILLATOR_OPTIMA = {
    "a": ([3.0, 0.5], [0.37391427, 3.51550693], 4.99241538),
    "b": ([4.0, 4.0], [0.82252028, 3.96411293, 7.10570558], 9.01633882),
}


def _double_integrator_optimum() -> Certificate:
    return certify(
        thesis.double_integrator(),
        [1.0, 1.0],
        Schedule([-1], [[T_SWITCH]], T_FINAL),
        target=[0, 0],
    )


def test_double_integrator_optimum_is_certified() -> None:
    cert = _double_integrator_optimum()
    assert cert.ok, cert.message
    assert cert.failed_checks == ()
    assert cert.hamiltonian_deviation < 1e-12
    assert cert.multiplier_residual < 1e-12
    (check,) = cert.control_checks
    assert check.switch_sign_changes.tolist() == [True]
    np.testing.assert_allclose(check.switch_residuals, 0.0, atol=1e-12)
    np.testing.assert_allclose(check.zero_crossings, [T_SWITCH], atol=1e-12)
    assert check.missing_switches.size == 0 and check.singular_intervals == ()
    before, after = cert.times < T_SWITCH - 1e-9, cert.times > T_SWITCH + 1e-9
    sigma = cert.switching_functions[:, 0]
    assert np.all(sigma[before] > 0) and np.all(sigma[after] < 0)  # lower, then upper bound


def test_double_integrator_costate_is_analytic() -> None:
    # lambda1' = 0, lambda2' = -lambda1; sigma = lambda2 is 0 at t_s; H(t_f) = 1 + lambda2(t_f).
    cert = _double_integrator_optimum()
    c1 = 1.0 / (T_FINAL - T_SWITCH)
    expected = np.column_stack([np.full(cert.times.size, c1), c1 * (T_SWITCH - cert.times)])
    np.testing.assert_allclose(cert.costates, expected, atol=1e-12)
    np.testing.assert_allclose(cert.multipliers, [c1, -1.0], atol=1e-12)


def test_chattering_schedule_is_flagged_where_sigma_has_the_wrong_sign() -> None:
    ex = thesis.example("3.1-2")
    system = ex.system()
    solved = solve_switching_times(system, ex.x0, ex.target, ex.guess)
    assert solved.success, solved.message
    cert = certify(system, ex.x0, solved.schedule, target=ex.target)
    assert not cert.ok
    assert {"multipliers", "sign"} <= set(cert.failed_checks)
    assert cert.multiplier_residual > 1e-2
    assert cert.message.startswith("NOT certified")
    (check,) = cert.control_checks
    assert check.violation_intervals and cert.worst_violation > 1e-2
    # Independent costate for the returned nu: lambda1 = nu1, lambda2 = nu2 + nu1 (t_f - t).
    nu1, nu2 = cert.multipliers
    tf = cert.schedule.final_time
    for start, end in check.violation_intervals:
        assert f"[{start:.6g}, {end:.6g}] s" in cert.message
        inside = np.linspace(start, end, 7)[1:-1]
        sigma = nu2 + nu1 * (tf - inside)
        on_upper = cert.schedule.signs(inside) > 0
        assert np.all(np.where(on_upper, sigma, -sigma) > 0), (start, end)


def test_a_long_verdict_names_a_few_items_of_each_list_and_counts_the_rest() -> None:
    """Ten switches of Ex. 2.1 where one is optimal: five wrong-bound intervals and ten
    switches where sigma keeps its sign. The message names the first MESSAGE_ITEMS of
    each list and counts the rest (a chattering Panda schedule's message ran to 5000
    characters); the control check still holds every one."""
    from lagbang.certificate._message import MESSAGE_ITEMS

    assert MESSAGE_ITEMS == 4
    schedule = Schedule([1], [list(np.linspace(0.3, 3.0, 10))], 3.4)
    cert = certify(thesis.double_integrator(), [1.0, 1.0], schedule)
    (check,) = cert.control_checks
    assert len(check.violation_intervals) == 5 and check.switch_times.size == 10
    assert {"sign", "switches"} <= set(cert.failed_checks)
    shown = [f"[{a:.6g}, {b:.6g}] s" for a, b in check.violation_intervals]
    assert all(span in cert.message for span in shown[:4]) and shown[4] not in cert.message
    assert "and 1 more (the control check's violation_intervals)" in cert.message
    assert cert.message.count(": remove it") == 4
    assert "and 6 more (the control check's switch_times and switch_residuals)" in cert.message
    assert len(cert.message) < 1000


def test_void_switches_are_removed_before_checking() -> None:
    schedule = Schedule([1], [[0.0, 1.0, 1.0, T_SWITCH, T_FINAL]], T_FINAL)
    cert = certify(thesis.double_integrator(), [1.0, 1.0], schedule, target=[0, 0])
    assert cert.ok, cert.message
    assert cert.schedule == Schedule([-1], [[T_SWITCH]], T_FINAL)
    assert "4 void switches removed" in cert.message


@pytest.mark.parametrize("case", sorted(OSCILLATOR_OPTIMA))
def test_oscillator_analytic_optimum_is_certified(case: str) -> None:
    x0, switches, tf = OSCILLATOR_OPTIMA[case]
    optimum = optimal_schedule(x0)
    assert optimum.initial.tolist() == [-1]
    np.testing.assert_allclose(optimum.switch_times[0], switches, atol=1e-8)
    np.testing.assert_allclose(optimum.final_time, tf, atol=1e-8)
    np.testing.assert_allclose(np.diff(optimum.switch_times[0]), np.pi, atol=1e-12)
    system = thesis.harmonic_oscillator()
    np.testing.assert_allclose(simulate(system, x0, optimum).terminal_state, 0.0, atol=1e-12)
    cert = certify(system, x0, optimum, target=[0, 0])
    assert cert.ok, cert.message
    assert cert.hamiltonian_deviation < 1e-10


def test_oscillator_case_a_first_switch_is_the_circle_intersection() -> None:
    # Circle about (-1, 0) through (3, 0.5) meets the unit semicircle about (3, 0) at x1 = 2.90625.
    optimum = optimal_schedule([3.0, 0.5])
    x = flow([3.0, 0.5], -1.0, optimum.switch_times[0][0])
    np.testing.assert_allclose(x, [2.90625, -np.sqrt(16.25 - 3.90625**2)], atol=1e-12)


@pytest.mark.parametrize("key", ["5.1a-3", "5.1b-1", "5.1b-2", "5.1b-3"])
def test_oscillator_solver_schedules_are_certified_only_at_the_optimum(key: str) -> None:
    ex = thesis.example(key)
    system = ex.system()
    solved = solve_switching_times(system, ex.x0, ex.target, ex.guess)
    assert solved.success, solved.message
    cert = certify(system, ex.x0, solved.schedule, target=ex.target)
    optimum = optimal_schedule(ex.x0)
    suboptimal = solved.schedule.final_time - optimum.final_time > 1e-6
    assert cert.ok is not suboptimal, cert.message
    if suboptimal:  # the zeros of sigma point at the optimal switch times
        (check,) = cert.control_checks
        for t in optimum.switch_times[0]:
            assert np.min(np.abs(check.zero_crossings - t)) < 0.05


def test_robot_double_pendulum_certificate_is_consistent() -> None:
    ex = thesis.example("5.4a-2")
    robot = Robot.from_urdf(ROBOTS_DIR / "double_pendulum.urdf")
    x0, target = ex.x0[THESIS_TO_ROBOT], ex.target[THESIS_TO_ROBOT]
    solved = solve_switching_times(robot, x0, target, ex.guess)
    assert solved.success, solved.message
    cert = certify(robot, x0, solved.schedule, target=target)
    assert cert.switching_functions.shape == (cert.times.size, 2)
    assert cert.costates.shape == (cert.times.size, 4)
    assert cert.ok == (cert.failed_checks == ())
    if cert.multiplier_residual < 1e-6:
        assert cert.hamiltonian_deviation < 1e-5
    # The same schedule on the hand-written eq. (5.6) model gives the same multipliers.
    hand = certify(ex.system(), ex.x0, solved.schedule, target=ex.target, samples=20)
    np.testing.assert_allclose(hand.multipliers[THESIS_TO_ROBOT], cert.multipliers, rtol=1e-6)
    assert hand.ok == cert.ok


def test_costate_matches_finite_differences_of_the_terminal_state() -> None:
    # lambda(t) = d(nu^T x(t_f))/dx(t): perturb x at a sample time and re-simulate the rest.
    ex = thesis.example("5.2")
    system = ex.system()
    cert = certify(system, ex.x0, ex.guess, samples=50)
    schedule = cert.schedule
    k = int(np.argmin(np.abs(cert.times - 0.4 * schedule.final_time)))
    t = cert.times[k]
    rest = Schedule(
        schedule.signs(t), [s[s > t] - t for s in schedule.switch_times], schedule.final_time - t
    )
    h = 1e-5
    gradient = np.empty(system.n_states)
    for i in range(system.n_states):
        step = np.zeros(system.n_states)
        step[i] = h
        plus = simulate(system, cert.states[k] + step, rest).terminal_state
        minus = simulate(system, cert.states[k] - step, rest).terminal_state
        gradient[i] = cert.multipliers @ (plus - minus) / (2 * h)
    scale = np.max(np.abs(cert.costates[k]))
    np.testing.assert_allclose(cert.costates[k], gradient, atol=1e-6 * scale)


def test_invalid_tolerance_is_rejected() -> None:
    with pytest.raises(InvalidInputError, match="sign_tol"):
        certify(thesis.double_integrator(), [1, 1], Schedule([-1], [[1.0]], 2.0), sign_tol=0.0)


# -- issue 23: refused options ------------------------------------------------------------
@pytest.mark.parametrize(
    ("schedule", "options", "match"),
    [
        (Schedule([-1], [[1.0]], 2.0), {"rtol": np.nan}, "rtol: must be a finite number > 0"),
        (Schedule([-1], [[1.0]], 2.0), {"samples": 0}, "samples: must be an integer >= 1"),
        (Schedule([-1], [[1.0]], 2.0), {"samples": 2.5}, "samples: must be an integer >= 1"),
        (Schedule([-1], [[1.0]], 2.0), {"singular_duration": -1.0}, "singular_duration"),
        (Schedule([-1], [[]], 0.0), {}, "schedule: has final_time 0 s"),
        ("1 switch", {}, "schedule: must be a lagbang.Schedule, got str"),
    ],
)
def test_certify_refuses_bad_arguments(schedule, options, match):
    system = thesis.example("2.1b").system()
    with pytest.raises(InvalidInputError, match=match):
        certify(system, [1.0, 1.0], schedule, **options)


# -- rejection paths on real cases (issue 22) ------------------------------------------
def _unit_double_integrator() -> LinearSystem:
    return LinearSystem([[0, 1], [0, 0]], [[0], [1]], lower=[-1], upper=[1])


def test_a_schedule_that_misses_the_target_fails_only_the_target_check() -> None:
    """x'' = u, |u| <= 1 from (1, 0): the optimum -+ (switch at 1 s, t_f = 2 s, the
    analytic one) checked against the target (0.1, 0) is an extremal that misses it."""
    schedule = Schedule([-1], [[1.0]], 2.0)
    assert certify(_unit_double_integrator(), [1, 0], schedule, target=[0, 0]).ok
    cert = certify(_unit_double_integrator(), [1, 0], schedule, target=[0.1, 0])
    assert cert.failed_checks == ("target",)
    assert "misses the target by 0.1" in cert.message


def test_a_feasible_schedule_with_a_spare_switch_fails_the_extremal_checks() -> None:
    """The same move as -+- (two switches solved to reach the target, t_f ~ 2.89 s
    against the optimum's 2 s): no costate makes sigma vanish at both switches, H is
    not zero, and sigma crosses zero inside an arc."""
    system = _unit_double_integrator()
    reached = solve_switching_times(system, [1, 0], [0, 0], Schedule([-1], [[0.8, 2.6]], 2.9))
    assert reached.success and reached.schedule.final_time > 2.0 + 0.5
    cert = certify(system, [1, 0], reached.schedule, target=[0, 0])
    assert not cert.ok and cert.multiplier_rank == 2
    assert {"multipliers", "switches", "missing_switches", "hamiltonian"} <= set(
        cert.failed_checks
    )
    assert "target" not in cert.failed_checks
    assert cert.hamiltonian_deviation > 1e-3


def test_a_rank_deficient_jacobian_makes_a_failed_sign_check_inconclusive() -> None:
    """x'' = u, |u| <= 1 from (0, 3) to (2.5, 2): the speed must fall by 1 m/s, which takes
    1 s at u = -1, and u = -1 for 1 s ends at x = 3 - 1/2 = 2.5, so the one-arc schedule
    is the optimum. Its terminal Jacobian is the single column x'(t_f) = (2, -1): rank
    1 < n = 2. The minimum-norm costate nu = (-0.4, 0.2) gives sigma(t) = 0.4 t - 0.2,
    negative on [0, 0.5) s (the wrong sign for u = -1) and zero at 0.5 s, so the sign and
    missing-switch checks fail; nu = (0, 1) also solves J^T nu = -1 and gives sigma = 1 > 0
    throughout, so the verdict must say it is inconclusive."""
    system = _unit_double_integrator()
    cert = certify(system, [0.0, 3.0], Schedule([-1], [[]], 1.0), target=[2.5, 2.0])
    assert not cert.ok and cert.multiplier_rank == 1
    assert cert.failed_checks == ("sign", "missing_switches")  # not multipliers, not target
    assert cert.multiplier_residual < 1e-12
    np.testing.assert_allclose(cert.control_checks[0].zero_crossings, [0.5], atol=1e-6)
    assert "the terminal costate is not unique (rank 1 < n = 2)" in cert.message
    assert "inconclusive" in cert.message
    jacobian = np.array([[2.0], [-1.0]])  # x'(t_f) = (v(t_f), u)
    other = np.array([0.0, 1.0])
    np.testing.assert_allclose(jacobian.T @ other, [-1.0])  # another valid multiplier
