"""lagbang.symbolic: exact generated derivatives, the run-time path against the committed
thesis systems and a URDF, the cache and the fallbacks, bad input; and the plain-Python
path's bounds."""

from __future__ import annotations

import os
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import sympy
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

from lagbang import Robot, solve_switching_times, thesis
from lagbang.exceptions import CompilationError, PerformanceWarning, SymbolicModelError
from lagbang.symbolic import SymbolicSystem, _compiler, examples, from_lagrange, from_sympy
from lagbang.symbolic._numpy import LambdifiedSystem

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
#: The cart-pole of robots/cart_pole.urdf: cart mass [kg], pole mass [kg], pole centre of
#: mass [m] and inertia about it [kg m^2], gravity [m/s^2].
CART_POLE = {"M": 1.0, "m": 0.25, "l": 0.5, "I": 0.02, "g": 9.81}

SYMBOLIC = {
    "r-theta (5.4)": (examples.r_theta, thesis.r_theta),
    "satellite (5.5)": (examples.satellite, thesis.satellite),
    "double pendulum (5.6)": (examples.double_pendulum, thesis.double_pendulum),
}


@pytest.fixture(scope="module", autouse=True)
def private_cache(tmp_path_factory):
    """Libraries compiled into a folder of this test run (LAGBANG_CACHE_DIR)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("LAGBANG_CACHE_DIR", str(tmp_path_factory.mktemp("symbolic-cache")))
        yield


@pytest.fixture(scope="module")
def built():
    """Each symbolic system once per backend (the pendulum's algebra takes seconds)."""
    return {
        (key, backend): symbolic(backend=backend)
        for key, (symbolic, _) in SYMBOLIC.items()
        for backend in ("c", "numpy")
    }


def states(system, count=3, seed=2):
    """Random states (r > 0.5 for r-theta) and controls inside the bounds."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        x = rng.uniform(-1.0, 1.0, system.n_states)
        x[0] = abs(x[0]) + 0.5
        yield x, rng.uniform(system.lower, system.upper)


def five_point(func, x, h=1e-3):
    """d func/dx by the fourth-order central stencil (error ~h^4, no code shared with
    lagbang): shape (*out, n)."""
    columns = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        columns.append(
            (-func(x + 2 * e) + 8 * func(x + e) - 8 * func(x - e) + func(x - 2 * e)) / (12 * h)
        )
    return np.stack(columns, axis=-1)


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("key", SYMBOLIC)
def test_generated_jacobians_equal_finite_differences(built, key, backend):
    system = built[key, backend]
    for x, u in states(system):
        jacobian = five_point(lambda y, u=u: system.dynamics(y, u), x)
        scale = max(1.0, np.abs(jacobian).max())
        np.testing.assert_allclose(system.state_jacobian(x, u), jacobian, atol=1e-8 * scale)
        np.testing.assert_allclose(
            system.dynamics_and_jacobian(x, u)[1], jacobian, atol=1e-8 * scale
        )
        dF = five_point(system.input_matrix, x)
        scale = max(1.0, np.abs(dF).max())
        np.testing.assert_allclose(system.input_jacobian(x), dF, atol=1e-8 * scale)
        np.testing.assert_allclose(
            system.drift_jacobian(x), five_point(system.drift, x), atol=1e-8 * scale
        )


@pytest.mark.parametrize("key", SYMBOLIC)
def test_run_time_systems_equal_the_committed_ones(built, key):
    """Eqs. (5.4)-(5.5) as rates and eq. (5.6) from its Lagrangian (LUsolve, derivatives by
    differentiation), against src/thesis/ (eq. 5.6 simplified, M^-1 by the adjugate,
    eq. 4.12's derivatives)."""
    system, closed = built[key, "c"], SYMBOLIC[key][1]()
    assert isinstance(system, SymbolicSystem)
    assert isinstance(built[key, "numpy"], LambdifiedSystem)
    for x, u in states(system):
        for a, b in (
            (system.dynamics(x, u), closed.dynamics(x, u)),
            (system.state_jacobian(x, u), closed.state_jacobian(x, u)),
            (system.input_matrix(x), closed.input_matrix(x)),
            (system.input_jacobian(x), closed.input_jacobian(x)),
            (built[key, "numpy"].dynamics(x, u), closed.dynamics(x, u)),
        ):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(b).max()))
        ends = system.propagate(x, u, 0.3, True), closed.propagate(x, u, 0.3, True)
        np.testing.assert_allclose(ends[0][0], ends[1][0], rtol=0, atol=1e-10)
        np.testing.assert_allclose(ends[0][1], ends[1][1], rtol=0, atol=1e-9)


