"""minimum_time: true minimum time, structure found automatically, Pontryagin-certified."""

import dataclasses
import importlib
import time

import numpy as np
import pytest

from lagbang import (
    ControlAffineSystem,
    GaussNewtonOptions,
    InvalidInputError,
    LinearSystem,
    NumericalError,
    Robot,
    Schedule,
    solve_switching_times,
    thesis,
)
from lagbang.search import describe_structure, minimum_time
from lagbang.search.problem import Search
from lagbang.search.starts import generated_guesses, miss
from lagbang.simulate import simulate
from tests.counting import count_jacobians
from tests.reference_oscillator import optimal_schedule
from tests.resimulate import resimulate

TF_21 = 1 + 2 * np.sqrt(1.5)
# the modules (lagbang.search.minimum_time is also the name of the function it exports)
mt = importlib.import_module("lagbang.search.minimum_time")
starts_module = importlib.import_module("lagbang.search.starts")
shortest_module = importlib.import_module("lagbang.search.shortest")
rounds_module = importlib.import_module("lagbang.search.rounds")
final_time_stage = importlib.import_module("lagbang.optimize._final_time")


def check_reaches(result, example, atol=1e-7):
    system = example.system()
    final = resimulate(system, example.x0, result.schedule)
    np.testing.assert_allclose(final, example.target, atol=atol)


@pytest.mark.parametrize("start", [None, "3.1-1", "3.1-2"])
def test_ex_2_1_minimum_time_from_no_guess_and_from_chattering_guesses(start):
    ex = thesis.example("2.1b")
    guess = None if start is None else thesis.example(start).guess
    result = minimum_time(ex.system(), ex.x0, ex.target, guess)
    assert result.success, result.message
    assert result.final_time == pytest.approx(TF_21, abs=1e-8)
    assert result.structure == "u1: -+"
    assert result.certificate.ok
    check_reaches(result, ex)


@pytest.mark.parametrize(
    ("case", "keys"),
    [("a", ["5.1a-1", "5.1a-2", "5.1a-3"]), ("b", ["5.1b-1", "5.1b-2", "5.1b-3"])],
)
def test_ex_5_1_matches_the_analytic_switching_curve(case, keys):
    """Every thesis guess leads to the optimum of the semicircle feedback (eqs. 5.2-5.3)."""
    reference = optimal_schedule(thesis.example(keys[0]).x0)
    for key in keys:
        ex = thesis.example(key)
        result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess)
        assert result.success, (key, result.message)
        assert result.final_time == pytest.approx(reference.final_time, abs=1e-6)
        np.testing.assert_allclose(
            result.schedule.switch_times[0], reference.switch_times[0], atol=1e-6
        )
        assert result.schedule.initial[0] == reference.initial[0]
        # The thesis's own zero-cost schedules are slower than the optimum.
        assert result.final_time <= ex.thesis_T[-1] + 1e-9


def test_ex_5_1b_from_no_guess_finds_three_switches():
    ex = thesis.example("5.1b-1")
    result = minimum_time(ex.system(), ex.x0, ex.target)
    assert result.success, result.message
    assert result.final_time == pytest.approx(optimal_schedule(ex.x0).final_time, abs=1e-6)
    assert result.schedule.switch_counts == (3,)


@pytest.mark.parametrize(
    "key", ["5.2", "5.2-urdf", "5.4a-1-urdf", "5.4a-2-urdf", "5.4b-urdf", "5.3a"]
)
def test_thesis_robots_certified_no_slower_than_the_thesis(key):
    """No slower than the thesis, except on 5.4b, whose thesis schedule (t_f .368) does not
    reach the goal (test_optimize); tests/test_optimality_peers.py compares every one of
    these rows with a direct transcription."""
    ex = thesis.example(key)
    result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess)
    assert result.success, result.message
    assert result.certificate.ok
    if not key.startswith("5.4b"):
        assert result.final_time <= ex.thesis_T[-1] + 1e-5
    check_reaches(result, ex)


@pytest.mark.slow
@pytest.mark.parametrize("key", ["5.3b", "5.4a-2", "5.4b"])
def test_thesis_equations_certified(key):
    """As above on the equations (5.4b against a direct transcription only)."""
    ex = thesis.example(key)
    result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess)
    assert result.success, result.message
    if key != "5.4b":
        assert result.final_time <= ex.thesis_T[-1] + 1e-5
    check_reaches(result, ex, atol=1e-6)


def test_a_wrong_initial_sign_is_read_off_the_switching_function():
    """Ex. 5.3b from the thesis guess: SLSQP ends at t_f 23.27 with u3 on the wrong
    bound from t = 0; the next round takes u3's signs from sigma_3 and is certified, at
    the t_f of the search from every start (tests/test_optimality_peers.py compares that
    one with a direct transcription)."""
    ex = thesis.example("5.3b")
    result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess, max_starts=1)
    assert result.success, result.message
    first, second = result.structures
    assert first[0][2] == -second[0][2] == -1  # u3 starts at the other bound
    assert first[2] > result.final_time + 0.5
    every_start = minimum_time(ex.system(), ex.x0, ex.target, ex.guess)
    assert result.final_time == pytest.approx(every_start.final_time, abs=1e-8)
    check_reaches(result, ex, atol=1e-6)


