r"""The thesis's systems (eqs. 2.21, 5.1, 5.4-5.6), each built on its compiled flow.

The linear ones through :class:`lagbang.LinearSystem` (exact matrix exponentials); the
nonlinear ones are :mod:`lagbang.symbolic.examples`'s, generated as C++ into
``src/thesis/`` by ``python -m lagbang.symbolic.generate`` and compiled into the wheel
(``lagbang._thesis``): no SymPy algebra and no C compiler at run time.
:mod:`lagbang.thesis` pairs them with the thesis's guesses and results.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _equations, _thesis
from ._compiled import CompiledEquations
from .exceptions import InvalidInputError
from .linear import LinearSystem
from .system import ControlAffineSystem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


def double_integrator() -> LinearSystem:
    r"""Eq. (2.21): :math:`\ddot x = u`, :math:`|u| \le 1`."""
    return LinearSystem(
        [[0.0, 1.0], [0.0, 0.0]],
        [[0.0], [1.0]],
        [-1.0],
        [1.0],
        state_names=["x1", "x2"],
        control_names=["u"],
    )


def harmonic_oscillator() -> LinearSystem:
    r"""Eq. (5.1): :math:`\ddot y + y = u`, :math:`|u| \le 1`."""
    return LinearSystem(
        [[0.0, 1.0], [-1.0, 0.0]],
        [[0.0], [1.0]],
        [-1.0],
        [1.0],
        state_names=["x1", "x2"],
        control_names=["u"],
    )


def _generated(
    name: str,
    lower: ArrayLike,
    upper: ArrayLike,
    state_names: list[str],
    control_names: list[str],
) -> ControlAffineSystem:
    """The system ``name`` of ``src/thesis/`` (generated from
    :mod:`lagbang.symbolic.examples` by ``python -m lagbang.symbolic.generate`` and
    compiled into ``lagbang._thesis``) on the compiled arc integrator."""
    flow = _equations.GeneratedFlow(*_thesis.EQUATIONS[name])
    return CompiledEquations(flow, lower, upper, state_names, control_names)


def r_theta() -> ControlAffineSystem:
    r"""Eq. (5.4): r-theta manipulator, ``x = [r, rdot, theta, thetadot]``, :math:`|u_i| \le 1`.

    ``u1`` is the radial force [N], ``u2`` the torque [N·m] on a unit point mass:
    :math:`\ddot r = r \dot\theta^2 + u_1`,
    :math:`\ddot\theta = -2 \dot r \dot\theta / r + u_2 / r^2`.
    """
    return _generated(
        "r_theta", [-1.0, -1.0], [1.0, 1.0], ["r", "rdot", "theta", "thetadot"], ["u1", "u2"]
    )


SATELLITE_INERTIA = np.array([-0.280000, 0.470588, -0.219512])
SATELLITE_GAIN = np.array([9.6000e-3, 8.8235e-3, 7.3171e-3])


def satellite() -> ControlAffineSystem:
    r"""Eq. (5.5): satellite attitude (three angles, three rates), :math:`|u_i| \le 1`.

    Inertia ratios :data:`SATELLITE_INERTIA` and control gains :data:`SATELLITE_GAIN`;
    ``F = [0; diag(SATELLITE_GAIN)]`` is constant.
    """
    return _generated(
        "satellite",
        -np.ones(3),
        np.ones(3),
        ["x1", "x2", "x3", "x4", "x5", "x6"],
        ["u1", "u2", "u3"],
    )


#: Ex. 5.4 arm parameters: lengths [m], masses [kg], inertias about the centres of mass [kg·m²].
PENDULUM = {"l1": 0.5, "l2": 0.5, "m1": 50.0, "m2": 30.0, "I1": 5.0, "I2": 3.0}
#: The gravities [m/s²] eq. (5.6) is compiled for: Ex. 5.4a's and Ex. 5.4b's.
PENDULUM_GRAVITIES = {9.81: "double_pendulum", 0.0: "double_pendulum_no_gravity"}


def pendulum_mass_and_bias(q: Vector, v: Vector, gravity: float) -> tuple[Matrix, Vector]:
    """Eq. (5.6)'s M (2x2) and H (2,) at joint angles ``q`` [rad] and rates ``v`` [rad/s]."""
    return _thesis.pendulum_mass_and_bias(q, v, gravity)


def pendulum_partials(q: Vector, v: Vector, gravity: float) -> tuple[Matrix, Matrix]:
    """Partials of eq. (5.6): ``dM/dq2`` (2x2) and ``dH/d[q1, q2, v1, v2]`` (2x4)."""
    return _thesis.pendulum_partials(q, v, gravity)


def double_pendulum(gravity: float = 9.81) -> ControlAffineSystem:
    r"""Eq. (5.6) with H on the left-hand side: :math:`M \ddot q + H = u`.

    ``x = [q1, q1dot, q2, q2dot]``, :math:`|u_1| \le 350`, :math:`|u_2| \le 100` N·m,
    ``gravity`` [m/s²] one of :data:`PENDULUM_GRAVITIES`, arm parameters :data:`PENDULUM`.
    The thesis prints :math:`M \dot X = H + F U`; H is the bias vector of Lagrange's
    equations and belongs on the left (``shared/seed/NOTES.md``): only that reading
    reproduces the thesis's own case (a) result. The equations are those of the arm's
    Lagrangian (:func:`lagbang.symbolic.examples.double_pendulum_lagrangian`) with
    Chapter IV's Jacobians, eq. (4.12)
    :math:`\partial M^{-1} = -M^{-1}\,\partial M\,M^{-1}`, generated as C++; the URDF
    route replaces all of this with Pinocchio.

    Raises
    ------
    InvalidInputError
        For another gravity: ``lagbang.symbolic.examples.double_pendulum(gravity)``
        builds that one at run time (SymPy and a C compiler).
    """
    name = PENDULUM_GRAVITIES.get(gravity)
    if name is None:
        raise InvalidInputError(
            "gravity",
            f"eq. (5.6) is compiled for the thesis's gravities {sorted(PENDULUM_GRAVITIES)} "
            f"m/s², got {gravity}: build it for another with "
            "lagbang.symbolic.examples.double_pendulum(gravity) (SymPy and a C compiler at "
            "run time)",
        )
    return _generated(
        name, [-350.0, -100.0], [350.0, 100.0], ["q1", "q1dot", "q2", "q2dot"], ["u1", "u2"]
    )
