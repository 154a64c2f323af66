"""Systems written in SymPy: exact derivatives, generated C, the compiled integrator.

:func:`from_sympy` builds a :class:`lagbang.ControlAffineSystem` from rates
:math:`\\dot x = f(x, u)`; :func:`from_lagrange` from a
:class:`sympy.physics.mechanics.LagrangesMethod` and the actuated coordinates (Ch. IV).
``docs/symbolic.md`` says what is compiled, where it is cached and what happens without a
C compiler.
"""

from .lagrange import from_lagrange
from .model import SymbolicModel, build_model
from .system import SymbolicSystem, from_sympy

__all__ = ["SymbolicModel", "SymbolicSystem", "build_model", "from_lagrange", "from_sympy"]