@pytest.mark.slow
def test_ur5_rest_to_rest_certified_from_no_guess():
    """Six joints, gravity: shoulder pan 30 deg and lift -20 deg from the zero pose."""
    robot = Robot.from_example_robot_data("ur5")
    x0 = np.zeros(12)
    target = np.concatenate([np.deg2rad([30.0, -20.0, 0, 0, 0, 0]), np.zeros(6)])
    result = minimum_time(robot, x0, target, max_time=120)
    assert result.success, result.message
    assert sum(result.schedule.switch_counts) >= 11  # n - 1 switches at least
    final = resimulate(robot, x0, result.schedule)
    np.testing.assert_allclose(final, target, atol=1e-7)
    # horizons from the robot's time scale; the absolute ones (0.25 s, ...) ended at 0.2014018
    assert result.final_time == pytest.approx(0.1995354, abs=1e-6)


@pytest.mark.slow
def test_ur5_motion_of_every_joint_is_certified_from_no_guess():
    """The benchmark's hard motion (every joint 0.3-0.7 rad, 15 switches, a short
    wrist-1 pulse across which sigma stays below 1e-3 of its scale but changes sign
    at both switches): certified, and the schedule reaches the target."""
    robot = Robot.from_example_robot_data("ur5")
    q0 = np.array([0.0, -1.2, 1.0, -0.5, 0.8, 0.3])
    dq = np.array([0.5, -0.4, 0.6, 0.3, -0.5, 0.7])
    x0 = np.concatenate([q0, np.zeros(6)])
    target = np.concatenate([q0 + dq, np.zeros(6)])
    result = minimum_time(robot, x0, target, max_time=120)
    assert result.success and result.certificate.ok, result.message
    assert result.final_time == pytest.approx(0.1742836, abs=1e-6)
    assert sum(result.schedule.switch_counts) == 15
    np.testing.assert_allclose(resimulate(robot, x0, result.schedule), target, atol=1e-7)


def test_unreachable_target_is_a_clear_status():
    """x2 is not controllable: no schedule reaches x2 = 1."""
    system = LinearSystem(np.zeros((2, 2)), [[1.0], [0.0]], [-1.0], [1.0])
    result = minimum_time(system, [0.0, 0.0], [1.0, 1.0], max_switches=2)
    assert not result.success
    assert result.status == "unreachable"
    assert "reachable" in result.message
    assert result.certificate is None
    # the schedule is the start that came nearest: x1 = 1 is reached, x2 stays 0
    np.testing.assert_allclose(result.terminal_error, [0.0, -1.0], atol=1e-6)
    np.testing.assert_allclose(
        resimulate(system, [0.0, 0.0], result.schedule) - [1.0, 1.0],
        result.terminal_error,
        atol=1e-9,
    )


def test_progress_reports_each_round():
    ex = thesis.example("2.1b")
    lines = []
    minimum_time(ex.system(), ex.x0, ex.target, ex.guess, progress=lines.append)
    assert lines and lines[0].startswith("round 1: t_f = 3.44948974")


@pytest.mark.parametrize("option", ["max_rounds", "max_starts"])
def test_rejects_zero_rounds_or_starts(option):
    ex = thesis.example("2.1b")
    with pytest.raises(InvalidInputError, match=option):
        minimum_time(ex.system(), ex.x0, ex.target, ex.guess, **{option: 0})


def test_result_certificate_belongs_to_the_result_schedule():
    """With one round, the round's repair is not returned under the round's certificate:
    the round's SLSQP stops where the thesis's method did (its T: t_f 23.2743 s, the
    switches to 3e-3 s, u2's second switch at t_f dropped)."""
    ex = thesis.example("5.3b")
    result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess, max_rounds=1, max_starts=1)
    assert result.status == "not_certified"
    assert result.certificate.schedule.to_vector() == pytest.approx(result.schedule.to_vector())
    np.testing.assert_allclose(result.schedule.to_vector(), np.delete(ex.thesis_T, 3), atol=3e-3)


def test_describe_structure():
    assert describe_structure(Schedule([1, -1], [[0.1], [0.2, 0.3]], 1.0)) == "u1: +- | u2: -+-"


def test_slsqp_keeps_its_last_iterate_when_a_trial_point_diverges():
    """A trial whose simulation raises FloatingPointError ends the minimisation there."""
    from lagbang.optimize._final_time import minimise_final_time
    from lagbang.optimize._problem import SwitchingTimeProblem

    ex = thesis.example("3.1-1")
    problem = SwitchingTimeProblem(ex.system(), ex.x0, ex.target, ex.guess, np.ones(2))
    exact = problem.residual_and_jacobian
    calls = [0]

    def diverging_after_two(T):
        calls[0] += 1
        if calls[0] > 2:
            raise FloatingPointError("diverges")
        return exact(T)

    problem.residual_and_jacobian = diverging_after_two
    T0 = ex.guess.to_vector()
    T, iterations, converged, _ = minimise_final_time(problem, T0, 50)
    assert calls[0] == 3
    assert np.all(np.isfinite(T)) and T.shape == T0.shape
    assert iterations <= 2 and not converged