@pytest.mark.parametrize("key", ["5.2", "5.4a-1", "5.4a-2", "5.4b"])
def test_thesis_rows_through_the_run_time_path_give_the_committed_schedules(built, key):
    example = thesis.example(key)
    gravity = 0.0 if key == "5.4b" else 9.81
    factory = thesis.double_pendulum if key.startswith("5.4") else thesis.r_theta
    if key.startswith("5.4"):
        symbolic = (
            built["double pendulum (5.6)", "c"] if gravity else examples.double_pendulum(0.0)
        )
    else:
        symbolic = built["r-theta (5.4)", "c"]
    closed = factory(gravity) if key.startswith("5.4") else factory()
    by_symbolic = solve_switching_times(symbolic, example.x0, example.target, example.guess)
    by_closed = solve_switching_times(closed, example.x0, example.target, example.guess)
    assert by_symbolic.status == by_closed.status
    assert by_symbolic.iterations == by_closed.iterations
    np.testing.assert_allclose(
        by_symbolic.schedule.to_vector(), by_closed.schedule.to_vector(), atol=1e-8
    )


def cart_pole_lagrangian():
    """The cart-pole's Lagrangian: cart position x [m], pole angle theta [rad] from upright."""
    x, theta = dynamicsymbols("x theta")
    t = dynamicsymbols._t
    M, m, arm, inertia, g = sympy.symbols("M m l I g", positive=True)
    xd, thetad = x.diff(t), theta.diff(t)
    kinetic = (M + m) * xd**2 / 2 + m * arm * xd * thetad * sympy.cos(theta)
    kinetic += (m * arm**2 + inertia) * thetad**2 / 2
    potential = m * g * arm * sympy.cos(theta)
    parameters = dict(zip((M, m, arm, inertia, g), CART_POLE.values()))
    return LagrangesMethod(kinetic - potential, [x, theta]), parameters


def test_cart_pole_from_lagranges_method_equals_its_urdf_through_pinocchio():
    method, parameters = cart_pole_lagrangian()
    x, theta = method.q
    symbolic = from_lagrange(method, [x], [-20.0], [20.0], parameters=parameters)
    robot = Robot.from_urdf(ROBOTS / "cart_pole.urdf", actuated=["cart"])
    assert symbolic.state_names == ["x", "theta", "xdot", "thetadot"]
    assert robot.state_names == ["q_cart", "q_pole", "v_cart", "v_pole"]
    np.testing.assert_array_equal(robot.upper, symbolic.upper)
    rng = np.random.default_rng(7)
    for _ in range(5):
        state, u = rng.uniform(-3.0, 3.0, 4), rng.uniform(-20.0, 20.0, 1)
        np.testing.assert_allclose(
            symbolic.dynamics(state, u), robot.dynamics(state, u), rtol=0, atol=1e-10
        )
        np.testing.assert_allclose(
            symbolic.state_jacobian(state, u), robot.state_jacobian(state, u), rtol=0, atol=1e-10
        )


# -- bad input ------------------------------------------------------------------------------
a, b, c, v, w = sympy.symbols("a b c v w")


@pytest.mark.parametrize(
    ("states", "controls", "rates", "match", "offending"),
    [
        ([a, b], [v], [b, c * v], "mentions c, which is neither a state nor a control", c),
        ([a, b], [v], [b, v**2], r"rate 1 \(v\*\*2\) is not affine in the controls", v**2),
        ([a, b], [v], [b, a * sympy.sin(v)], "not affine in the controls", a * sympy.sin(v)),
        ([a, b], [v], [b], "got 1 rates for 2 states", (2, 1)),
        ([a, b], [v], [b, a + v, v], "got 3 rates for 2 states", (2, 3)),
        ([a, a + b], [v], [b, v], "a \\+ b is not a symbol", a + b),
        ([a, b], [a], [b, a], "a is named twice", a),
        ([a, b], [], [b, a], "at least one control", ()),
    ],
)
def test_bad_rates_are_a_typed_error_naming_the_expression(
    states, controls, rates, match, offending
):
    with pytest.raises(SymbolicModelError, match=match) as raised:
        from_sympy(states, controls, rates, [-1.0], [1.0], backend="numpy")
    assert raised.value.offending == offending


def test_a_rate_in_an_undeclared_function_of_time_is_named():
    q, p = dynamicsymbols("q p")
    with pytest.raises(SymbolicModelError, match=r"mentions p\(t\)"):
        from_sympy([q, q.diff()], [v], [q.diff(), p + v], [-1.0], [1.0], backend="numpy")


def test_a_parameter_that_is_not_a_finite_number_is_named():
    for value in ("heavy", np.inf):
        with pytest.raises(SymbolicModelError, match="the value of c") as raised:
            from_sympy([a, b], [v], [b, c * v], [-1.0], [1.0], {c: value}, backend="numpy")
        assert raised.value.offending == c


def test_mismatched_bounds_are_refused():
    with pytest.raises(Exception, match="upper"):
        from_sympy([a, b], [v], [b, v], [-1.0], [1.0, 2.0], backend="numpy")


