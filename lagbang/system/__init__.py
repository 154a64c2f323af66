"""Control-affine systems (eq. 1.1): the base class every system of lagbang derives from.

``base.py`` holds the model (:class:`ControlAffineSystem`), ``integration.py`` its arcs
by SciPy's DOP853, ``shooting.py`` the RK4 single shooting of the coarse
transcription, ``_callables.py`` what plain callables need (checks, central
differences).
"""

from .base import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem, Matrix, Vector

__all__ = ["DEFAULT_ATOL", "DEFAULT_RTOL", "ControlAffineSystem", "Matrix", "Vector"]