class _JitteryProblem:
    """min t_f s.t. t_f = 2 + (t1 - 0.5)^2, each residual off by a deterministic jitter of
    1e-8, as an integration at the search's tolerance leaves it; N T <= b keeps
    0 <= t1 <= t_f."""

    normals = np.array([[1.0, -1.0], [-1.0, 0.0], [0.0, -1.0]])
    offsets = np.array([0.0, 0.0, -1e-9])

    def __init__(self) -> None:
        self.evaluations = 0

    def margins(self, T):
        return None  # no path constraints, as SwitchingTimeProblem

    def residual_and_jacobian(self, T):
        self.evaluations += 1
        jitter = 1e-8 * np.sin(1e9 * T[0]) * np.cos(3e8 * T[1])
        residual = np.array([2.0 + (T[0] - 0.5) ** 2 - T[1] + jitter])
        return residual, np.array([[2.0 * (T[0] - 0.5), -1.0]])


def test_slsqp_stops_a_line_search_below_the_integrations_resolution():
    """At the optimum SLSQP's line search backtracks through points whose merit differs
    only by the jitter (33 evaluations without the rule); it stops at the iterate."""
    from lagbang.optimize._final_time import minimise_final_time

    problem = _JitteryProblem()
    T, _, converged, _ = minimise_final_time(problem, np.array([1.5, 3.0]), 200)
    assert converged
    np.testing.assert_allclose(T, [0.5, 2.0], rtol=0, atol=1e-6)
    assert problem.evaluations <= 16


@pytest.mark.parametrize(
    ("t1", "slope", "kkt"),
    [
        (0.0, 2.0, True),  # t1 = 0 active and holding t_f down: e_p = -J^T - 2 (-e_1)
        (0.0, -2.0, False),  # the same span, but t_f falls as t1 leaves 0: mu = -2 < 0
        (0.3, 2.0, False),  # t1 free and t_f falls along it: not stationary
        (0.3, 0.0, True),  # t1 free with no effect on t_f: stationary
    ],
)
def test_exact_kkt_points_of_min_tf_with_one_terminal_condition(t1, slope, kkt):
    """T = (t1, t_f) with 0 <= t1 <= t_f, one terminal condition of Jacobian (slope, -1):
    e_p + J^T nu + N_a^T mu = 0 gives nu = 1, mu = slope where t1 = 0 is active."""
    from lagbang.optimize._final_time import exact_kkt_point

    normals = np.array([[1.0, -1.0], [-1.0, 0.0], [0.0, -1.0]])
    offsets = np.array([0.0, 0.0, -1e-9])
    J = np.array([[slope, -1.0]])
    assert exact_kkt_point(np.array([t1, 2.0]), J, normals, offsets) is kkt


@pytest.mark.parametrize("key", ["5.2", "5.4a-1-urdf"])
def test_slsqp_stops_at_an_exact_kkt_point_for_the_same_minimum(monkeypatch, key):
    """At the first iterate within STALL_ERROR that is a KKT point to round-off, SLSQP
    stops: fewer search simulations, and the polished t_f is the one SLSQP's own
    convergence gives."""
    ex = thesis.example(key)
    calls = count_jacobians(monkeypatch, mt.SEARCH_RTOL)
    runs = {}
    for rule in (True, False):
        if not rule:
            monkeypatch.setattr(final_time_stage, "exact_kkt_point", lambda *args: False)
        calls[0] = 0
        result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess)
        assert result.status == "certified"
        runs[rule] = (result.final_time, calls[0])
    assert runs[True][1] < runs[False][1]
    np.testing.assert_allclose(runs[True][0], runs[False][0], rtol=0, atol=1e-9)


def test_slsqp_objective_scale_stops_the_zig_zag_on_ex_5_1a_2(monkeypatch):
    """Minimising t_f itself, SLSQP's first steps overshoot on Ex. 5.1a-2 (a manifold of
    zero-error points) and it zig-zags; t_f OBJECTIVE_SCALE / t_f0 reaches the same
    certified optimum, the switching-curve one, in fewer search simulations."""
    ex = thesis.example("5.1a-2")
    calls = count_jacobians(monkeypatch, mt.SEARCH_RTOL)
    runs = {}
    reached = solve_switching_times(  # SLSQP's start, as minimum_time reaches it
        ex.system(),
        ex.x0,
        ex.target,
        ex.guess,
        maxiter=mt.START_ITERATIONS,
        options=GaussNewtonOptions(step_memory=True),
        tol=mt.SEARCH_TOL,
        rtol=mt.SEARCH_RTOL,
        atol=mt.SEARCH_ATOL,
    )
    for scale in (final_time_stage.OBJECTIVE_SCALE, None):
        if scale is None:  # the objective t_f itself: the scale is the start's t_f0
            monkeypatch.setattr(final_time_stage, "OBJECTIVE_SCALE", reached.schedule.final_time)
        calls[0] = 0
        result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess)
        assert result.status == "certified"
        runs[scale is None] = (result.final_time, calls[0])
    assert runs[False][1] <= runs[True][1] - 5
    optimum = optimal_schedule(ex.x0).final_time
    for final_time, _ in runs.values():
        assert final_time == pytest.approx(optimum, abs=1e-8)


