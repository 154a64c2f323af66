"""Shared argument checks that turn bad input into :class:`InvalidInputError`."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import InvalidInputError


def as_vector(value: Any, name: str, size: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a finite 1-D float array, optionally of length ``size``.

    Raises
    ------
    InvalidInputError
        If ``value`` is not numeric, not 1-D, of the wrong length or not finite.
    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"expected numbers, got {value!r}") from exc
    if array.ndim == 0 and size is not None:
        array = np.full(size, float(array))
    if array.ndim != 1:
        raise InvalidInputError(name, f"expected a 1-D vector, got shape {array.shape}")
    if size is not None and array.shape[0] != size:
        raise InvalidInputError(name, f"expected {size} values, got {array.shape[0]}")
    if not np.isfinite(array).all():
        raise InvalidInputError(name, f"contains NaN or infinity: {array}")
    return array


def as_matrix(value: Any, name: str, shape: tuple[int | None, int | None]) -> NDArray[np.float64]:
    """Return ``value`` as a finite 2-D float array of the given ``shape``.

    ``None`` in ``shape`` accepts any size along that axis.
    """
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"expected numbers, got {value!r}") from exc
    if array.ndim != 2 or any(
        want is not None and got != want for got, want in zip(array.shape, shape)
    ):
        want_text = "x".join("?" if s is None else str(s) for s in shape)
        raise InvalidInputError(
            name, f"expected a matrix of shape {want_text}, got shape {array.shape}"
        )
    if not np.isfinite(array).all():
        raise InvalidInputError(name, "contains NaN or infinity")
    return array


def check_bounds(
    lower: NDArray[np.float64], upper: NDArray[np.float64], name: str = "bounds"
) -> None:
    """Raise if any ``lower[j] >= upper[j]``."""
    bad = np.flatnonzero(lower >= upper)
    if bad.size:
        j = int(bad[0])
        raise InvalidInputError(
            name,
            f"lower must be < upper for every control; control {j} has "
            f"lower={lower[j]} >= upper={upper[j]}",
        )
