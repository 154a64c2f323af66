"""What a :class:`~lagbang.ControlAffineSystem` of plain callables needs: checked
return values, and central-difference Jacobians where none is given."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InvalidInputError

Vector = NDArray[np.float64]


#: Relative step of :func:`central_differences`: the cube root of machine epsilon
#: balances the stencil's truncation error (~h²) against round-off (~eps/h).
DIFFERENCE_STEP = float(np.finfo(float).eps ** (1.0 / 3.0))


def central_differences(
    func: Callable[[Vector], Any], x: Vector, step: float = DIFFERENCE_STEP
) -> NDArray[np.float64]:
    """Jacobian of ``func`` at ``x`` by central differences on a fixed stencil: 2n calls.

    Coordinate ``k`` moves by ``h_k = step * max(1, |x_k|)`` either way (the step
    actually represented in floating point is the one divided by). The error is
    about ``step**2`` relative (1e-10 for smooth, well-scaled functions); the cost
    is bounded, unlike an adaptive scheme's.

    Returns
    -------
    ndarray, shape (*out_shape, n)
        ``J[..., k] = d func / d x_k``.
    """
    x = np.asarray(x, dtype=float)
    steps = step * np.maximum(1.0, np.abs(x))
    ahead, behind = x + np.diag(steps), x - np.diag(steps)  # row k: x_k moved
    widths = np.diagonal(ahead) - np.diagonal(behind)
    columns = [
        (np.asarray(func(ahead[k]), dtype=float) - np.asarray(func(behind[k]), dtype=float))
        / widths[k]
        for k in range(x.size)
    ]
    return np.stack(columns, axis=-1)


def returned(value: Any, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    """What the user's callable ``name`` returned, as a float array of ``shape``.

    Raises
    ------
    InvalidInputError
        If it is not made of real numbers or has another number of entries.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"must return real numbers, returned {value!r}") from exc
    if array.size != math.prod(shape):
        raise InvalidInputError(
            name, f"must return an array of shape {shape}, returned shape {array.shape}"
        )
    return array.reshape(shape)