def test_slsqp_starts_from_the_simulation_that_reached_its_start(monkeypatch):
    """The Gauss-Newton solve that reaches the target leaves its last residual and
    Jacobian; SLSQP takes them (the same numbers a new simulation gives) and never
    simulates its start again."""
    slsqp = shortest_module.minimise_final_time
    starts: list[bool] = []

    def watched(problem, T0, maxiter, evaluated=None):
        assert evaluated is not None
        fresh = problem.residual_and_jacobian(T0)
        np.testing.assert_array_equal(evaluated[0], fresh[0])
        np.testing.assert_array_equal(evaluated[1], fresh[1])
        simulate_at = problem.residual_and_jacobian

        def counted(T):
            starts.append(np.array_equal(T, T0))
            return simulate_at(T)

        problem.residual_and_jacobian = counted
        return slsqp(problem, T0, maxiter, evaluated)

    monkeypatch.setattr(shortest_module, "minimise_final_time", watched)
    ex = thesis.example("5.1a-1")
    result = minimum_time(ex.system(), ex.x0, ex.target, guess=ex.guess)
    assert result.success
    assert starts and not any(starts)


def test_a_converged_slsqp_point_with_void_switches_is_polished_without_a_new_slsqp(
    monkeypatch,
):
    """Ex. 5.1a's second guess: SLSQP moves the first switch to 0 and converges; the
    schedule without it (initial sign flipped) is the same KKT point, so it is polished
    and certified without another SLSQP run, at the optimum t_f."""
    runs = []
    slsqp = shortest_module.minimise_final_time

    def counted(problem, T0, maxiter, evaluated=None):
        out = slsqp(problem, T0, maxiter, evaluated)
        runs.append((problem.template.switch_counts, out[2]))
        return out

    monkeypatch.setattr(shortest_module, "minimise_final_time", counted)
    ex = thesis.example("5.1a-2")
    result = minimum_time(ex.system(), ex.x0, ex.target, ex.guess)
    assert runs == [((3,), True)]
    assert result.success and result.schedule.switch_counts == (2,)
    assert result.schedule.initial.tolist() == [-ex.guess.initial[0]]
    np.testing.assert_allclose(result.final_time, optimal_schedule(ex.x0).final_time, atol=1e-9)


@pytest.mark.parametrize(
    "switches",
    [
        [[0.0, 0.05], [0.2, 0.3, 0.3, 0.45]],  # at 0 (the initial sign flips), a pair
        [[0.05, 0.46], [0.2, 0.45]],  # at t_f: x'(t_f) takes the control before it
    ],
)
def test_void_switches_keep_the_other_columns_of_the_terminal_jacobian(switches):
    """Void switches move nothing: the Jacobian of the simplified schedule is the full
    one without their columns, but for the t_f column after a switch at t_f (here 45
    off), recomputed from x(t_f); both match the simplified schedule's own."""
    ex = thesis.example("5.4a-1")
    system = ex.system()
    full = Schedule([1, -1], switches, 0.46)
    sim = simulate(system, ex.x0, full, sensitivities=True, rtol=1e-11)
    target = sim.terminal_state - 1e-3  # any target: x(t_f) = target + residual
    reduced, removed = full.without_void_switches(1e-6)
    assert removed
    expected = simulate(system, ex.x0, reduced, sensitivities=True, rtol=1e-11).jacobian
    carried = shortest_module.without_void_columns(
        system, (sim.terminal_state - target, sim.jacobian), target, full, reduced, 1e-6
    )
    np.testing.assert_allclose(carried, expected, rtol=1e-7, atol=1e-9)


def test_generated_starts_of_a_horizon_come_nearest_the_target_first():
    """Each horizon's starts (pulse-test signs and every one-control flip), ranked by
    the terminal error they reach, so the one most likely to converge is tried first."""
    ex = thesis.example("5.4a-1-urdf")
    system = ex.system()
    starts = generated_guesses(Search(system, ex.x0, ex.target, limit=8))
    first = [next(starts) for _ in range(system.n_controls + 1)]
    assert {c.final_time for c in first} == {first[0].final_time}
    signs = {tuple(c.initial) for c in first}
    assert len(signs) == system.n_controls + 1  # the favoured signs and one flip per control
    misses = [miss(Search(system, ex.x0, ex.target), c) for c in first]
    assert misses == sorted(misses) and misses[0] < misses[-1]
    direct = np.linalg.norm(simulate(system, ex.x0, first[0]).terminal_state - ex.target)
    assert misses[0] == pytest.approx(direct, rel=1e-5)


