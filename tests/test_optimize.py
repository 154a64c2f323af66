"""solve_switching_times on the thesis's examples (Ch. II, III, V)."""

import warnings

import numpy as np
import pytest
from scipy.optimize import minimize

from lagbang import (
    ControlAffineSystem,
    GaussNewtonOptions,
    InvalidInputError,
    LinearSystem,
    ProjectionOptions,
    Schedule,
    solve_switching_times,
    thesis,
)
from lagbang.optimize._gauss_newton import constrained_least_squares
from lagbang.optimize._problem import SwitchingTimeProblem
from lagbang.simulate import Arcs, simulate, terminal_jacobian
from tests.counting import count_jacobians
from tests.resimulate import resimulate

T_21 = np.array([1 + np.sqrt(1.5), 1 + 2 * np.sqrt(1.5)])  # analytic optimum, Ex. 2.1


@pytest.mark.parametrize("method", ["gauss-newton", "seed"])
def test_ex_2_1_converges_to_the_analytic_switch(method):
    ex = thesis.example("2.1b")
    result = solve_switching_times(ex.system(), ex.x0, ex.target, ex.guess, method=method)
    assert result.success, result.message
    np.testing.assert_allclose(result.schedule.to_vector(), T_21, atol=1e-5)
    np.testing.assert_allclose(result.history[0], ex.guess.to_vector())
    # DFP from the thesis's guess: the thesis needed 12 iterations.
    if method == "seed":
        assert 4 <= result.iterations <= 36


def test_steepest_descent_from_near_the_solution():
    ex = thesis.example("2.1a")
    guess = Schedule([-1], [[2.5]], 4.0)
    result = solve_switching_times(ex.system(), ex.x0, ex.target, guess, method="steepest")
    assert result.success, result.message
    np.testing.assert_allclose(result.schedule.to_vector(), T_21, atol=1e-5)


@pytest.mark.slow
def test_ex_5_2_seed_reaches_the_thesis_final_time():
    ex = thesis.example("5.2")
    system = ex.system()
    seed = solve_switching_times(system, ex.x0, ex.target, ex.guess, method="seed")
    assert seed.success, seed.message
    assert seed.schedule.final_time == pytest.approx(1.9644, abs=1e-4)
    assert 6 <= seed.iterations <= 57  # thesis: 19
    np.testing.assert_allclose(resimulate(system, ex.x0, seed.schedule), ex.target, atol=1e-7)
    default = solve_switching_times(system, ex.x0, ex.target, ex.guess)
    assert default.success
    assert 3 * default.iterations <= ex.thesis_iterations  # 19 in the thesis
    np.testing.assert_allclose(resimulate(system, ex.x0, default.schedule), ex.target, atol=1e-7)


@pytest.mark.parametrize("key", ["3.1-1", "3.1-2", "5.1a-3", "5.1b-3", "5.3a", "5.4a-2"])
def test_default_method_reaches_the_target_from_the_thesis_guess(key):
    ex = thesis.example(key)
    system = ex.system()
    result = solve_switching_times(system, ex.x0, ex.target, ex.guess)
    assert result.success, result.message
    assert np.linalg.norm(result.terminal_error) <= 1e-9
    np.testing.assert_allclose(resimulate(system, ex.x0, result.schedule), ex.target, atol=1e-7)
    for T in result.history:  # every iterate is admissible (eq. 3.3)
        assert np.all(ex.guess.constraint_matrix() @ T <= 1e-12)


