r"""A Lagrangian system as in Ch. IV: :math:`M(q)\ddot q = \mathrm{forcing}(q, \dot q) + S u`.

:func:`from_lagrange` takes Lagrange's equations from
:class:`sympy.physics.mechanics.LagrangesMethod` (its ``mass_matrix`` and
``forcing``), adds a generalised force :math:`u_j` on each actuated coordinate
(:math:`S` selects them) and hands the first-order rates

.. math:: \dot x = \begin{bmatrix} \dot q \\ M^{-1}(\mathrm{forcing} + S u) \end{bmatrix}

(eq. 4.8) to :func:`~lagbang.symbolic.system.from_sympy`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import sympy
from numpy.typing import ArrayLike

from ..exceptions import SymbolicModelError
from ..system import ControlAffineSystem
from .model import SymbolicModel, build_model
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
    states, controls, rates = lagrange_rates(method, actuated, interleaved)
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


def lagrange_rates(
    method: Any, actuated: Sequence[sympy.Expr], interleaved: bool = False
) -> tuple[list[sympy.Expr], list[sympy.Symbol], list[sympy.Expr]]:
    r"""The states, controls and rates (eq. 4.8) of an unconstrained ``method``.

    The checks and the algebra of :func:`from_lagrange`, without building the
    system; ``method``'s equations are formed here if they are not yet.
    """
    equations = _LagrangeEquations.of(method, actuated, interleaved, simplified=False)
    return equations.states, equations.controls, equations.rates


def lagrange_model(
    method: Any, actuated: Sequence[sympy.Expr], interleaved: bool = False
) -> SymbolicModel:
    r"""The :class:`~lagbang.symbolic.model.SymbolicModel` of ``method``, derived as in Ch. IV.

    For a few coordinates (``lagbang.symbolic.generate`` prints the thesis's
    double pendulum with it): :math:`M` and the forcing expanded and
    trigonometrically simplified entry by entry, :math:`M^{-1}` the adjugate
    over the determinant (whose terms grow as n!), and instead of
    differentiating :math:`\ddot q = M^{-1} r` (:math:`r = \mathrm{forcing} + S u`)
    the Jacobians :math:`\partial\ddot q/\partial x_k = M^{-1}(\partial r/\partial x_k
    - \partial M/\partial x_k\, \ddot q)` and :math:`\partial M^{-1}/\partial x_k =
    -M^{-1}\,\partial M/\partial x_k\,M^{-1}` (eq. 4.12), whose pieces the
    common-subexpression pass shares.
    """
    equations = _LagrangeEquations.of(method, actuated, interleaved, simplified=True)
    model = build_model(equations.states, equations.controls, equations.rates)
    replace = dict(zip(equations.states + equations.controls, model.x + model.u))
    mass = equations.mass.xreplace(replace)
    generalised = equations.generalised.xreplace(replace)
    inverse = _inverse(mass)
    accelerations = inverse * generalised
    rows = [equations.states.index(s) for s in method.u]  # the rates that are accelerations
    selected = model.input_matrix.extract(rows, list(range(model.m)))  # M^-1 S
    jacobian = model.jacobian.copy()
    input_jacobian = list(model.input_jacobian)
    for k, xk in enumerate(model.x):
        dM = mass.diff(xk)
        column = inverse * (generalised.diff(xk) - dM * accelerations)
        dF = -inverse * dM * selected
        for i, row in enumerate(rows):
            jacobian[row, k] = column[i]
            for j in range(model.m):
                input_jacobian[(row * model.m + j) * model.n + k] = dF[i, j]
    return dataclasses.replace(model, jacobian=jacobian, input_jacobian=tuple(input_jacobian))


@dataclass(frozen=True)
class _LagrangeEquations:
    r""":math:`M \ddot q = r` of a method with controls, and its first-order rates (eq. 4.8)."""

    states: list[sympy.Expr]
    controls: list[sympy.Symbol]
    rates: list[sympy.Expr]
    mass: sympy.Matrix
    generalised: sympy.Matrix  # r = forcing + S u

    @classmethod
    def of(
        cls, method: Any, actuated: Sequence[sympy.Expr], interleaved: bool, simplified: bool
    ) -> _LagrangeEquations:
        """The equations of ``method``; ``simplified`` as :func:`lagrange_model`."""
        from sympy.physics.mechanics import LagrangesMethod

        if not isinstance(method, LagrangesMethod):
            raise SymbolicModelError(
                "method",
                method,
                f"expected a sympy.physics.mechanics.LagrangesMethod, got {method!r}",
            )
        if method.eom is None:
            method.form_lagranges_equations()
        if len(method.coneqs):
            raise SymbolicModelError(
                "method",
                method.coneqs,
                "a LagrangesMethod with constraints (hol_coneqs, nonhol_coneqs) is not "
                "supported: write the system in independent coordinates",
            )
        q, qd = list(method.q), list(method.u)
        chosen = _actuated(actuated, q)
        mass, forcing = method.mass_matrix, method.forcing
        if simplified:
            mass, forcing = (
                e.applyfunc(lambda a: sympy.trigsimp(a.expand())) for e in (mass, forcing)
            )
        controls = [sympy.Symbol(f"tau_{_name(coordinate)}", real=True) for coordinate in chosen]
        drive = sympy.zeros(len(q), 1)
        for coordinate, control in zip(chosen, controls):
            drive[q.index(coordinate)] = control
        generalised = forcing + drive
        if simplified:
            accelerations = _inverse(mass) * generalised
        else:
            accelerations = mass.LUsolve(generalised)
        if interleaved:
            states = [s for pair in zip(q, qd) for s in pair]
            rates = [r for pair in zip(qd, accelerations) for r in pair]
        else:
            states, rates = q + qd, qd + list(accelerations)
        return cls(states, controls, rates, mass, generalised)


def simplified(expr: sympy.Expr) -> sympy.Expr:
    """``expr`` expanded, then trigonometrically simplified (``sin² + cos²`` gone)."""
    return sympy.trigsimp(expr.expand())


def _inverse(matrix: sympy.Matrix) -> sympy.Matrix:
    """``matrix``'s inverse as its adjugate over its determinant."""
    return matrix.adjugate() / matrix.det()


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