def test_a_smaller_structure_that_misses_the_target_keeps_the_larger_one(monkeypatch):
    """_shortest: when the structure left after removing void switches cannot be brought
    back to the target, the schedule keeps its switches and is polished as it is."""
    ex = thesis.example("3.1-1")  # 4 switches: SLSQP merges a pair
    system = ex.system()
    start = solve_switching_times(system, ex.x0, ex.target, ex.guess, tol=1e-9)
    assert start.success
    real = shortest_module.solve_switching_times
    refused = []

    def refuse_smaller(system, x0, target, guess, **options):
        if sum(guess.switch_counts) < sum(ex.guess.switch_counts):
            refused.append(guess)
            result = real(system, x0, target, guess, **options)
            return dataclasses.replace(result, success=False, status="stalled")
        return real(system, x0, target, guess, **options)

    monkeypatch.setattr(shortest_module, "solve_switching_times", refuse_smaller)
    options = {"tol": 1e-9, "rtol": 1e-10, "atol": 1e-12}
    search = Search(system, ex.x0, ex.target, search_options=options, final_options=options)
    schedule, _ = shortest_module.shortest(search, start.schedule)
    assert refused, "SLSQP should have produced void switches on this chattering guess"
    assert schedule.switch_counts == ex.guess.switch_counts
    np.testing.assert_allclose(resimulate(system, ex.x0, schedule), ex.target, atol=1e-7)


def test_generated_starts_add_at_most_extra_switches_and_respect_the_limit():
    system = thesis.double_integrator()  # n = 2, m = 1: one switch first
    x0, target = np.array([1.0, 1.0]), np.zeros(2)
    counts = {c.switch_counts[0] for c in generated_guesses(Search(system, x0, target, limit=8))}
    assert counts == set(range(1, 2 + starts_module.EXTRA_SWITCHES))
    capped = generated_guesses(Search(system, x0, target, limit=2))
    assert {c.switch_counts[0] for c in capped} == {1, 2}


def test_a_generated_start_whose_simulation_diverges_ranks_last():
    """_miss: a start whose integration fails (x' = x^2 + u blows up before t = 1) misses
    by inf, so the ranking puts it last instead of raising."""
    system = ControlAffineSystem(
        lambda x: x**2, lambda x: np.ones((1, 1)), [-1.0], [1.0], state_dimension=1
    )
    blows_up = Schedule([1], [[]], 2.0)
    assert miss(Search(system, np.ones(1), np.zeros(1)), blows_up) == np.inf
    short = Schedule([-1], [[]], 0.1)
    assert np.isfinite(miss(Search(system, np.ones(1), np.zeros(1)), short))


@pytest.mark.parametrize("budget", [0.0, -1.0, np.nan, np.inf])
def test_time_budget_must_be_a_positive_finite_duration(budget):
    ex = thesis.example("2.1b")
    with pytest.raises(InvalidInputError, match="max_time: must be a finite number > 0 s"):
        minimum_time(ex.system(), ex.x0, ex.target, ex.guess, max_time=budget)


