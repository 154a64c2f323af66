r"""Symbolic rates checked and split into the control-affine form, with exact derivatives.

:func:`build_model` takes rates :math:`\dot x = f(x, u)` written in SymPy,
checks that they mention only the states and controls and are affine in the
controls, and returns a :class:`SymbolicModel`: :math:`f`, its state Jacobian,
:math:`F = \partial f/\partial u` and :math:`\partial F/\partial x`, all by
symbolic differentiation (eq. 1.1's :math:`G + F U` and the Jacobians of eq. 2.15).
The model is inspectable on its own; :mod:`lagbang.symbolic._codegen` prints it as C.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy
from sympy.core.function import AppliedUndef

from ..exceptions import SymbolicModelError

Expressions = tuple[sympy.Expr, ...]


@dataclass(frozen=True)
class SymbolicModel:
    r"""A control-affine system :math:`\dot x = f(x, u) = G(x) + F(x) u` in SymPy.

    Every expression is in the plain symbols :attr:`x` and :attr:`u` (the
    caller's states and controls, replaced), with numbers for the parameters.

    Attributes
    ----------
    x : tuple of sympy.Symbol, length n
    u : tuple of sympy.Symbol, length m
    rates : tuple of n expressions
        :math:`f(x, u)`.
    jacobian : sympy.Matrix, shape (n, n)
        :math:`\partial f/\partial x` (with ``u`` in it).
    input_matrix : sympy.Matrix, shape (n, m)
        :math:`F(x) = \partial f/\partial u`.
    input_jacobian : tuple of n * m * n expressions
        :math:`\partial F_{ij}/\partial x_k` at ``[(i * m + j) * n + k]``.
    """

    x: tuple[sympy.Symbol, ...]
    u: tuple[sympy.Symbol, ...]
    rates: Expressions
    jacobian: sympy.Matrix
    input_matrix: sympy.Matrix
    input_jacobian: Expressions

    @property
    def n(self) -> int:
        """Number of states."""
        return len(self.x)

    @property
    def m(self) -> int:
        """Number of controls."""
        return len(self.u)

    def drift(self) -> Expressions:
        """:math:`G(x) = f(x, 0)`, n expressions."""
        zero = dict.fromkeys(self.u, sympy.Integer(0))
        return tuple(rate.xreplace(zero) for rate in self.rates)


def build_model(
    states: Sequence[sympy.Expr],
    controls: Sequence[sympy.Expr],
    rates: Sequence[sympy.Expr],
    parameters: Mapping[sympy.Expr, float] | None = None,
) -> SymbolicModel:
    r"""Check ``rates`` and differentiate them: the :class:`SymbolicModel` of :math:`\dot x = f`.

    Parameters
    ----------
    states : sequence of n SymPy symbols
        Plain symbols, or ``sympy.physics.mechanics.dynamicsymbols`` and their
        time derivatives (``q``, ``q.diff()``).
    controls : sequence of m SymPy symbols
    rates : sequence of n SymPy expressions
        :math:`\dot x_i`, affine in the controls.
    parameters : mapping of SymPy symbols to numbers, optional
        Constants (masses [kg], lengths [m], gravity [m/s²]) substituted first.

    Raises
    ------
    SymbolicModelError
        If the lengths disagree, a state or control is not a symbol or appears
        twice, a rate mentions a symbol that is neither a state, a control nor a
        parameter, or a rate is not affine in the controls; the message names
        the symbol or expression.
    """
    states, controls, rates = (
        _listed(states, "states"),
        _listed(controls, "controls"),
        _listed(rates, "rates"),
    )
    if len(rates) != len(states):
        raise SymbolicModelError(
            "rates",
            (len(states), len(rates)),
            f"got {len(rates)} rates for {len(states)} states: give one rate per state, "
            "in the states' order",
        )
    if not controls:
        raise SymbolicModelError("controls", (), "a system needs at least one control")
    x = _plain_symbols(states, "states", "x")
    u = _plain_symbols(controls, "controls", "u")
    _check_distinct(states + controls)
    replace = dict(zip(states + controls, x + u))
    constants = _constants(parameters or {})
    exprs = tuple(sympy.sympify(r).xreplace(constants).xreplace(replace) for r in rates)
    for i, (original, expr) in enumerate(zip(rates, exprs)):
        _check_symbols(f"rate {i} ({_short(original)})", expr, set(x + u))
    F = sympy.Matrix([[sympy.diff(expr, uj) for uj in u] for expr in exprs])
    for (i, j), entry in zip(((i, j) for i in range(len(x)) for j in range(len(u))), F):
        if entry.free_symbols & set(u):
            raise SymbolicModelError(
                "rates",
                rates[i],
                f"rate {i} ({_short(rates[i])}) is not affine in the controls: its derivative "
                f"with respect to {controls[j]} is {_short(entry)}, which still depends on the "
                "controls; a control-affine system has rates G(x) + F(x) u",
            )
    jacobian = sympy.Matrix(exprs).jacobian(x)
    input_jacobian = tuple(sympy.diff(entry, xk) for entry in F for xk in x)
    return SymbolicModel(x, u, exprs, jacobian, F, input_jacobian)


def _listed(values: Sequence[sympy.Expr], name: str) -> list[sympy.Expr]:
    """``values`` as a list of SymPy objects (a SymPy Matrix or any sequence)."""
    if isinstance(values, str) or not hasattr(values, "__iter__"):
        raise SymbolicModelError(
            name, values, f"expected a sequence of SymPy expressions, got {values!r}"
        )
    try:
        return [sympy.sympify(v, strict=True) for v in values]
    except sympy.SympifyError as exc:
        message = f"{exc.expr!r} is not a SymPy expression"
        raise SymbolicModelError(name, exc.expr, message) from exc


def _plain_symbols(values: list[sympy.Expr], name: str, prefix: str) -> tuple[sympy.Symbol, ...]:
    """Real symbols ``x0, x1...`` for ``values``, each a symbol, a function of time or its
    derivative."""
    for value in values:
        if not isinstance(value, sympy.Symbol | sympy.Derivative | AppliedUndef):
            raise SymbolicModelError(
                name,
                value,
                f"{value} is not a symbol: {name} must be SymPy symbols (or dynamicsymbols "
                "and their derivatives)",
            )
    return tuple(sympy.Dummy(f"{prefix}{i}", real=True) for i in range(len(values)))


def _check_distinct(values: list[sympy.Expr]) -> None:
    """Refuse a symbol named twice among the states and controls."""
    seen: set[sympy.Expr] = set()
    for value in values:
        if value in seen:
            raise SymbolicModelError(
                "states", value, f"{value} is named twice among the states and controls"
            )
        seen.add(value)


def _constants(parameters: Mapping[sympy.Expr, float]) -> dict[sympy.Expr, sympy.Float]:
    """The parameters as SymPy numbers; a value that is not a finite real is refused."""
    constants = {}
    for key, value in parameters.items():
        try:
            number = float(value)
        except (TypeError, ValueError) as exc:
            raise SymbolicModelError(
                "parameters", key, f"the value of {key} must be a real number, got {value!r}"
            ) from exc
        if not math.isfinite(number):
            raise SymbolicModelError("parameters", key, f"the value of {key} is {number}")
        constants[sympy.sympify(key)] = sympy.Float(number)
    return constants


def _short(expr: sympy.Expr, width: int = 72) -> str:
    """``expr`` printed, cut to ``width`` characters (Lagrange's rates run to pages)."""
    text = str(expr)
    return text if len(text) <= width else text[: width - 3] + "..."


def _check_symbols(rate: str, expr: sympy.Expr, allowed: set[sympy.Symbol]) -> None:
    """Refuse a rate that still mentions anything but the states and controls."""
    unknown = sorted(expr.free_symbols - allowed, key=str)
    functions = sorted(expr.atoms(AppliedUndef, sympy.Derivative), key=str)
    stray = functions or unknown
    if stray:
        raise SymbolicModelError(
            "rates",
            stray[0],
            f"{rate} mentions {stray[0]}, which is neither a state nor a "
            "control: add it to the states or controls, or give its value in parameters",
        )
