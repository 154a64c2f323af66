"""Newton's method on the optimality conditions of one structure (lagbang.optimize._kkt)."""

import importlib

import numpy as np
import pytest

from lagbang import certify, minimum_time, solve_switching_times, thesis
from lagbang.optimize._kkt import solve_kkt
from lagbang.optimize._problem import SwitchingTimeProblem
from lagbang.search.problem import Search
from tests.reference_oscillator import optimal_schedule
from tests.resimulate import resimulate

repairs_module = importlib.import_module("lagbang.search.repairs")
rounds_module = importlib.import_module("lagbang.search.rounds")
shortest_module = importlib.import_module("lagbang.search.shortest")

X0_B = np.array([4.0, 4.0])  # Ex. 5.1b: three switches, a 2-dimensional zero-error set
ORIGIN = np.zeros(2)


def _off_optimum(shift: float) -> tuple[object, np.ndarray]:
    """Ex. 5.1b's optimal structure with its first switch moved by ``shift`` [s] and the
    target reached again: feasible, not optimal."""
    system = thesis.harmonic_oscillator()
    optimum = optimal_schedule(X0_B)
    moved = optimum.to_vector()
    moved[0] += shift
    reached = solve_switching_times(
        system, X0_B, ORIGIN, optimum.with_vector(moved), rtol=1e-12, atol=1e-14, tol=1e-12
    )
    assert reached.success
    return system, reached.schedule.to_vector()


def _stationarity(problem: SwitchingTimeProblem, T: np.ndarray) -> float:
    """max |e_p + J^T nu| with the least-squares nu (no constraint is active here)."""
    _, J = problem.residual_and_jacobian(T)
    e = np.zeros(T.size)
    e[-1] = 1.0
    nu = np.linalg.lstsq(J.T, -e, rcond=None)[0]
    return float(np.abs(e + J.T @ nu).max())


def test_newton_converges_quadratically_to_the_analytic_optimum() -> None:
    """From a feasible point 0.02 s off Ex. 5.1b's optimum each iteration roughly squares
    the stationarity residual, and the result is the switching-curve optimum."""
    system, T = _off_optimum(0.02)
    optimum = optimal_schedule(X0_B)
    problem = SwitchingTimeProblem(
        system, X0_B, ORIGIN, optimum, np.ones(2), rtol=1e-12, atol=1e-14
    )
    residuals = [_stationarity(problem, T)]
    for _ in range(2):
        r, J = problem.residual_and_jacobian(T)
        outcome = solve_kkt(problem, T, r, J, tol=1e-12, iterations=1)
        assert outcome is not None
        T = outcome.T
        residuals.append(_stationarity(problem, T))
    assert 1e-4 < residuals[0] < 1e-1
    assert residuals[1] <= 10 * residuals[0] ** 2
    assert residuals[2] <= max(10 * residuals[1] ** 2, 1e-11)
    np.testing.assert_allclose(T, optimum.to_vector(), rtol=0, atol=1e-8)
    np.testing.assert_allclose(
        resimulate(system, X0_B, optimum.with_vector(T)), ORIGIN, rtol=0, atol=1e-10
    )


def test_an_isolated_point_is_stationary_without_a_simulation() -> None:
    """Ex. 2.1's optimum has as many unknowns as terminal conditions: e_p lies in the span
    of J's rows at once, and nothing is simulated."""
    ex = thesis.example("2.1a")
    system = ex.system()
    schedule = minimum_time(system, ex.x0, ex.target).schedule
    problem = SwitchingTimeProblem(system, ex.x0, ex.target, schedule, np.ones(2), rtol=1e-10)
    T = schedule.to_vector()
    r, J = problem.residual_and_jacobian(T)
    outcome = solve_kkt(problem, T, r, J, tol=1e-9)
    assert outcome is not None and outcome.status == "converged"
    assert problem.simulations == 1
    np.testing.assert_array_equal(outcome.T, T)