def test_time_budget_is_kept_inside_a_stage(monkeypatch):
    """No simulation starts after the deadline (it was checked between stages only, and
    one Gauss-Newton start overran a 150 s budget on a Panda by 24 s). A clock that
    ticks one second per reading, a 5 s budget, and a target no start can reach (x2
    has no input), so the search would otherwise sweep every start."""
    system = LinearSystem(np.zeros((2, 2)), [[1.0], [0.0]], [-1.0], [1.0])
    clock = {"now": 0.0}

    def tick() -> float:
        clock["now"] += 1.0
        return clock["now"]

    started_at = []
    import lagbang.optimize._problem as problem_module

    def timed(real):
        def wrapper(*args, **kwargs):
            started_at.append(clock["now"])
            return real(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(time, "perf_counter", tick)
    monkeypatch.setattr(starts_module, "simulate", timed(starts_module.simulate))
    monkeypatch.setattr(problem_module, "simulate_arcs", timed(problem_module.simulate_arcs))
    result = minimum_time(system, [0.0, 0.0], [0.5, 1.0], max_time=5.0)
    monkeypatch.undo()
    assert started_at and max(started_at) <= 1.0 + 5.0  # the first reading is the start
    assert (result.success, result.status) == (False, "unreachable")
    assert "stopped at the time budget max_time=5.0 s" in result.message


def test_light_coupled_pendulum_is_certified_from_no_guess():
    """example-robot-data's double pendulum at 5 N·m moves in 0.05-0.1 s: from horizons of
    0.25 s and more (no time scale) no start reached the target in 60 s; horizons from
    the robot's time scale certify it."""
    robot = Robot.from_example_robot_data("double_pendulum_continuous", torque_limits=5.0)
    x0, target = np.zeros(4), np.array([1.5, 1.0, 0.0, 0.0])
    assert robot.time_scale(x0, target) < 0.25
    result = minimum_time(robot, x0, target, max_time=30)
    assert result.success, result.message
    assert 0.05 < result.final_time < 0.25
    np.testing.assert_allclose(resimulate(robot, x0, result.schedule), target, atol=1e-7)


def test_generated_horizons_follow_the_time_scale():
    """A robot's generated starts span HORIZON_FACTORS times its time scale; a system
    without one (the thesis's equations) keeps the absolute HORIZONS."""
    ex = thesis.example("5.4a-1-urdf")
    robot = ex.system()
    x0, target = np.asarray(ex.x0, float), np.asarray(ex.target, float)
    scale = robot.time_scale(x0, target)
    horizons = {c.final_time for c in generated_guesses(Search(robot, x0, target, limit=8))}
    np.testing.assert_allclose(
        sorted(horizons), [scale * f for f in starts_module.HORIZON_FACTORS]
    )
    equations = thesis.example("5.4a-1").system()
    assert equations.time_scale(x0, target) is None
    horizons = {c.final_time for c in generated_guesses(Search(equations, x0, target, limit=8))}
    np.testing.assert_allclose(sorted(horizons), starts_module.HORIZONS)


def test_a_budget_spent_before_any_simulation_says_so(monkeypatch):
    """Nothing simulated: the status is unreachable with the budget named, and the
    placeholder schedule's terminal error is infinite, not a made-up number."""
    clock = {"now": 0.0}

    def tick() -> float:
        clock["now"] += 1.0
        return clock["now"]

    system = thesis.double_integrator()
    monkeypatch.setattr(time, "perf_counter", tick)
    result = minimum_time(system, [1.0, 1.0], [0.0, 0.0], max_time=0.5)
    monkeypatch.undo()
    assert (result.success, result.status, result.iterations) == (False, "unreachable", 0)
    assert "stopped at the time budget max_time=0.5 s" in result.message
    assert np.all(np.isinf(result.terminal_error))


@pytest.mark.parametrize("scale", [0.0, -1.0, np.nan, np.inf])
def test_a_time_scale_that_is_not_a_duration_is_refused(scale):
    system = thesis.double_integrator()
    system.time_scale = lambda x0, target: scale
    with pytest.raises(InvalidInputError, match="time_scale"):
        minimum_time(system, [1.0, 1.0], [0.0, 0.0])


def test_a_start_where_the_dynamics_are_not_finite_is_refused():
    """r = 0 on the r-theta arm (eq. 5.4 divides by r): a clear error, not 'unreachable'."""
    with pytest.raises(InvalidInputError, match="dynamics are not finite at x0"):
        minimum_time(thesis.r_theta(), [0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.5, 0.0])


def _history(lines):
    """Structures ``(signs, switch counts, t_f)`` of ``minimum_time``'s progress lines."""
    out = []
    for line in lines:
        head, structure = line.split(" s, ", 1)
        counts = tuple(len(part.split(": ")[1]) - 1 for part in structure.split(" | "))
        out.append(((), counts, float(head.split("t_f = ")[1])))
    return out


#: Rounds of one start on a Panda motion of benchmarks/bench_minimum_time.py (progress
#: lines, certificates dropped): joints 1 and 3 gain switches every round for ~1e-5
#: relative in t_f.
PANDA_ROUNDS = [
    "t_f = 0.116386811 s, u1: +-+- | u2: +- | u3: -+- | u4: -+- | u5: -+- | u6: +-+ | u7: +-+",
    "t_f = 0.11637985 s, u1: +-+-+- | u2: +-+- | u3: -+-+- | u4: -+- | u5: -+- | u6: +-+ "
    "| u7: +-+-+",
    "t_f = 0.103001833 s, u1: -+-+-+- | u2: +- | u3: +-+-+ | u4: -+- | u5: +-+- | u6: +-+ "
    "| u7: +-+-+",
    "t_f = 0.102977959 s, u1: -+-+-+-+- | u2: +-+- | u3: +-+-+-+ | u4: -+- | u5: +-+- | u6: +-+ "
    "| u7: +-+-+-+",
    "t_f = 0.10297655 s, u1: -+-+-+-+-+- | u2: +-+-+- | u3: +-+-+-+ | u4: -+-+- | u5: +-+- "
    "| u6: +-+-+ | u7: +-+-+-+-+",
    "t_f = 0.102975724 s, u1: -+-+-+-+-+-+- | u2: +-+-+- | u3: +-+-+-+-+ | u4: -+- | u5: +-+- "
    "| u6: +-+-+ | u7: +-+-+-+-+-+",
    "t_f = 0.102975205 s, u1: -+-+-+-+-+-+-+- | u2: +-+-+- | u3: +-+-+-+-+-+ | u4: -+- "
    "| u5: +-+- | u6: +-+-+ | u7: +-+-+-+-+-+",
]
#: The rounds of the UR5 motion of every joint, which certifies after round 3.
UR5_ROUNDS = [
    "t_f = 0.180473977 s, u1: +-+ | u2: +-+ | u3: -+- | u4: +-+ | u5: -+ | u6: +-+",
    "t_f = 0.174284532 s, u1: +-+ | u2: -+-+ | u3: +-+- | u4: -+- | u5: -+ | u6: +-+",
    "t_f = 0.174283646 s, u1: +-+ | u2: -+-+ | u3: +-+- | u4: -+-+- | u5: -+ | u6: +-+",
]


#: The UR5 wrist motion of benchmarks/bench_structure_search.py from absolute horizons:
#: rounds 3-6 add switches for 2e-4 to 5e-4 of t_f each, and round 8 is certified.
WRIST_ROUNDS = [
    "t_f = 0.141192999 s, u1: +-+ | u2: +-+ | u3: +-+ | u4: +- | u5: -+- | u6: +-+",
    "t_f = 0.127768125 s, u1: -+-+ | u2: -+- | u3: -+-+- | u4: +- | u5: -+- | u6: -+-+",
    "t_f = 0.127698809 s, u1: -+-+-+ | u2: -+-+- | u3: -+-+-+- | u4: +-+- | u5: -+- | u6: -+-+-+",
    "t_f = 0.127673128 s, u1: -+-+-+ | u2: -+-+- | u3: -+-+-+-+- | u4: +-+-+- | u5: -+- "
    "| u6: -+-+-+-+",
    "t_f = 0.127641151 s, u1: -+-+-+ | u2: -+-+- | u3: -+-+-+-+-+- | u4: +-+-+- | u5: -+- "
    "| u6: -+-+-+-+-+",
    "t_f = 0.127580013 s, u1: -+-+-+ | u2: -+-+- | u3: -+-+-+-+-+-+- | u4: +-+-+-+- "
    "| u5: -+- | u6: -+-+-+-+-+",
    "t_f = 0.127526894 s, u1: -+-+ | u2: -+- | u3: +-+- | u4: +- | u5: -+- | u6: -+-+-",
    "t_f = 0.127490352 s, u1: -+-+ | u2: -+- | u3: +-+- | u4: +- | u5: +-+ | u6: -+-+-",
]


def test_rounds_that_add_switches_for_a_negligible_gain_chatter():
    """_chattering fires on the Panda's rounds once CHATTER_ROUNDS of them in a row
    added switches for less than CHATTER_GAIN of t_f each (its round 7), naming the
    controls that gained switches; never on the UR5 rounds that end certified, the
    wrist motion's slow but real progress included."""
    panda = _history(PANDA_ROUNDS)
    fired = [
        k for k in range(1, len(panda) + 1) if rounds_module.chattering(panda[:k]) is not None
    ]
    assert fired == [7]
    why = rounds_module.chattering(panda)
    assert "u1 8 -> 14" in why and "u3 6 -> 10" in why and "u4" not in why
    assert "-2.8e-06 s" in why
    for rounds in (UR5_ROUNDS, WRIST_ROUNDS):
        history = _history(rounds)
        assert all(
            rounds_module.chattering(history[:k]) is None for k in range(1, len(history) + 1)
        )


@pytest.mark.parametrize(
    "case",
    ["gain", "no new switches"],
)
def test_rounds_that_still_gain_or_add_no_switches_do_not_chatter(case):
    """A 1e-3 relative gain per round is progress; tiny gains with no switch added
    are the SLSQP/repair rounds' own jitter, not switches piling up."""
    counts = [(2 + 2 * k,) for k in range(5)] if case == "gain" else [(4,)] * 5
    gain = 1e-3 if case == "gain" else 1e-9
    history = [((1,), c, 5.0 * (1 - gain) ** k) for k, c in enumerate(counts)]
    assert rounds_module.chattering(history) is None


def test_chattering_rounds_end_the_start_with_the_reason(monkeypatch):
    """minimum_time: a start whose rounds chatter stops after CHATTER_ROUNDS + 1 rounds
    (not max_rounds), says so in the progress and in the result's message, and the
    result is not certified. (shortest is replaced by one that returns a schedule
    with two more switches and a 1e-8 s shorter t_f each round.)"""
    ex = thesis.example("5.1a-1")
    calls = []

    def piling_up(search, schedule, *args, **kwargs):
        k = len(calls)
        calls.append(k)
        tf = 5.0 - 1e-8 * k
        times = np.linspace(0.0, tf, 4 + 2 * k)[1:-1]
        return Schedule([-1], [times], tf), 1

    monkeypatch.setattr(rounds_module, "shortest", piling_up)
    lines = []
    result = minimum_time(
        ex.system(), ex.x0, ex.target, ex.guess, max_starts=1, progress=lines.append
    )
    assert result.status == "not_certified" and not result.success
    assert len(calls) == result.rounds == rounds_module.CHATTER_ROUNDS + 1 < 12
    assert lines[-1].startswith("stopped: it chatters")
    assert "the rounds of a start were stopped because it chatters" in result.message


def _escaping_system() -> ControlAffineSystem:
    """x' = x^2 + u, |u| <= 1, with the numerical drift Jacobian: from x = 4 the free
    motion escapes at t = 0.25 s, the first generated horizon. The drift takes 2 ms a
    call, so that DOP853 shrinking its steps into the escape runs for long (the fixed
    central-difference stencil alone no longer makes it slow)."""

    def slow_square(x):
        time.sleep(2e-3)
        return x**2

    return ControlAffineSystem(slow_square, lambda x: np.ones((1, 1)), [-1.0], [1.0])


@pytest.mark.slow
def test_the_budget_holds_inside_the_start_generators_pulse_simulation():
    """Issue 23: the pulse simulation of the first horizon runs into the escape (SciPy's
    DOP853 shrinking its steps for minutes), and the budget was read only between
    simulations, so max_time=5 still ran after 250 s. Now it ends within the budget
    plus 3 s, unreachable, and says that the budget stopped it."""
    started = time.perf_counter()
    result = minimum_time(_escaping_system(), [4.0], [1.0], max_time=5.0)
    assert time.perf_counter() - started < 5.0 + 3.0
    assert (result.success, result.status) == (False, "unreachable")
    assert "stopped at the time budget max_time=5.0 s" in result.message


def test_a_budget_ends_the_start_generator_inside_a_simulation():
    """The generator's own simulations (pulse, ranking) stop at an enclosing budget."""
    from lagbang._budget import time_budget
    from lagbang.exceptions import OutOfTime

    started = time.perf_counter()
    with pytest.raises(OutOfTime), time_budget(0.5):
        list(
            generated_guesses(
                Search(_escaping_system(), np.array([4.0]), np.array([1.0]), limit=2)
            )
        )
    assert time.perf_counter() - started < 0.5 + 3.0


# -- issue 23: zero-length motions, refused options, typed numerical failures -------------
def double_integrator() -> LinearSystem:
    return LinearSystem([[0.0, 1.0], [0.0, 0.0]], [0.0, 1.0], [-1.0], [1.0])


def test_a_target_equal_to_the_start_takes_zero_time():
    result = minimum_time(double_integrator(), [0.0, 0.0], [0.0, 0.0])
    assert (result.status, result.success, result.final_time) == ("at_target", True, 0.0)
    assert result.certificate is None and result.schedule.switch_counts == (0,)
    np.testing.assert_array_equal(result.terminal_error, [0.0, 0.0])
    assert "the minimum time is 0 s" in result.message


def test_a_target_within_tol_of_the_start_takes_zero_time_and_one_outside_does_not():
    assert minimum_time(double_integrator(), [0.0, 0.0], [1e-10, 0.0]).final_time == 0.0
    assert minimum_time(double_integrator(), [0.0, 0.0], [1e-3, 0.0]).final_time > 0.0


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"rtol": np.nan}, "rtol: must be a finite number > 0, got nan"),
        ({"atol": 0.0}, "atol: must be a finite number > 0"),
        ({"tol": -1.0}, "tol: must be a finite number > 0"),
        ({"max_switches": 0}, "max_switches: must be an integer >= 1, got 0"),
        ({"max_switches": 2.0}, "max_switches: must be an integer >= 1"),
        ({"max_rounds": np.nan}, "max_rounds: must be an integer >= 1"),
        ({"maxiter": 0}, "maxiter: must be an integer >= 1"),
        ({"max_time": "5"}, "max_time: must be a finite number > 0 s, got '5'"),
        ({"max_time": True}, "max_time: must be a finite number > 0 s, got True"),
        ({"certificate_options": {"sign_tol": np.nan}}, "sign_tol: must be a finite number > 0"),
        ({"certificate_options": {"sgn_tol": 1.0}}, r"certificate_options: unknown option\(s\)"),
        ({"certificate_options": {"target": [0.0, 0.0]}}, "certificate_options: must not hold"),
        ({"guess": Schedule([1], [[]], 0.0)}, "guess: has final_time 0 s"),
        ({"guess": Schedule([1], [[0.1, 0.2]], 1.0), "max_switches": 1}, "more than max_switches"),
    ],
)
def test_bad_options_are_refused_before_the_search(options, match):
    with pytest.raises(InvalidInputError, match=match):
        minimum_time(double_integrator(), [0.0, 0.0], [1.0, 0.0], **options)


