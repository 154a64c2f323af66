r"""A control-affine system from SymPy rates, compiled to C and integrated with no Python.

:func:`from_sympy` checks and differentiates the rates
(:func:`~lagbang.symbolic.model.build_model`), prints :math:`f`,
:math:`\partial f/\partial x`, :math:`F`, :math:`\partial F/\partial x`
and the variational right-hand side as C (:mod:`lagbang.symbolic._codegen`),
compiles that into a cached shared library (:mod:`lagbang.symbolic._compiler`),
and puts its functions on the compiled DOP853 arc integrator that the robots and
the thesis's systems use (``lagbang._equations.GeneratedFlow``). Without a C
compiler it warns once and evaluates the same expressions by NumPy
(:mod:`lagbang.symbolic._numpy`).
"""

from __future__ import annotations

import ctypes
import logging
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Literal

import sympy
from numpy.typing import ArrayLike

from .. import _equations
from .._compiled import CompiledEquations
from ..exceptions import CompilationError, InvalidInputError, PerformanceWarning
from ..system import ControlAffineSystem
from . import _codegen, _compiler
from ._numpy import LambdifiedSystem
from .model import SymbolicModel, build_model

logger = logging.getLogger(__name__)

Backend = Literal["auto", "c", "numpy"]
#: The generated functions, in the order ``GeneratedFlow`` takes their addresses.
_FUNCTIONS = ["velocity", "dynamics", "transition", "input_matrix", "input_jacobian"]
_PREFIX = "lagbang_"


class SymbolicSystem(CompiledEquations):
    """A system of :func:`from_sympy` on the compiled integrator.

    Attributes
    ----------
    model : SymbolicModel
        The expressions it was generated from.
    library : pathlib.Path
        The shared library (in the cache) that holds its functions.
    """

    def __init__(
        self,
        model: SymbolicModel,
        library: Path,
        lower: ArrayLike,
        upper: ArrayLike,
        state_names: Sequence[str],
        control_names: Sequence[str],
    ) -> None:
        self.model = model
        self.library = library
        self._library = ctypes.CDLL(str(library))  # keeps the flow's functions loaded
        addresses = _compiler.function_addresses(self._library, [_PREFIX + f for f in _FUNCTIONS])
        flow = _equations.GeneratedFlow(model.n, model.m, *addresses)
        super().__init__(flow, lower, upper, state_names, control_names)


def from_sympy(
    states: Sequence[sympy.Expr],
    controls: Sequence[sympy.Expr],
    rates: Sequence[sympy.Expr],
    lower: ArrayLike,
    upper: ArrayLike,
    parameters: Mapping[sympy.Expr, float] | None = None,
    state_names: Sequence[str] | None = None,
    control_names: Sequence[str] | None = None,
    backend: Backend = "auto",
) -> ControlAffineSystem:
    r"""The system :math:`\dot x = f(x, u)`, :math:`lower \le u \le upper`, from SymPy rates.

    Parameters
    ----------
    states : sequence of n SymPy symbols
        The state :math:`x` (symbols, or dynamicsymbols and their derivatives).
    controls : sequence of m SymPy symbols
        The control :math:`u`.
    rates : sequence of n SymPy expressions
        :math:`\dot x_i`, affine in the controls (eq. 1.1).
    lower, upper
        Control bounds, shape ``(m,)``.
    parameters : mapping of SymPy symbols to numbers, optional
        Constants substituted into the rates.
    state_names, control_names
        Labels; default the symbols' names.
    backend
        ``"c"``: generated C on the compiled integrator (a C compiler is needed);
        ``"numpy"``: :func:`sympy.lambdify` and SciPy's integrator; ``"auto"``
        (default): ``"c"`` when a C compiler is found, else ``"numpy"`` with a
        :class:`~lagbang.exceptions.PerformanceWarning`.

    Returns
    -------
    ControlAffineSystem
        A :class:`SymbolicSystem` (C) or a
        :class:`~lagbang.symbolic._numpy.LambdifiedSystem` (NumPy); both have exact
        Jacobians and the expressions in ``model``.

    Raises
    ------
    SymbolicModelError
        If the rates do not define a control-affine system (see
        :func:`~lagbang.symbolic.model.build_model`); the message names the
        offending symbol or expression.
    CompilationError
        If ``backend="c"`` and no C compiler is found, or it fails.
    """
    if backend not in ("auto", "c", "numpy"):
        raise InvalidInputError("backend", f"must be 'auto', 'c' or 'numpy', got {backend!r}")
    model = build_model(states, controls, rates, parameters)
    names = [str(s) for s in states] if state_names is None else state_names
    labels = [str(c) for c in controls] if control_names is None else control_names
    compiler = None if backend == "numpy" else _compiler.find_compiler()
    if compiler is None and backend == "c":
        raise CompilationError(
            "backend='c' needs a C compiler and none was found (tried $LAGBANG_CC, $CC, cc, "
            "gcc, clang): install one, set LAGBANG_CC, or pass backend='numpy'"
        )
    if compiler is None:
        if backend == "auto":
            warnings.warn(
                "no C compiler found (tried $LAGBANG_CC, $CC, cc, gcc, clang): this symbolic "
                "system is evaluated by NumPy and integrated by SciPy, with Python at every "
                "step (docs/benchmarks.md measures the cost); install a C compiler (or set "
                "LAGBANG_CC) for the compiled path",
                PerformanceWarning,
                stacklevel=2,
            )
        return LambdifiedSystem(model, lower, upper, names, labels)
    source = _codegen.c_source(model, _PREFIX)
    path = _compiler.compiled_library(source, compiler)
    logger.debug("symbolic system of %d states from %s", model.n, path)
    return SymbolicSystem(model, path, lower, upper, names, labels)