@pytest.mark.parametrize("key", ["5.2", "5.4a-2-urdf"])
def test_a_converged_solve_returns_the_terminal_jacobian_at_its_schedule(key):
    """Unweighted, as simulate(..., sensitivities=True) gives it at the solve's tolerances;
    the other methods, which do not end on a simulation with sensitivities, give None."""
    ex = thesis.example(key)
    system = ex.system()
    weights = np.linspace(1.0, 2.0, system.n_states)
    result = solve_switching_times(system, ex.x0, ex.target, ex.guess, weights=weights)
    assert result.success and result.terminal_jacobian is not None
    again = simulate(system, ex.x0, result.schedule, sensitivities=True)
    np.testing.assert_allclose(result.terminal_jacobian, again.jacobian, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(result.terminal_error, again.terminal_state - ex.target, atol=1e-15)
    seeded = solve_switching_times(system, ex.x0, ex.target, ex.guess, method="seed", maxiter=5)
    assert seeded.terminal_jacobian is None


@pytest.mark.parametrize("key", ["5.2-urdf", "5.4a-1"])
def test_without_final_jacobian_the_last_step_is_confirmed_state_only(monkeypatch, key):
    """From a schedule converged at the search tolerances, the polish at 1e-10 takes one
    step; without final_jacobian it is checked by a state-only simulation: one
    simulation with sensitivities fewer, the same schedule and terminal error, no
    Jacobian in the result; the schedule still reaches the target when re-simulated."""
    ex = thesis.example(key)
    system = ex.system()
    near = solve_switching_times(system, ex.x0, ex.target, ex.guess, tol=1e-6, rtol=1e-6)
    assert near.success
    jacobians = count_jacobians(monkeypatch)
    results = {}
    for wanted in (True, False):
        jacobians[0] = 0
        result = solve_switching_times(
            system,
            ex.x0,
            ex.target,
            near.schedule,
            rtol=1e-10,
            options=GaussNewtonOptions(final_jacobian=wanted),
        )
        assert result.success and result.iterations == 1
        results[wanted] = (result, jacobians[0])
    (full, with_jacobian), (confirmed, without) = results[True], results[False]
    assert without == with_jacobian - 1
    assert full.terminal_jacobian is not None and confirmed.terminal_jacobian is None
    np.testing.assert_allclose(
        confirmed.schedule.to_vector(), full.schedule.to_vector(), atol=1e-14
    )
    assert np.max(np.abs(confirmed.terminal_error)) <= 1e-9
    np.testing.assert_allclose(
        resimulate(system, ex.x0, confirmed.schedule), ex.target, rtol=0, atol=1e-8
    )


@pytest.mark.parametrize("key", ["5.2-urdf", "5.4a-1"])
def test_a_given_search_jacobian_takes_the_polish_step_without_sensitivities(monkeypatch, key):
    """The polish at 1e-10 from a point converged at the search tolerances, with that
    search's Jacobian (accurate to ~1e-7) for its step: no simulation with sensitivities
    at all, the same schedule as with its own Jacobian, and it reaches the target."""
    ex = thesis.example(key)
    system = ex.system()
    near = solve_switching_times(system, ex.x0, ex.target, ex.guess, tol=1e-6, rtol=1e-6)
    assert near.success and near.terminal_jacobian is not None
    jacobians = count_jacobians(monkeypatch)
    own = solve_switching_times(
        system,
        ex.x0,
        ex.target,
        near.schedule,
        rtol=1e-10,
        options=GaussNewtonOptions(final_jacobian=False),
    )
    assert jacobians[0] == 1
    jacobians[0] = 0
    given = solve_switching_times(
        system,
        ex.x0,
        ex.target,
        near.schedule,
        rtol=1e-10,
        options=GaussNewtonOptions(final_jacobian=False, jacobian=near.terminal_jacobian),
    )
    assert jacobians[0] == 0
    assert own.success and given.success and given.terminal_jacobian is None
    np.testing.assert_allclose(given.schedule.to_vector(), own.schedule.to_vector(), atol=1e-12)
    np.testing.assert_allclose(
        resimulate(system, ex.x0, given.schedule), ex.target, rtol=0, atol=1e-8
    )


def test_step_memory_spares_the_rejected_full_steps_far_from_the_target():
    """Ex. 5.1a-2's guess is far from the target: two iterations in a row reject the
    full step and take half of it. With step_memory the second starts at half the
    step, sparing its rejected trial (a simulation with sensitivities) and the
    Jacobian simulation at the shortened point; both reach the target."""
    ex = thesis.example("5.1a-2")
    system = ex.system()
    plain = solve_switching_times(system, ex.x0, ex.target, ex.guess)
    remembered = solve_switching_times(
        system, ex.x0, ex.target, ex.guess, options=GaussNewtonOptions(step_memory=True)
    )
    assert plain.success and remembered.success
    assert remembered.simulations <= plain.simulations - 2
    for result in (plain, remembered):
        np.testing.assert_allclose(
            resimulate(system, ex.x0, result.schedule), ex.target, rtol=0, atol=1e-8
        )


def test_ex_5_4a_second_guess_reproduces_the_thesis():
    ex = thesis.example("5.4a-2")
    result = solve_switching_times(ex.system(), ex.x0, ex.target, ex.guess)
    np.testing.assert_allclose(result.schedule.to_vector(), ex.thesis_T, atol=6e-4)


def test_ex_5_4b_thesis_structure_cannot_reach_the_goal():
    """The thesis's printed 5.4b schedule misses the goal by 2.4 rad/s; its structure
    has a constrained stationary point, which is reported, not passed off as a plan."""
    ex = thesis.example("5.4b")
    system = ex.system()
    printed = ex.guess.with_vector(ex.thesis_T)
    assert np.linalg.norm(resimulate(system, ex.x0, printed) - ex.target) > 1.0
    result = solve_switching_times(system, ex.x0, ex.target, ex.guess)
    assert not result.success
    assert result.status in ("stationary", "stalled")
    assert "switches" in result.message or "reduces" in result.message


def test_too_few_switches_is_a_clear_failure():
    ex = thesis.example("2.1b")
    result = solve_switching_times(ex.system(), ex.x0, ex.target, Schedule([-1], [[]], 2.0))
    assert not result.success
    assert result.status == "stationary"
    assert "add switches" in result.message


def test_iteration_limit_is_reported():
    ex = thesis.example("2.1b")
    result = solve_switching_times(ex.system(), ex.x0, ex.target, ex.guess, maxiter=2)
    assert (result.success, result.status) == (False, "iteration_limit")


def test_bad_input():
    ex = thesis.example("2.1b")
    system = ex.system()
    with pytest.raises(InvalidInputError, match="choose one of"):
        solve_switching_times(system, ex.x0, ex.target, ex.guess, method="newton")
    with pytest.raises(InvalidInputError, match="lagbang.Schedule"):
        solve_switching_times(system, ex.x0, ex.target, [1.0, 2.0])
    with pytest.raises(InvalidInputError, match="target: expected 2 values"):
        solve_switching_times(system, ex.x0, [0, 0, 0], ex.guess)
    with pytest.raises(InvalidInputError, match="tol: must be a finite number > 0"):
        solve_switching_times(system, ex.x0, ex.target, ex.guess, tol=-1.0)
    with pytest.raises(InvalidInputError, match="x0"):
        solve_switching_times(system, [np.nan, 0], ex.target, ex.guess)
    with pytest.raises(
        InvalidInputError, match=r"options.jacobian: must be a finite array of shape \(2, 2\)"
    ):
        solve_switching_times(
            system,
            ex.x0,
            ex.target,
            ex.guess,
            options=GaussNewtonOptions(jacobian=np.zeros((2, 3))),
        )
    with pytest.raises(InvalidInputError, match="options.jacobian: must be a finite"):
        nan = GaussNewtonOptions(jacobian=np.full((2, 2), np.nan))
        solve_switching_times(system, ex.x0, ex.target, ex.guess, options=nan)
    with pytest.raises(InvalidInputError, match="options.active_tol: must be a finite"):
        negative = ProjectionOptions(active_tol=-1.0)
        solve_switching_times(system, ex.x0, ex.target, ex.guess, method="seed", options=negative)


@pytest.mark.parametrize(
    ("method", "options", "expected"),
    [
        ("seed", GaussNewtonOptions(step_memory=True), "ProjectionOptions"),
        ("steepest", GaussNewtonOptions(), "ProjectionOptions"),
        ("gauss-newton", ProjectionOptions(), "GaussNewtonOptions"),
        ("gauss-newton", {"step_memory": True}, "GaussNewtonOptions"),
    ],
)
def test_options_of_another_method_are_refused(method, options, expected):
    ex = thesis.example("2.1b")
    with pytest.raises(
        InvalidInputError, match=f"options: method='{method}' takes lagbang.{expected}"
    ):
        solve_switching_times(
            ex.system(), ex.x0, ex.target, ex.guess, method=method, options=options
        )


def finite_escape(bound: float) -> ControlAffineSystem:
    """x' = x^2 + u, |u| <= bound: solutions escape to infinity in finite time."""
    return ControlAffineSystem(
        lambda x: np.array([x[0] ** 2]),
        lambda x: np.array([[1.0]]),
        [-bound],
        [bound],
        drift_jacobian=lambda x: np.array([[2.0 * x[0]]]),
        input_jacobian=lambda x: np.zeros((1, 1, 1)),
    )


def test_a_start_whose_simulation_diverges_is_a_status_not_an_exception():
    """x' = x^2 + u blows up before t = 1.5 from x = 1: no simulation, a clear failure."""
    system = finite_escape(0.1)
    result = solve_switching_times(system, [1.0], [0.0], Schedule([1], [[1.0]], 1.5))
    assert not result.success
    assert result.status == "stalled"
    assert "diverge" in result.message
    # with a given Jacobian the start is simulated state only, diverges (inf), and is
    # simulated again with sensitivities: the same failure
    given = solve_switching_times(
        system,
        [1.0],
        [0.0],
        Schedule([1], [[1.0]], 1.5),
        options=GaussNewtonOptions(jacobian=np.ones((1, 2))),
    )
    assert (given.status, given.message) == (result.status, result.message)


def test_a_state_only_trial_that_diverges_has_an_infinite_residual():
    """Backtracking's state-only trials into a blow-up are rejected, not raised."""
    problem = SwitchingTimeProblem(
        finite_escape(0.1), np.ones(1), np.zeros(1), Schedule([1], [[1.0]], 1.2), np.ones(1)
    )
    assert np.all(np.isfinite(problem.residual(np.array([0.5, 0.9]))))
    assert np.all(np.isinf(problem.residual(np.array([1.0, 1.5]))))
    assert np.isinf(problem.cost(np.array([1.0, 1.5])))
    assert problem.best is not None and np.isfinite(problem.best[2])  # the finite point


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
def test_terminal_jacobian_overflow_is_reported(compiled):
    """Transition matrices whose product leaves floating point (a whirling trial): an
    error, not numpy's overflow warnings, on the compiled and on the numpy assembly."""
    linear = LinearSystem(np.eye(2), np.eye(2), [-1.0, -1.0], [1.0, 1.0])
    system = (
        linear
        if compiled
        else ControlAffineSystem(lambda x: x, lambda x: np.eye(2), linear.lower, linear.upper)
    )
    schedule = Schedule([1, 1], [[0.3, 0.6], []], 1.0)
    arcs = Arcs.of(schedule)
    transitions = np.stack([1e200 * np.eye(2)] * 3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(FloatingPointError, match="overflows"):
            terminal_jacobian(
                system, arcs, np.zeros((4, 2)), transitions, system.control(arcs.signs)
            )


class _Clock:
    """A fake :func:`time.perf_counter` that advances one second per reading."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        self.now += 1.0
        return self.now


def test_time_budget_stops_before_the_next_simulation_with_the_best_point(monkeypatch):
    """max_time is read before every simulation: with a clock ticking one second per
    reading and a 3.5 s budget, the solve runs exactly three simulations, then returns
    'time_limit' with the best schedule it evaluated (not the last one)."""
    import lagbang.optimize._problem as problem_module
    import lagbang.optimize.solve as solve_module

    ex = thesis.example("3.1-2")  # chattering guess: many iterations to go
    system = ex.system()
    full = solve_switching_times(system, ex.x0, ex.target, ex.guess)
    assert full.success and full.simulations > 3
    clock = _Clock()
    monkeypatch.setattr(problem_module.time, "perf_counter", clock)
    assert solve_module.time is problem_module.time  # one clock for the start and the checks
    result = solve_switching_times(system, ex.x0, ex.target, ex.guess, max_time=3.5)
    assert (result.success, result.status, result.simulations) == (False, "time_limit", 3)
    assert "max_time=3.5 s after 3 simulations" in result.message
    monkeypatch.undo()
    reached = [
        np.linalg.norm(resimulate(system, ex.x0, s) - ex.target)
        for s in (
            ex.guess,
            result.schedule,
        )
    ]
    assert reached[1] < reached[0]  # the best of the three, better than the guess
    np.testing.assert_allclose(
        result.terminal_error, resimulate(system, ex.x0, result.schedule) - ex.target, atol=1e-9
    )


def test_zero_time_budget_returns_the_guess_without_simulating():
    ex = thesis.example("2.1b")
    result = solve_switching_times(ex.system(), ex.x0, ex.target, ex.guess, max_time=0.0)
    assert (result.status, result.simulations, result.iterations) == ("time_limit", 0, 0)
    np.testing.assert_array_equal(result.schedule.to_vector(), ex.guess.to_vector())
    assert np.all(np.isinf(result.terminal_error))


@pytest.mark.parametrize("budget", [-1.0, np.nan, np.inf])
def test_time_budget_must_be_a_finite_duration(budget):
    ex = thesis.example("2.1b")
    with pytest.raises(InvalidInputError, match="max_time: must be a finite number >= 0 s"):
        solve_switching_times(ex.system(), ex.x0, ex.target, ex.guess, max_time=budget)


def test_a_full_step_into_a_blow_up_is_rejected_and_shortened():
    """x' = x^2 + u, u = +1 from x = 0 is tan(t), which escapes at pi/2: reaching x = 20
    takes atan(20) s. From t_f = 0.2 Gauss-Newton doubles t_f per step (MAX_STEP) until a
    full step lands past the escape time (0.8 -> 1.6 s); that trial diverges, is
    rejected, and a shorter step is taken."""
    system = finite_escape(1.0)
    diverged = []
    propagate_arcs = system.propagate_arcs

    def recording(*args, **kwargs):
        try:
            return propagate_arcs(*args, **kwargs)
        except FloatingPointError:
            diverged.append(args[2].sum())  # the trial's t_f
            raise

    system.propagate_arcs = recording
    result = solve_switching_times(system, [0.0], [20.0], Schedule([1], [[]], 0.2))
    assert result.success, result.message
    assert diverged and min(diverged) > np.pi / 2
    assert result.schedule.final_time == pytest.approx(np.arctan(20.0), abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_gauss_newton_subproblem_is_the_constrained_least_squares_minimum(seed):
    """min |E d - f| s.t. G d >= h against scipy.optimize.minimize (SLSQP), with the
    constraints loose (the unconstrained minimiser) and binding (the reduction)."""
    rng = np.random.default_rng(seed)
    E, f = rng.standard_normal((6, 3)), rng.standard_normal(6)
    G = rng.standard_normal((4, 3))
    free = np.linalg.lstsq(E, f, rcond=None)[0]
    # even seeds: every constraint slack at the free minimiser; odd: two of them violated
    h = G @ free - (1.0 if seed % 2 == 0 else np.array([1.0, -0.5, 1.0, -0.3]))
    d = constrained_least_squares(E, f, G, h)
    reference = minimize(
        lambda x: 0.5 * np.sum((E @ x - f) ** 2),
        np.zeros(3),
        jac=lambda x: E.T @ (E @ x - f),
        constraints=[{"type": "ineq", "fun": lambda x: G @ x - h, "jac": lambda x: G}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert reference.success
    assert np.all(G @ d >= h - 1e-10)
    np.testing.assert_allclose(d, reference.x, atol=1e-7)
    if seed % 2 == 0:
        np.testing.assert_allclose(d, free, atol=1e-12)
    else:
        assert np.min(G @ d - h) < 1e-9  # a constraint binds


def test_problem_clips_round_off_and_keeps_arcs_per_switch_order():
    """feasible() clips each control's times into [0, t_f] and orders them, leaving a
    feasible T bit-identical; the arcs reused for a known switch order equal fresh ones."""
    system = thesis.r_theta()
    template = Schedule([1, -1], [[0.2, 0.5, 0.9], [0.3, 0.6]], 1.0)
    problem = SwitchingTimeProblem(system, np.ones(4), np.zeros(4), template, np.ones(4))
    T = np.array([-1e-17, 0.5, 0.5 - 1e-16, 0.3, 1.0 + 1e-16, 1.0])
    np.testing.assert_array_equal(problem.feasible(T), [0.0, 0.5, 0.5, 0.3, 1.0, 1.0])
    inside = template.to_vector()
    assert problem.feasible(inside).tobytes() == inside.tobytes()
    for T in (inside, inside + [0.15, 0, 0, 0, 0, 0], [0.4, 0.45, 0.7, 0.1, 0.8, 1.0], inside):
        T = np.asarray(T, dtype=float)
        (arcs, controls), fresh = (
            problem._arcs(T),
            Arcs.of_vector(template.initial, problem._controls, T),
        )
        for name in ("nodes", "signs", "switch_node", "switch_control"):
            np.testing.assert_array_equal(getattr(arcs, name), getattr(fresh, name))
        np.testing.assert_array_equal(controls, system.control(fresh.signs))
    assert len(problem._orders) == 3


class _Square:
    """r(T) = t^2 - 4 for T = (t,), 0 < t: Gauss-Newton's linearisation is exact up to
    the step squared, so from t = 2.001 it predicts convergence that the step misses
    (r = d^2 ~ 6e-8 against tol 1e-9)."""

    normals = np.array([[-1.0]])
    offsets = np.array([-1e-9])
    target = np.zeros(1)

    def __init__(self) -> None:
        self.calls: list[str] = []

    def feasible(self, T):
        return np.maximum(np.asarray(T, dtype=float), 1e-9)

    def residual(self, T):
        self.calls.append("state")
        return np.array([T[0] ** 2 - 4.0])

    def residual_and_jacobian(self, T):
        self.calls.append("jacobian")
        return np.array([T[0] ** 2 - 4.0]), np.array([[2.0 * T[0]]])


def test_a_state_only_confirmation_that_misses_takes_the_step_and_goes_on():
    """Without final_jacobian, a full step predicted to converge is simulated state only;
    where it still misses tol (but decreases the cost) it is taken, its Jacobian is
    simulated, and the next step, predicted again, converges state only."""
    from lagbang.optimize._gauss_newton import solve_gauss_newton

    problem = _Square()
    outcome = solve_gauss_newton(problem, np.array([2.001]), 1e-9, 1e-14, 20, False)
    assert outcome.status == "converged" and outcome.jacobian is None
    assert abs(outcome.T[0] - 2.0) <= 1e-12 and outcome.iterations == 2
    # the start, the confirmation that misses, the Jacobian there, the one that converges
    assert problem.calls == ["jacobian", "state", "jacobian", "state"]


# -- issue 23: refused options ------------------------------------------------------------
@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"rtol": np.nan}, "rtol: must be a finite number > 0"),
        ({"atol": -1.0}, "atol: must be a finite number > 0"),
        ({"maxiter": 0}, "maxiter: must be an integer >= 1"),
        ({"max_time": "5"}, "max_time: must be a finite number >= 0 s, got '5'"),
    ],
)
def test_solve_refuses_bad_options(options, match):
    ex = thesis.example("2.1b")
    with pytest.raises(InvalidInputError, match=match):
        solve_switching_times(ex.system(), ex.x0, ex.target, ex.guess, **options)


def test_solve_refuses_a_guess_of_zero_duration():
    ex = thesis.example("2.1b")
    with pytest.raises(InvalidInputError, match="guess: has final_time 0 s"):
        solve_switching_times(ex.system(), ex.x0, ex.target, Schedule([1], [[]], 0.0))