def test_max_switches_bounds_the_generated_starts_too():
    """The double integrator needs one switch; with max_switches=1 no start has two."""
    result = minimum_time(double_integrator(), [0.0, 0.0], [1.0, 0.0], max_switches=1)
    assert result.success and result.schedule.switch_counts == (1,)
    assert all(max(counts) <= 1 for _, counts, _ in result.structures)
    np.testing.assert_allclose(result.final_time, 2.0, atol=1e-8)


def test_a_badly_scaled_linear_system_fails_with_a_typed_error():
    """A = [[0, 1e20], [0, 0]]: the transition matrices lose all precision; the costate
    solve must not leak numpy's LinAlgError."""
    system = LinearSystem([[0.0, 1e20], [0.0, 0.0]], [0.0, 1.0], [-1.0], [1.0])
    with pytest.raises(NumericalError, match="too badly scaled"):
        minimum_time(system, [0.0, 0.0], [1e-8, 0.0])


def test_wrong_typed_system_progress_and_certificate_options_are_refused():
    with pytest.raises(InvalidInputError, match="system: must be a lagbang.ControlAffineSystem"):
        minimum_time("double integrator", [0.0, 0.0], [1.0, 0.0])  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="progress: must be a callable"):
        minimum_time(double_integrator(), [0.0, 0.0], [1.0, 0.0], progress="print")  # type: ignore[arg-type]
    with pytest.raises(InvalidInputError, match="certificate_options: must be a dict"):
        minimum_time(double_integrator(), [0.0, 0.0], [1.0, 0.0], certificate_options=[1])  # type: ignore[arg-type]
