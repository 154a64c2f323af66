r"""The thesis's Ex. 5.2-5.4 systems written in SymPy, through :mod:`lagbang.symbolic`.

The source of :mod:`lagbang.thesis`'s systems: ``python -m lagbang.symbolic.generate``
prints the models of :func:`r_theta_rates`, :func:`satellite_rates` and
:func:`double_pendulum_model` as the committed C++ of ``src/thesis/``. Built here at
run time instead, eqs. (5.4) and (5.5) as rates and eq. (5.6) from its Lagrangian
(Ch. IV) by :func:`~lagbang.symbolic.lagrange.from_lagrange`, as a user of this module
writes them; and eq. (5.6) once more as plain NumPy callables without Jacobians
(:func:`plain_double_pendulum`), the path a user without it takes.
``benchmarks/bench_symbolic.py`` races them; ``tests/test_symbolic.py`` checks that
they agree.
"""

from __future__ import annotations

import math

import numpy as np
import sympy
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

from ..system import ControlAffineSystem, Matrix, Vector
from ..thesis_systems import PENDULUM, SATELLITE_GAIN, SATELLITE_INERTIA
from .lagrange import from_lagrange, lagrange_model
from .model import SymbolicModel
from .system import Backend, from_sympy

#: A system's states, controls and rates, in the arguments' order of :func:`from_sympy`.
Rates = tuple[list[sympy.Expr], list[sympy.Expr], list[sympy.Expr]]


def r_theta_rates() -> Rates:
    """Eq. (5.4)'s states ``[r, rdot, theta, thetadot]``, controls and rates."""
    r, rd, th, thd, u1, u2 = sympy.symbols("r rdot theta thetadot u1 u2", real=True)
    rates = [rd, r * thd**2 + u1, thd, -2 * rd * thd / r + u2 / r**2]
    return [r, rd, th, thd], [u1, u2], rates


def r_theta(backend: Backend = "auto") -> ControlAffineSystem:
    r"""Eq. (5.4): ``x = [r, rdot, theta, thetadot]``, :math:`|u_i| \le 1`."""
    return from_sympy(*r_theta_rates(), [-1, -1], [1, 1], backend=backend)


def satellite_rates() -> Rates:
    """Eq. (5.5)'s states (three angles, three body rates), controls and rates."""
    x = list(sympy.symbols("x1:7", real=True))
    u = list(sympy.symbols("u1:4", real=True))
    (x1, x2, _, x4, x5, x6), (I4, I5, I6), k = x, SATELLITE_INERTIA, SATELLITE_GAIN
    w = sympy.sin(x1) * x5 + sympy.cos(x1) * x6
    rates = [
        x4 + sympy.tan(x2) * w,
        sympy.cos(x1) * x5 - sympy.sin(x1) * x6,
        w / sympy.cos(x2),
        I4 * x5 * x6 + k[0] * u[0],
        I5 * x4 * x6 + k[1] * u[1],
        I6 * x4 * x5 + k[2] * u[2],
    ]
    return x, u, rates


def satellite(backend: Backend = "auto") -> ControlAffineSystem:
    r"""Eq. (5.5): three attitude angles and three body rates, :math:`|u_i| \le 1`."""
    return from_sympy(*satellite_rates(), [-1, -1, -1], [1, 1, 1], backend=backend)


def double_pendulum_lagrangian(gravity: float | sympy.Symbol = 9.81) -> LagrangesMethod:
    r"""Ex. 5.4's arm as a :class:`~sympy.physics.mechanics.LagrangesMethod`.

    Two links in a vertical plane, angles ``q1`` (from the horizontal) and ``q2``
    (relative to link 1), centres of mass at mid-length, parameters
    :data:`lagbang.thesis.PENDULUM`, ``gravity`` [m/s²]:
    :math:`L = T - V` with
    :math:`T = \sum_i \tfrac12 m_i |v_i|^2 + \tfrac12 I_i \omega_i^2`,
    :math:`V = g \sum_i m_i z_i`; ``gravity`` may be a symbol (``lagbang.symbolic.generate``
    prints :math:`M` and :math:`H` for any gravity).
    """
    q1, q2 = dynamicsymbols("q1 q2")
    t = dynamicsymbols._t
    p = {k: sympy.Float(v) for k, v in PENDULUM.items()}
    l1, l2, m1, m2, I1, I2 = (p[k] for k in ("l1", "l2", "m1", "m2", "I1", "I2"))
    centre1 = sympy.Matrix([l1 / 2 * sympy.cos(q1), l1 / 2 * sympy.sin(q1)])
    centre2 = sympy.Matrix(
        [
            l1 * sympy.cos(q1) + l2 / 2 * sympy.cos(q1 + q2),
            l1 * sympy.sin(q1) + l2 / 2 * sympy.sin(q1 + q2),
        ]
    )
    v1, v2 = centre1.diff(t), centre2.diff(t)
    w1, w2 = q1.diff(t), q1.diff(t) + q2.diff(t)
    kinetic = (m1 * v1.dot(v1) + I1 * w1**2 + m2 * v2.dot(v2) + I2 * w2**2) / 2
    g = gravity if isinstance(gravity, sympy.Symbol) else sympy.Float(gravity)
    potential = g * (m1 * centre1[1] + m2 * centre2[1])
    return LagrangesMethod(kinetic - potential, [q1, q2])