def test_lagranges_method_with_a_foreign_or_repeated_actuated_coordinate_is_refused():
    method, parameters = cart_pole_lagrangian()
    x, theta = method.q
    phi = dynamicsymbols("phi")
    with pytest.raises(SymbolicModelError, match=r"phi\(t\) is not a coordinate") as raised:
        from_lagrange(method, [phi], [-1.0], [1.0], parameters=parameters)
    assert raised.value.offending == phi
    with pytest.raises(SymbolicModelError, match="named twice"):
        from_lagrange(method, [x, x], [-1, -1], [1, 1], parameters=parameters)
    with pytest.raises(SymbolicModelError, match="LagrangesMethod"):
        from_lagrange(object(), [x], [-1.0], [1.0])
    with pytest.raises(SymbolicModelError, match="mentions I, which is neither"):  # no parameters
        from_lagrange(method, [x], [-1.0], [1.0], backend="numpy")


# -- the cache and the fallbacks -------------------------------------------------------------
def test_a_library_is_compiled_once_and_then_read_from_the_cache():
    rates = [b, -a + 0.123456789 * v]
    first = from_sympy([a, b], [v], rates, [-1.0], [1.0], backend="c")
    assert first.library.parent == Path(os.environ["LAGBANG_CACHE_DIR"])
    stamp = first.library.stat().st_mtime_ns
    second = from_sympy([a, b], [v], rates, [-1.0], [1.0], backend="c")
    assert second.library == first.library and second.library.stat().st_mtime_ns == stamp
    assert not list(first.library.parent.glob(".*.tmp"))  # no partial file left behind
    x_end, _ = second.propagate(np.array([1.0, 0.0]), np.zeros(1), np.pi / 2)
    np.testing.assert_allclose(x_end, [0.0, -1.0], atol=1e-9)  # a = cos t


def test_without_a_compiler_it_warns_once_and_evaluates_by_numpy(monkeypatch):
    monkeypatch.setattr(_compiler, "find_compiler", lambda: None)
    with pytest.warns(PerformanceWarning, match="no C compiler found"):
        system = from_sympy([a, b], [v], [b, v], [-1.0], [1.0])
    assert isinstance(system, LambdifiedSystem)
    with pytest.raises(CompilationError, match="needs a C compiler"):
        from_sympy([a, b], [v], [b, v], [-1.0], [1.0], backend="c")


def test_a_failing_compiler_is_a_typed_error_with_its_output(monkeypatch, tmp_path):
    broken = tmp_path / "broken-cc"
    broken.write_text("#!/bin/sh\necho 'no space for you' >&2\nexit 1\n")
    broken.chmod(0o755)
    monkeypatch.setenv("LAGBANG_CC", str(broken))
    monkeypatch.setenv("LAGBANG_CACHE_DIR", str(tmp_path / "cache"))
    with pytest.raises(CompilationError, match="no space for you"):
        from_sympy([a, b], [v], [b, v], [-1.0], [1.0], backend="c")
    assert not list((tmp_path / "cache").glob("*"))


# -- plain Python callables ------------------------------------------------------------------
def test_a_system_without_jacobians_warns_and_stays_accurate():
    with pytest.warns(PerformanceWarning, match="from_sympy"):
        plain = examples.plain_double_pendulum()
    closed = thesis.double_pendulum()
    for x, u in states(plain):
        np.testing.assert_allclose(
            plain.state_jacobian(x, u), closed.state_jacobian(x, u), rtol=1e-7, atol=1e-7
        )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the Jacobian of the system with them: no warning
        thesis.double_pendulum()


def test_ex_5_4_as_plain_python_converges_to_the_committed_schedule():
    example = thesis.example("5.4a-2")
    plain = solve_switching_times(
        examples.plain_double_pendulum(), example.x0, example.target, example.guess
    )
    closed = solve_switching_times(
        thesis.double_pendulum(), example.x0, example.target, example.guess
    )
    assert plain.success and closed.success
    np.testing.assert_allclose(
        plain.schedule.to_vector(), closed.schedule.to_vector(), rtol=0, atol=1e-7
    )


def test_plain_python_solve_stops_at_its_time_budget():
    """Ex. 5.4a-1 as plain Python takes about ten seconds; with max_time=1 it returns at
    the budget (benchmarks/bench_symbolic.py records by how much it overran; here a
    generous margin for a loaded machine)."""
    example = thesis.example("5.4a-1")
    system = examples.plain_double_pendulum()
    started = time.perf_counter()
    result = solve_switching_times(system, example.x0, example.target, example.guess, max_time=1.0)
    elapsed = time.perf_counter() - started
    assert result.status == "time_limit" and not result.success
    assert elapsed < 1.0 + 1.0
