r"""A Lagrangian system as in Ch. IV: :math:`M(q)\ddot q = \mathrm{forcing}(q, \dot q) + S u`.

:func:`from_lagrange` takes Lagrange's equations from
:class:`sympy.physics.mechanics.LagrangesMethod` (its ``mass_matrix`` and
``forcing``), adds a generalised force :math:`u_j` on each actuated coordinate
(:math:`S` selects them) and hands the first-order rates

.. math:: \dot x = \begin{bmatrix} \dot q \\ M^{-1}(\mathrm{forcing} + S u) \end{bmatrix}

(eq. 4.8) to :func:`~lagbang.symbolic.system.from_sympy`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import sympy
from numpy.typing import ArrayLike

from ..exceptions import SymbolicModelError
from ..system import ControlAffineSystem
from .system import Backend, from_sympy


def from_lagrange(
    method: Any,
    actuated: Sequence[sympy.Expr],
    lower: ArrayLike,
    upper: ArrayLike,
    parameters: Mapping[sympy.Expr, float] | None = None,
    interleaved: bool = False,
    backend: Backend = "auto",
) -> ControlAffineSystem:
    r"""The control-affine system of a :class:`~sympy.physics.mechanics.LagrangesMethod`.

    Parameters
    ----------
    method : sympy.physics.mechanics.LagrangesMethod
        Lagrange's equations of an unconstrained system with coordinates
        ``method.q`` (its ``forcelist`` may hold non-conservative forces, not the
        controls). Its equations are formed here if they are not yet.
    actuated : sequence of m coordinates
        The coordinates (from ``method.q``) that carry a control: a force [N] on a
        prismatic coordinate, a torque [N·m] on an angle; the controls are named
        ``tau_<coordinate>``, in this order.
    lower, upper
        Control bounds, shape ``(m,)``.
    parameters : mapping of SymPy symbols to numbers, optional
        Masses [kg], lengths [m], gravity [m/s²]... substituted into the equations.
    interleaved
        State order: ``[q1, q1', q2, q2', ...]`` (the thesis's, eq. 5.6) when True,
        ``[q; q']`` (:class:`lagbang.Robot`'s) when False (default).
    backend
        As :func:`~lagbang.symbolic.system.from_sympy`.

    Raises
    ------
    SymbolicModelError
        If ``method`` is not a LagrangesMethod, has constraints, or an actuated
        coordinate is not one of its coordinates or is named twice; or as
        :func:`~lagbang.symbolic.system.from_sympy`.
    """
    from sympy.physics.mechanics import LagrangesMethod

    if not isinstance(method, LagrangesMethod):
        raise SymbolicModelError(
            "method", method, f"expected a sympy.physics.mechanics.LagrangesMethod, got {method!r}"
        )
    if method.eom is None:
        method.form_lagranges_equations()
    q = list(method.q)
    if len(method.coneqs):
        raise SymbolicModelError(
            "method",
            method.coneqs,
            "a LagrangesMethod with constraints (hol_coneqs, nonhol_coneqs) is not supported: "
            "write the system in independent coordinates",
        )
    chosen = _actuated(actuated, q)
    qd = list(method.u)
    controls = [sympy.Symbol(f"tau_{_name(coordinate)}", real=True) for coordinate in chosen]
    drive = sympy.zeros(len(q), 1)
    for coordinate, control in zip(chosen, controls):
        drive[q.index(coordinate)] = control
    accelerations = method.mass_matrix.LUsolve(method.forcing + drive)
    if interleaved:
        states = [s for pair in zip(q, qd) for s in pair]
        rates = [r for pair in zip(qd, accelerations) for r in pair]
    else:
        states, rates = q + qd, qd + list(accelerations)
    names = [_name(s) for s in states]
    return from_sympy(
        states,
        controls,
        rates,
        lower,
        upper,
        parameters,
        state_names=names,
        control_names=[str(c) for c in controls],
        backend=backend,
    )


def _actuated(actuated: Sequence[sympy.Expr], q: list[sympy.Expr]) -> list[sympy.Expr]:
    """The actuated coordinates, each one of ``q`` and named once."""
    if isinstance(actuated, str) or not hasattr(actuated, "__iter__"):
        raise SymbolicModelError(
            "actuated", actuated, f"expected a sequence of coordinates from {q}, got {actuated!r}"
        )
    chosen = list(actuated)
    if not chosen:
        raise SymbolicModelError("actuated", actuated, f"name at least one coordinate of {q}")
    for coordinate in chosen:
        if coordinate not in q:
            raise SymbolicModelError(
                "actuated",
                coordinate,
                f"{coordinate} is not a coordinate of the LagrangesMethod, whose coordinates "
                f"are {q}: name the actuated ones among them",
            )
        if chosen.count(coordinate) > 1:
            raise SymbolicModelError("actuated", coordinate, f"{coordinate} is named twice")
    return chosen


def _name(value: sympy.Expr) -> str:
    """``q1`` for ``q1(t)``, ``q1dot`` for its derivative, the name of a symbol."""
    if isinstance(value, sympy.Derivative):
        return _name(value.expr) + "dot"
    if isinstance(value, sympy.core.function.AppliedUndef):
        return value.func.__name__
    return str(value)