def double_pendulum(gravity: float = 9.81, backend: Backend = "auto") -> ControlAffineSystem:
    r"""Eq. (5.6) from its Lagrangian: ``x = [q1, q1dot, q2, q2dot]``,
    :math:`|u_1| \le 350`, :math:`|u_2| \le 100` N·m."""
    method = double_pendulum_lagrangian(gravity)
    q1, q2 = method.q
    return from_lagrange(
        method, [q1, q2], [-350.0, -100.0], [350.0, 100.0], interleaved=True, backend=backend
    )


def double_pendulum_model(gravity: float = 9.81) -> SymbolicModel:
    """Eq. (5.6)'s model with Ch. IV's Jacobians
    (:func:`~lagbang.symbolic.lagrange.lagrange_model`), in :func:`double_pendulum`'s
    state order: the one ``src/thesis/`` holds as C++."""
    method = double_pendulum_lagrangian(gravity)
    return lagrange_model(method, list(method.q), interleaved=True)


def plain_double_pendulum(gravity: float = 9.81) -> ControlAffineSystem:
    """Eq. (5.6) as a user without this module writes it: NumPy callables, no Jacobians.

    The drift :math:`G = [\\dot q_1, a_1, \\dot q_2, a_2]` with :math:`a = -M^{-1} H`
    and :math:`F = [0; M^{-1}]` interleaved, from the closed forms of
    :func:`double_pendulum_lagrangian`'s arm; the Jacobians are the base class's
    central differences (``benchmarks/bench_symbolic.py`` times this path).
    """
    l1, l2, m1, m2, I1, I2 = (PENDULUM[k] for k in ("l1", "l2", "m1", "m2", "I1", "I2"))

    def inverse_mass_and_bias(x: Vector) -> tuple[float, float, float, float, float]:
        """M^-1's (i11, i12, i22) and H's (h1, h2), in scalars (a 2x2 inverse by hand)."""
        q1, v1, q2, v2 = x
        c2, s2, c12 = math.cos(q2), math.sin(q2), math.cos(q1 + q2)
        m11 = I1 + I2 + (m1 * l1**2 + m2 * l2**2) / 4 + m2 * l1**2 + m2 * l1 * l2 * c2
        m12 = I2 + m2 * l2**2 / 4 + m2 * l1 * l2 * c2 / 2
        m22 = I2 + m2 * l2**2 / 4
        h1 = -m2 * l1 * l2 * s2 * (v2**2 / 2 + v1 * v2) + gravity * (
            m2 * l2 * c12 / 2 + l1 * (m1 / 2 + m2) * math.cos(q1)
        )
        h2 = m2 * l1 * l2 * s2 * v1**2 / 2 + gravity * m2 * l2 * c12 / 2
        det = m11 * m22 - m12 * m12
        return m22 / det, -m12 / det, m11 / det, h1, h2

    def drift(x: Vector) -> Vector:
        i11, i12, i22, h1, h2 = inverse_mass_and_bias(x)
        return np.array([x[1], -(i11 * h1 + i12 * h2), x[3], -(i12 * h1 + i22 * h2)])

    def input_matrix(x: Vector) -> Matrix:
        i11, i12, i22, _, _ = inverse_mass_and_bias(x)
        return np.array([[0.0, 0.0], [i11, i12], [0.0, 0.0], [i12, i22]])

    return ControlAffineSystem(
        drift,
        input_matrix,
        [-350.0, -100.0],
        [350.0, 100.0],
        state_names=["q1", "q1dot", "q2", "q2dot"],
        control_names=["u1", "u2"],
    )
