"""Arcs that hold state bounds: schedules with kinds, closed-loop field, sensitivities,
the search and the certificate (lagbang/bounded/)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import lagbang
from lagbang.bounded import StateBounds, certify_bounded, minimum_time_bounded, velocity_bounds
from lagbang.bounded.flow import ArcField, simulate_bounded
from lagbang.exceptions import InvalidInputError, InvalidScheduleError
from lagbang.schedule import HOLD_UPPER
from lagbang.simulate import Arcs

#: The velocity-limit benchmark's figures: TOPP-RA and the direct transcription.
PEERS = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "velocity_limits.json"
A, VMAX = 2.0, 1.0  # the double integrator's |u| <= A and |v| <= VMAX


def double_integrator() -> lagbang.LinearSystem:
    return lagbang.LinearSystem([[0, 1], [0, 0]], [[0], [1]], lower=[-A], upper=[A])


def di_bounds() -> StateBounds:
    return StateBounds([1], [VMAX], [0])


def test_schedule_kinds_validate_sample_and_round_trip() -> None:
    s = lagbang.Schedule([1], [[1.0, 2.0]], 3.0, kinds=[[1, HOLD_UPPER, -1]])
    assert s.holds
    np.testing.assert_array_equal(s.signs([0.5, 1.5, 2.5]).ravel(), [1, 2, -1])
    assert lagbang.Schedule.from_dict(s.to_dict()) == s
    assert np.isnan(s.controls(1.5, [-1], [1])).all()
    # alternating kinds are a plain bang-bang schedule
    assert lagbang.Schedule([1], [[1.0, 2.0]], 3.0, kinds=[[1, -1, 1]]).kinds is None
    with pytest.raises(InvalidScheduleError, match="consecutive"):
        lagbang.Schedule([1], [[1.0]], 3.0, kinds=[[1, 1]])
    with pytest.raises(InvalidScheduleError, match="arc kinds"):
        lagbang.Schedule([1], [[1.0]], 3.0, kinds=[[1, 2, -1]])


def test_short_arcs_are_dropped_and_neighbours_merged() -> None:
    s = lagbang.Schedule([1], [[1.0, 1.0 + 1e-12, 2.0]], 3.0, kinds=[[1, -1, 2, -1]])
    reduced, removed = s.without_void_switches(1e-9)
    assert removed == 1
    np.testing.assert_array_equal(reduced.arc_kinds(0), [1, 2, -1])


def test_state_bounds_refuse_bad_limits() -> None:
    with pytest.raises(InvalidInputError, match="number > 0"):
        StateBounds([1], [0.0], [0])
    with pytest.raises(InvalidInputError, match="number > 0"):
        StateBounds([1], [np.nan], [0])
    with pytest.raises(InvalidInputError, match="outside its bound"):
        minimum_time_bounded(double_integrator(), [0, 2.0], [1, 0], di_bounds())
    with pytest.raises(InvalidInputError, match="not actuated"):
        velocity_bounds(2, [0], [1.0, 1.0])


def test_holding_torque_is_the_partitioned_inverse_dynamics() -> None:
    """Joint 2 of the double pendulum holds its velocity: the torque is M_21 a_1 + h_2
    with a_1 from row 1 at tau_1 = -350 N·m (crba and nle, not the field's formula)."""
    robot = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
    bounds = velocity_bounds(2, [0, 1], [4.0, 6.0])
    field = ArcField(robot, bounds, np.array([-1, HOLD_UPPER]))
    q, v = np.array([0.3, -0.7]), np.array([1.2, 6.0])
    x = np.concatenate([q, v])
    model, data = robot.model, robot.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nle(model, data, q, v)
    a1 = (-350.0 - h[0]) / M[0, 0]
    np.testing.assert_allclose(field.control(x), [-350.0, M[1, 0] * a1 + h[1]], rtol=1e-10)
    f = field.velocity(x)
    np.testing.assert_allclose(f, [v[0], v[1], a1, 0.0], rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("case", ["double_integrator", "double_pendulum", "saturating_exit"])
def test_terminal_and_junction_jacobians_match_finite_differences(case: str) -> None:
    if case == "double_integrator":
        system, bounds = double_integrator(), di_bounds()
        schedule = lagbang.Schedule([1], [[0.55, 2.9]], 3.57, kinds=[[1, 2, -1]])
        x0 = np.zeros(2)
    elif case == "saturating_exit":  # joint 2 leaves its bound tangentially onto +100 N·m
        system = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
        bounds = velocity_bounds(2, [0, 1], [4.0, 6.0])
        schedule = lagbang.Schedule(
            [-1, 1], [[0.054], [0.08, 0.14, 0.32, 0.455]], 0.462, kinds=[[-1, 1], [1, 2, 1, -1, 1]]
        )
        x0 = np.zeros(4)
    else:  # both joints held at once on one arc
        system = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
        bounds = velocity_bounds(2, [0, 1], [4.0, 6.0])
        schedule = lagbang.Schedule(
            [-1, 1],
            [[0.05, 0.2, 0.3], [0.1, 0.25, 0.35]],
            0.45,
            kinds=[[-1, -2, 1, -1], [1, 2, -1, 1]],
        )
        x0 = np.zeros(4)

    def residual(T: np.ndarray) -> np.ndarray:
        sim = simulate_bounded(
            system, bounds, x0, Arcs.of(schedule.with_vector(T)), False, 1e-12, 1e-14
        )
        return np.concatenate([sim.terminal_state, sim.junction_error])

    T = schedule.to_vector()
    sim = simulate_bounded(system, bounds, x0, Arcs.of(schedule), True, 1e-12, 1e-14)
    assert sim.jacobian is not None and sim.junction_jacobian is not None
    J = np.vstack([sim.jacobian, sim.junction_jacobian])
    h = 1e-6
    fd = np.column_stack(
        [(residual(T + h * e) - residual(T - h * e)) / (2 * h) for e in np.eye(T.size)]
    )
    np.testing.assert_allclose(J, fd, atol=1e-7 * max(1.0, abs(fd).max()))


def test_double_integrator_cruises_at_the_bound() -> None:
    """Rest to rest over d >= vmax²/a: accelerate for vmax/a, cruise, decelerate;
    t_f = d/vmax + vmax/a. Costate by hand: lambda_1 = -1/vmax (H = 0 on the
    cruise), lambda_2(t_f) = 1/a (H(t_f) = 0), and the junction multiplier is the
    closed-loop adjoint's jump (t_2 - t_1)/vmax that makes sigma(t_1^-) = 0."""
    d = 3.0
    result = minimum_time_bounded(double_integrator(), [0, 0], [d, 0], di_bounds())
    assert result.status == "certified", result.message
    t1, tf = VMAX / A, d / VMAX + VMAX / A
    np.testing.assert_allclose(result.final_time, tf, atol=1e-9)
    np.testing.assert_array_equal(result.schedule.arc_kinds(0), [1, 2, -1])
    np.testing.assert_allclose(result.schedule.switch_times[0], [t1, tf - t1], atol=1e-9)
    cert = result.certificate
    assert cert is not None and cert.ok
    np.testing.assert_allclose(cert.multipliers, [-1 / VMAX, 1 / A], atol=1e-9)
    np.testing.assert_allclose(cert.junction_multipliers, [(tf - 2 * t1) / VMAX], atol=1e-9)


def test_double_integrator_short_move_never_reaches_the_bound() -> None:
    d = 0.3  # < vmax²/a = 0.5: plain bang-bang, t_f = 2 sqrt(d/a)
    result = minimum_time_bounded(double_integrator(), [0, 0], [d, 0], di_bounds())
    assert result.status == "certified", result.message
    assert not result.schedule.holds
    np.testing.assert_allclose(result.final_time, 2 * np.sqrt(d / A), atol=1e-9)


def test_a_control_that_holds_without_a_bound_is_an_invalid_schedule() -> None:
    system = lagbang.LinearSystem(np.zeros((2, 2)), np.eye(2), lower=[-1, -1], upper=[1, 1])
    bounds = StateBounds([0], [1.0], [0])  # control 1 holds nothing
    with pytest.raises(InvalidScheduleError, match="no state bound names it"):
        ArcField(system, bounds, np.array([1, 3]))


def test_certificate_rejects_a_schedule_that_misses_the_target() -> None:
    d = 3.0
    slow = lagbang.Schedule([1], [[0.5, 3.2]], 3.7, kinds=[[1, 2, -1]])  # cruises too long
    cert = certify_bounded(double_integrator(), di_bounds(), [0, 0], slow, target=[d, 0])
    assert not cert.ok
    assert "target" in cert.failed_checks


def _resimulate(
    robot: lagbang.Robot, vmax: np.ndarray, x0: np.ndarray, schedule: lagbang.Schedule
):
    """Independent closed loop: crba + nle and numpy, SciPy's RK45 (not DOP853)."""
    model, data = robot.model, robot.model.createData()
    n = robot.n_joints
    tau_max = robot.upper

    def torque_and_acceleration(kinds: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q, v = x[:n], x[n:]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = pin.nle(model, data, q, v)
        held = np.abs(kinds) >= 2  # at a bound, or coasting
        free = ~held
        tau = np.where(kinds > 0, tau_max, -tau_max).astype(float)
        a = np.zeros(n)
        a[free] = np.linalg.solve(M[np.ix_(free, free)], tau[free] - h[free])
        tau[held] = M[held] @ a + h[held]
        return tau, a

    nodes = np.unique(np.concatenate([[0.0], *schedule.switch_times, [schedule.final_time]]))
    x, worst_v, worst_tau = x0.copy(), 0.0, 0.0
    for a, b in zip(nodes[:-1], nodes[1:]):
        kinds = schedule.signs(0.5 * (a + b))

        def rhs(_t: float, y: np.ndarray, kinds: np.ndarray = kinds) -> np.ndarray:
            return np.concatenate([y[n:], torque_and_acceleration(kinds, y)[1]])

        sol = solve_ivp(rhs, (a, b), x, "RK45", rtol=1e-11, atol=1e-12, dense_output=True)
        for t in np.linspace(a, b, 50):
            y = sol.sol(t)
            tau, _ = torque_and_acceleration(kinds, y)
            worst_v = max(worst_v, float((abs(y[n:]) / vmax).max()))
            worst_tau = max(worst_tau, float((abs(tau) / tau_max).max()))
        x = sol.y[:, -1]
    return x, worst_v, worst_tau


def _check_against_peers(
    motion: str,
    robot: lagbang.Robot,
    vmax: np.ndarray,
    x0: np.ndarray,
    goal: np.ndarray,
    schedule: lagbang.Schedule,
) -> None:
    """``schedule`` on the benchmark's ``motion`` (benchmarks/velocity_motions.py, its
    committed run): no slower than TOPP-RA's straight path nor than the direct
    transcription + 1e-4 s, and re-simulated independently to the goal inside every
    torque and velocity limit."""
    row = next(r for r in json.loads(PEERS.read_text())["motions"] if r["motion"] == motion)
    assert row["velocity_limits"] == vmax.tolist()
    assert schedule.final_time <= row["toppra"]["final_time"]
    assert schedule.final_time <= row["direct_transcription"]["final_time"] + 1e-4
    x, worst_v, worst_tau = _resimulate(robot, vmax, x0, schedule)
    np.testing.assert_allclose(x, goal, atol=1e-6)
    assert worst_v <= 1 + 1e-6 and worst_tau <= 1 + 1e-6


@pytest.mark.slow
def test_r_theta_with_a_binding_angular_speed_limit() -> None:
    """Ex. 5.2 through its URDF, theta' <= 1 rad/s (the torque-only optimum peaks at
    2.15 rad/s): theta cruises at its limit, r does not limit t_f (its switching
    function vanishes on the cruise, and the certificate says so)."""
    robot = lagbang.Robot.from_urdf("robots/r_theta.urdf", gravity=0)
    vmax = np.array([1.0, np.inf])
    x0, goal = np.array([0, 1.0, 0, 0]), np.array([np.pi / 2, 1.0, 0, 0])
    result = minimum_time_bounded(robot, x0, goal, velocity_bounds(2, [0, 1], vmax))
    assert result.status == "certified", result.message
    np.testing.assert_array_equal(result.schedule.arc_kinds(0), [1, 2, -1])
    assert result.certificate is not None and result.certificate.singular_controls == (1,)
    assert result.final_time > 1.964415  # slower than the torque-only optimum
    x, worst_v, worst_tau = _resimulate(robot, vmax, x0, result.schedule)
    np.testing.assert_allclose(x, goal, atol=1e-6)
    assert worst_v <= 1 + 1e-6 and worst_tau <= 1 + 1e-6


@pytest.mark.slow
def test_r_theta_pulls_its_radius_in_while_theta_accelerates() -> None:
    """Ex. 5.2 with theta' <= 1 rad/s and r' <= 0.3 m/s (``r_theta-5.2`` of the
    benchmark): r coasting is no extremal (its switching function does not vanish),
    the reshaped coast pulls r in at its speed limit while theta accelerates and
    pushes it out while theta brakes, as the direct transcription does."""
    robot = lagbang.Robot.from_urdf("robots/r_theta.urdf", gravity=0)
    vmax = np.array([1.0, 0.3])
    x0, goal = np.array([0, 1.0, 0, 0]), np.array([np.pi / 2, 1.0, 0, 0])
    result = minimum_time_bounded(robot, x0, goal, velocity_bounds(2, [0, 1], vmax))
    assert result.status == "certified", result.message
    np.testing.assert_array_equal(result.schedule.arc_kinds(0), [1, 2, -1])
    np.testing.assert_array_equal(result.schedule.arc_kinds(1), [-1, -2, 1, 2, -1])
    _check_against_peers("r_theta-5.2", robot, vmax, x0, goal, result.schedule)


def test_double_pendulum_rides_and_leaves_its_velocity_bound() -> None:
    """Ex. 5.4's arm rest to rest to (-60 deg, 120 deg) with |v| <= (4, 6) rad/s (the
    torque-only optimum peaks at 3.2 and 6.1 rad/s): joint 2 rides +6 rad/s until its
    holding torque reaches +100 N·m, then stays there (a tangential exit)."""
    robot = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
    vmax = np.array([4.0, 6.0])
    x0, goal = np.zeros(4), np.array([-np.pi / 3, 2 * np.pi / 3, 0, 0])
    result = minimum_time_bounded(robot, x0, goal, velocity_bounds(2, [0, 1], vmax))
    assert result.status == "certified", result.message
    np.testing.assert_array_equal(result.schedule.arc_kinds(1), [1, 2, 1, -1, 1])
    assert result.final_time > 0.4599741  # the torque-only optimum
    # the peers on the same motion (benchmarks/bench_velocity_limits.py, committed run)
    _check_against_peers("pendulum-5.4-elbow", robot, vmax, x0, goal, result.schedule)


def test_a_bound_entered_as_another_joint_switches_is_certified() -> None:
    """Ex. 5.4's arm with |v| <= (2.5, 4) rad/s (``pendulum-5.4``) from a guess near
    the direct transcription's structure: joint 2 enters +4 rad/s the instant joint 1
    leaves -350 N·m (an arc on which holding joint 2 while joint 1 is still at -350 N·m
    would take -139 N·m: the solve leaves them nanoseconds apart, in that order, or
    makes them one instant). Certified, below the transcription's t_f (N = 100)."""
    robot = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
    vmax = np.array([2.5, 4.0])
    x0, goal = np.zeros(4), np.array([-np.pi / 3, 2 * np.pi / 3, 0, 0])
    guess = lagbang.Schedule(
        [-1, 1], [[0.04, 0.49], [0.045, 0.49]], 0.5924, kinds=[[-1, 3, 1], [1, 2, -1]]
    )
    bounds = velocity_bounds(2, [0, 1], vmax)
    result = minimum_time_bounded(robot, x0, goal, bounds, guess=guess)
    assert result.status == "certified", result.message
    switches = result.schedule.switch_times
    assert 0.0 <= switches[1][0] - switches[0][0] < 1e-7
    _check_against_peers("pendulum-5.4", robot, vmax, x0, goal, result.schedule)


def test_a_bound_entered_as_another_joint_switches_is_found_from_no_guess() -> None:
    """``pendulum-5.4`` from no guess: the synchronised start goes first (joint 2's
    bang-bang peak in its model, sqrt(d a), is 2.43 times its limit, joint 1's 2.15),
    and is repaired to a certified extremal below the transcription's t_f."""
    robot = lagbang.Robot.from_urdf("robots/double_pendulum.urdf")
    vmax = np.array([2.5, 4.0])
    x0, goal = np.zeros(4), np.array([-np.pi / 3, 2 * np.pi / 3, 0, 0])
    result = minimum_time_bounded(robot, x0, goal, velocity_bounds(2, [0, 1], vmax))
    assert result.status == "certified", result.message
    np.testing.assert_array_equal(result.schedule.arc_kinds(1), [1, 2, -1])
    _check_against_peers("pendulum-5.4", robot, vmax, x0, goal, result.schedule)


def test_held_arcs_stop_at_a_spent_time_budget() -> None:
    """The closed-loop arcs are integrated by solve_ivp in Python: under a spent budget
    the sampling and the certificate raise OutOfTime instead of running (issue 23)."""
    from lagbang._budget import time_budget
    from lagbang.bounded.sampling import sample_bounded
    from lagbang.exceptions import OutOfTime

    schedule = lagbang.Schedule([1], [[0.5, 1.0]], 1.5, kinds=[[1, HOLD_UPPER, -1]])
    x0 = np.zeros(2)
    states, _ = sample_bounded(double_integrator(), di_bounds(), x0, schedule, [0.25, 0.75])
    np.testing.assert_allclose(states[1], [0.5, VMAX], atol=1e-8)  # v held at VMAX
    with pytest.raises(OutOfTime), time_budget(0.0):
        sample_bounded(double_integrator(), di_bounds(), x0, schedule, [0.25, 0.75])
    with pytest.raises(OutOfTime), time_budget(0.0):
        certify_bounded(double_integrator(), di_bounds(), x0, schedule)


def test_compiled_held_arcs_agree_with_the_python_field() -> None:
    """A NaN torque in the robot's compiled arcs holds that joint (src/flow.cpp,
    held_rhs): state and transition matrix as the Python closed-loop field gives them."""
    robot = lagbang.Robot.from_example_robot_data("ur5")
    bounds = velocity_bounds(6, range(6), robot.velocity_limit)
    kinds = np.array([1, 2, -1, 3, 1, -2])
    field = ArcField(robot, bounds, kinds)
    assert field.compiled is not None
    x = np.concatenate([[0.1, -0.8, 0.9, -0.3, 0.4, 0.2], [0.5, 3.15, -1.0, 0.7, 2.0, -3.2]])
    compiled = field.propagate(x, 0.05, True, 1e-12, 1e-14)
    field.compiled = None  # the Python closed-loop field, SciPy's DOP853
    python = field.propagate(x, 0.05, True, 1e-12, 1e-14)
    np.testing.assert_allclose(compiled[0], python[0], atol=1e-9)
    np.testing.assert_allclose(compiled[1], python[1], atol=1e-8)
    np.testing.assert_allclose(compiled[0][[7, 9, 11]], x[[7, 9, 11]], atol=1e-12)


def test_a_guess_with_held_arcs_is_solved_from_where_it_is() -> None:
    guess = lagbang.Schedule([1], [[0.4, 3.3]], 3.8, kinds=[[1, 2, -1]])  # off the optimum
    result = minimum_time_bounded(double_integrator(), [0, 0], [3.0, 0], di_bounds(), guess)
    assert result.status == "certified", result.message
    np.testing.assert_allclose(result.final_time, 3.0 / VMAX + VMAX / A, atol=1e-9)
