r"""The thesis systems in CasADi, and a direct free-final-time transcription of them.

The baseline for ``bench_minimum_time.py`` and the peer of
``tests/test_optimality_peers.py``: the same minimum-time problems as
:mod:`lagbang.thesis`, solved the textbook way -- multiple shooting with
``N`` intervals of piecewise-constant controls inside the box bounds, one RK4
step (or ``substeps``) per interval, and IPOPT minimising :math:`t_f`:

.. math::

    \min_{t_f, X_0..X_N, U_0..U_{N-1}} t_f \quad\text{s.t.}\quad
    X_0 = x_0,\; X_{k+1} = \mathrm{RK4}(X_k, U_k, t_f/N),\; X_N = x_d,\;
    u^- \le U_k \le u^+.

Pinocchio's CasADi bindings (``pinocchio.casadi``) are not part of the PyPI
``pin`` 4.1 wheel, so the URDF rows reuse the hand-written eq. (5.4) and
(5.6) models, with the robot's state and control order (the URDFs are those
robots exactly, ``shared/seed/NOTES.md``); ``bench_minimum_time.py`` checks
each model against ``system.dynamics`` before using it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

try:
    import casadi as ca
except ImportError as exc:  # pragma: no cover - exercised only without the extra
    raise ImportError(
        "the minimum-time benchmark compares against CasADi + IPOPT, which is not "
        'installed: install it by `pip install -e ".[bench]"` (or `pip install casadi`)'
    ) from exc

from lagbang import ControlAffineSystem, sample_states
from lagbang.thesis import PENDULUM, SATELLITE_GAIN, SATELLITE_INERTIA, ThesisExample

Vector = NDArray[np.float64]


def rk4(rates: Callable[[ca.SX], ca.SX], y: ca.SX, duration: ca.SX, steps: int) -> ca.SX:
    """``steps`` classical Runge-Kutta steps of ``y' = rates(y)`` over ``duration``, as one
    expression (unrolled)."""
    dt = duration / steps
    for _ in range(steps):
        k1 = rates(y)
        k2 = rates(y + 0.5 * dt * k1)
        k3 = rates(y + 0.5 * dt * k2)
        k4 = rates(y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def shooting_nlp(
    dynamics: ca.Function, n: int, m: int, intervals: int, substeps: int = 1
) -> dict[str, Any]:
    """The free-final-time multiple-shooting NLP: variables ``[t_f, vec(X), vec(U)]`` with
    ``X`` (n, N + 1) and ``U`` (m, N), objective :math:`t_f`, constraints the RK4 defects
    :math:`X_{k+1} - \\mathrm{RK4}(X_k, U_k, t_f/N)` (bounds are the caller's); with
    ``substeps`` M > 1, M RK4 steps of :math:`t_f/(N M)` per interval (the same controls,
    an integration error :math:`M^4` times smaller)."""
    x, u, h = ca.SX.sym("x", n), ca.SX.sym("u", m), ca.SX.sym("h")
    step = ca.Function("rk4", [x, u, h], [rk4(lambda y: dynamics(y, u), x, h, substeps)])
    tf = ca.MX.sym("tf")
    X = ca.MX.sym("X", n, intervals + 1)
    U = ca.MX.sym("U", m, intervals)
    defects = X[:, 1:] - step.map(intervals)(X[:, :intervals], U, tf / intervals)
    return {"x": ca.vertcat(tf, ca.vec(X), ca.vec(U)), "f": tf, "g": ca.vec(defects)}


@dataclass(frozen=True)
class CasadiModel:
    """Symbolic dynamics :math:`\\dot x = f(x, u)` with box-bounded controls.

    Attributes
    ----------
    name : str
    dynamics : casadi.Function
        ``(x (n,), u (m,)) -> xdot (n,)``.
    lower, upper : ndarray, shape (m,)
        Control bounds.
    """

    name: str
    dynamics: ca.Function
    lower: Vector
    upper: Vector

    @property
    def n_states(self) -> int:
        return int(self.dynamics.size1_in(0))

    @property
    def n_controls(self) -> int:
        return int(self.dynamics.size1_in(1))


def _model(
    name: str,
    n: int,
    m: int,
    rhs: Callable[[ca.SX, ca.SX], list[ca.SX]],
    bound: list[float],
) -> CasadiModel:
    x, u = ca.SX.sym("x", n), ca.SX.sym("u", m)
    f = ca.Function(name, [x, u], [ca.vertcat(*rhs(x, u))], ["x", "u"], ["xdot"])
    upper = np.asarray(bound, dtype=float)
    return CasadiModel(name, f, -upper, upper)


def double_integrator() -> CasadiModel:
    """Eq. (2.21): ``x = [x1, x2]``, :math:`\\ddot x_1 = u`, :math:`|u| \\le 1`."""
    return _model("double_integrator", 2, 1, lambda x, u: [x[1], u[0]], [1.0])


def harmonic_oscillator() -> CasadiModel:
    """Eq. (5.1): :math:`\\ddot y + y = u`, :math:`|u| \\le 1`."""
    return _model("harmonic_oscillator", 2, 1, lambda x, u: [x[1], -x[0] + u[0]], [1.0])


def r_theta() -> CasadiModel:
    """Eq. (5.4): ``x = [r, rdot, theta, thetadot]``, :math:`|u_i| \\le 1`."""

    def rhs(x: ca.SX, u: ca.SX) -> list[ca.SX]:
        r, rd, td = x[0], x[1], x[3]
        return [rd, r * td**2 + u[0], td, -2.0 * rd * td / r + u[1] / r**2]

    return _model("r_theta", 4, 2, rhs, [1.0, 1.0])


def satellite() -> CasadiModel:
    """Eq. (5.5): three attitude angles and three body rates, :math:`|u_i| \\le 1`."""
    I4, I5, I6 = (float(v) for v in SATELLITE_INERTIA)
    gain = [float(v) for v in SATELLITE_GAIN]

    def rhs(x: ca.SX, u: ca.SX) -> list[ca.SX]:
        s1, c1, s2, c2 = ca.sin(x[0]), ca.cos(x[0]), ca.sin(x[1]), ca.cos(x[1])
        w = s1 * x[4] + c1 * x[5]
        return [
            x[3] + s2 * w / c2,
            c1 * x[4] - s1 * x[5],
            w / c2,
            I4 * x[4] * x[5] + gain[0] * u[0],
            I5 * x[3] * x[5] + gain[1] * u[1],
            I6 * x[3] * x[4] + gain[2] * u[2],
        ]

    return _model("satellite", 6, 3, rhs, [1.0, 1.0, 1.0])


def double_pendulum(gravity: float = 9.81) -> CasadiModel:
    """Eq. (5.6) with H on the left (NOTES.md): :math:`M \\ddot q + H = u`.

    ``x = [q1, q1dot, q2, q2dot]``, :math:`|u_1| \\le 350`, :math:`|u_2| \\le 100` N·m.
    """
    l1, l2, m1, m2, I1, I2 = (PENDULUM[k] for k in ("l1", "l2", "m1", "m2", "I1", "I2"))

    def rhs(x: ca.SX, u: ca.SX) -> list[ca.SX]:
        q1, v1, q2, v2 = x[0], x[1], x[2], x[3]
        c1, c2, s2, c12 = ca.cos(q1), ca.cos(q2), ca.sin(q2), ca.cos(q1 + q2)
        m11 = I1 + I2 + 0.25 * (m1 * l1**2 + m2 * l2**2) + m2 * l1**2 + m2 * l1 * l2 * c2
        m12 = I2 + 0.25 * m2 * l2**2 + 0.5 * m2 * l1 * l2 * c2
        m22 = I2 + 0.25 * m2 * l2**2
        h1 = (
            -m2 * l1 * l2 * s2 * (0.5 * v2**2 + v1 * v2)
            + (0.5 * m2 * l2 * c12 + l1 * (0.5 * m1 + m2) * c1) * gravity
        )
        h2 = 0.5 * m2 * l2 * l1 * s2 * v1**2 + 0.5 * m2 * l2 * c12 * gravity
        b1, b2 = u[0] - h1, u[1] - h2
        det = m11 * m22 - m12**2
        return [v1, (m22 * b1 - m12 * b2) / det, v2, (m11 * b2 - m12 * b1) / det]

    name = "double_pendulum" if gravity == 9.81 else f"double_pendulum_g{gravity:g}"
    return _model(name, 4, 2, rhs, [350.0, 100.0])


def reordered(model: CasadiModel, states: list[int], controls: list[int]) -> CasadiModel:
    """``model`` in another state and control order.

    The new state is ``x_new = x_old[states]`` and the new control
    ``u_new = u_old[controls]`` (the convention of ``lagbang.thesis._urdf_rows``).
    """
    n, m = model.n_states, model.n_controls
    x, u = ca.SX.sym("x", n), ca.SX.sym("u", m)
    x_old, u_old = [ca.SX(0)] * n, [ca.SX(0)] * m
    for new, old in enumerate(states):
        x_old[old] = x[new]
    for new, old in enumerate(controls):
        u_old[old] = u[new]
    xdot = model.dynamics(ca.vertcat(*x_old), ca.vertcat(*u_old))
    f = ca.Function(model.name + "_reordered", [x, u], [xdot[states]], ["x", "u"], ["xdot"])
    return CasadiModel(model.name, f, model.lower[controls], model.upper[controls])


#: Model of each ``lagbang.thesis`` example key (URDF rows in the robots' order).
_BASE: dict[str, Callable[[], CasadiModel]] = {
    "2.1": double_integrator,
    "3.1": double_integrator,
    "5.1": harmonic_oscillator,
    "5.2": r_theta,
    "5.3": satellite,
    "5.4a": double_pendulum,
    "5.4b": lambda: double_pendulum(0.0),
}
_URDF_ORDER = {"5.2": ([2, 0, 3, 1], [1, 0]), "5.4": ([0, 2, 1, 3], [0, 1])}


def model_for(key: str) -> CasadiModel:
    """The CasADi model of the thesis example ``key`` (e.g. ``"5.1a-2"``, ``"5.4b-urdf"``)."""
    base = key.removesuffix("-urdf")
    for prefix, factory in sorted(_BASE.items(), key=lambda item: -len(item[0])):
        if base.startswith(prefix):
            model = factory()
            break
    else:
        raise KeyError(f"no CasADi model for example {key!r}; known prefixes: {sorted(_BASE)}")
    if key.endswith("-urdf"):
        states, controls = _URDF_ORDER[base[:3]]
        model = reordered(model, states, controls)
    return model


def model_check(
    model: CasadiModel, system: ControlAffineSystem, x0: Vector, samples: int = 20
) -> float:
    """Largest difference between the CasADi model and ``system.dynamics`` at ``samples``
    random states within 0.3 (normal) of ``x0`` and random controls inside the bounds."""
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(samples):
        x = x0 + 0.3 * rng.standard_normal(system.n_states)
        u = rng.uniform(system.lower, system.upper)
        fx = np.asarray(model.dynamics(x, u)).ravel()
        worst = max(worst, float(np.abs(fx - system.dynamics(x, u)).max()))
    return worst


def guess_trajectory(
    system: ControlAffineSystem, ex: ThesisExample, intervals: int
) -> tuple[Vector, Vector]:
    """States ``(N + 1, n)`` and controls ``(N, m)`` of the thesis guess on a grid of
    ``intervals`` equal intervals over its ``t_f``: IPOPT's start from the guess."""
    t = np.linspace(0.0, ex.guess.final_time, intervals + 1)
    states = sample_states(system, ex.x0, ex.guess, t)
    controls = ex.guess.controls(0.5 * (t[1:] + t[:-1]), system.lower, system.upper)
    return states, controls


@dataclass(frozen=True)
class DirectResult:
    """One IPOPT solve of the transcription.

    Attributes
    ----------
    final_time : float
        :math:`t_f` [s] found.
    status : str
        IPOPT's ``return_status`` (e.g. ``"Solve_Succeeded"``).
    success : bool
        IPOPT's own success flag.
    iterations : int
        IPOPT iterations.
    wall_time, cpu_time : float
        :func:`time.perf_counter` and :func:`time.process_time` of the solve [s].
    controls : ndarray, shape (N, m)
        Piecewise-constant controls.
    """

    final_time: float
    status: str
    success: bool
    iterations: int
    wall_time: float
    cpu_time: float
    controls: Vector


class DirectTranscription:
    """Multiple-shooting free-final-time NLP of one model, built once and solved many times.

    The boundary conditions :math:`X_0 = x_0`, :math:`X_N = x_d` are bounds on
    the first and last state nodes, so one build serves every ``(x0, target)``.

    Parameters
    ----------
    model
        Symbolic dynamics and control bounds.
    intervals
        Number of shooting intervals ``N``.
    max_iter, tol
        IPOPT's iteration limit and convergence tolerance.
    substeps
        RK4 steps per interval (:func:`shooting_nlp`).
    """

    def __init__(
        self,
        model: CasadiModel,
        intervals: int = 200,
        max_iter: int = 3000,
        tol: float = 1e-8,
        substeps: int = 1,
    ) -> None:
        start = time.perf_counter()
        n, m, N = model.n_states, model.n_controls, intervals
        self.model, self.intervals = model, N
        nlp = shooting_nlp(model.dynamics, n, m, N, substeps)
        options: dict[str, Any] = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": max_iter,
            "ipopt.tol": tol,
        }
        self.solver = ca.nlpsol("direct_minimum_time", "ipopt", nlp, options)
        self.build_time = time.perf_counter() - start

    def solve(
        self,
        x0: Vector,
        target: Vector,
        tf_guess: float,
        states: Vector | None = None,
        controls: Vector | None = None,
    ) -> DirectResult:
        """Solve from scratch.

        Parameters
        ----------
        x0, target : ndarray, shape (n,)
        tf_guess
            Initial :math:`t_f` [s]; :math:`t_f` is bounded below by
            ``1e-3 * tf_guess``.
        states : ndarray, shape (N + 1, n), optional
            Initial state nodes (default: the straight line from ``x0`` to ``target``).
        controls : ndarray, shape (N, m), optional
            Initial controls (default: zero).
        """
        model, N = self.model, self.intervals
        n, m = model.n_states, model.n_controls
        if states is None:
            states = np.linspace(x0, target, N + 1)
        if controls is None:
            controls = np.zeros((N, m))
        initial = np.concatenate([[tf_guess], states.ravel(), controls.ravel()])
        x_lower, x_upper = np.full((N + 1, n), -np.inf), np.full((N + 1, n), np.inf)
        x_lower[0] = x_upper[0] = x0
        x_lower[N] = x_upper[N] = target
        lbx = np.concatenate([[1e-3 * tf_guess], x_lower.ravel(), np.tile(model.lower, N)])
        ubx = np.concatenate([[np.inf], x_upper.ravel(), np.tile(model.upper, N)])

        wall, cpu = time.perf_counter(), time.process_time()
        out = self.solver(x0=initial, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        stats = self.solver.stats()
        w = np.asarray(out["x"]).ravel()
        return DirectResult(
            final_time=float(w[0]),
            status=str(stats["return_status"]),
            success=bool(stats["success"]),
            iterations=int(stats["iter_count"]),
            wall_time=wall,
            cpu_time=cpu,
            controls=w[1 + n * (N + 1) :].reshape(N, m),
        )