class _Parabola:
    """T = (t, t_f), 0 <= t <= t_f, one terminal condition r = t_f - 1 - k (t - 0.5)^2:
    on r = 0, t_f = 1 + k (t - 0.5)^2, a strict minimum at t = 0.5 for k > 0 and a
    maximum for k < 0 (a reduced Hessian of 2 k z_t^2)."""

    normals = np.array([[-1.0, 0.0], [1.0, -1.0], [0.0, -1.0]])
    offsets = np.array([0.0, 0.0, -1e-9])
    target = np.zeros(1)
    rtol = 1e-10

    def __init__(self, k: float) -> None:
        self.k = k

    def feasible(self, T):
        return np.asarray(T, dtype=float)

    def residual(self, T):
        return np.array([T[1] - 1.0 - self.k * (T[0] - 0.5) ** 2])

    def residual_and_jacobian(self, T):
        return self.residual(T), np.array([[-2.0 * self.k * (T[0] - 0.5), 1.0]])

    def on_target(self, t: float) -> np.ndarray:
        return np.array([t, 1.0 + self.k * (t - 0.5) ** 2])


def test_newton_finds_the_minimum_and_refuses_a_maximum() -> None:
    """On the parabola the Newton iterations reach the minimum t = 0.5, t_f = 1; where
    t_f has a maximum along the zero-error set the reduced Hessian is negative and
    solve_kkt declines (None) rather than step towards it."""
    minimum = _Parabola(1.0)
    T = minimum.on_target(0.8)
    r, J = minimum.residual_and_jacobian(T)
    outcome = solve_kkt(minimum, T, r, J, tol=1e-12, iterations=6)
    assert outcome is not None and outcome.status == "converged"
    assert outcome.iterations <= 5  # 0.3 off, then 2e-3, 2e-8, ...: quadratic
    np.testing.assert_allclose(outcome.T, [0.5, 1.0], atol=1e-12)
    maximum = _Parabola(-1.0)
    T = maximum.on_target(0.8)
    r, J = maximum.residual_and_jacobian(T)
    assert solve_kkt(maximum, T, r, J, tol=1e-12) is None


def test_a_slightly_failing_certificate_is_refined_and_certified() -> None:
    """A feasible schedule 1e-4 s off the optimum fails the certificate by little
    (switches off sigma's zeros); the refinement certifies it at the analytic t_f."""
    system, T = _off_optimum(1e-4)
    schedule = optimal_schedule(X0_B).with_vector(T)
    failed = certify(system, X0_B, schedule, target=ORIGIN)
    assert not failed.ok and "switches" in failed.failed_checks
    assert repairs_module.near_extremal(failed)
    search = Search(
        system, X0_B, ORIGIN, final_options={"tol": 1e-9, "rtol": 1e-10, "atol": 1e-12}
    )
    refined = repairs_module.refine(search, failed.schedule)
    assert refined is not None
    checked = certify(system, X0_B, refined, target=ORIGIN)
    assert checked.ok, checked.message
    assert refined.final_time == pytest.approx(optimal_schedule(X0_B).final_time, abs=1e-9)


def test_minimum_time_refines_where_slsqp_stops_short(monkeypatch) -> None:
    """An SLSQP that stops at its start (as at the search's resolution) leaves a schedule
    whose certificate fails by little: minimum_time refines it and certifies the optimum
    in the same round."""

    def stopped(problem, T0, maxiter, evaluated=None):
        return T0, 0, True, None

    refine = rounds_module.refine
    refined = []

    def spy(*args):
        refined.append(refine(*args))
        return refined[-1]

    monkeypatch.setattr(shortest_module, "minimise_final_time", stopped)
    monkeypatch.setattr(rounds_module, "refine", spy)
    system, T = _off_optimum(1e-4)
    guess = optimal_schedule(X0_B).with_vector(T)
    result = minimum_time(system, X0_B, ORIGIN, guess)
    assert result.success, result.message
    assert len(refined) == 1 and refined[0] is not None
    assert result.iterations == 0  # no repair ran: the refined schedule is the result
    np.testing.assert_array_equal(result.schedule.to_vector(), refined[0].to_vector())
    assert result.final_time == pytest.approx(optimal_schedule(X0_B).final_time, abs=1e-9)
