"""Shared argument checks that turn bad input into :class:`InvalidInputError`."""

from __future__ import annotations

import functools
import inspect
import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .exceptions import InvalidInputError


def as_array(value: Any, name: str) -> NDArray[np.float64]:
    """Return ``value`` as a float array of any shape (not checked for NaN).

    Raises
    ------
    InvalidInputError
        If ``value`` is not made of real numbers (strings, complex numbers, ragged
        nesting, other objects).
    """
    if isinstance(value, str | bytes):
        raise InvalidInputError(name, f"expected numbers, got {value!r}")
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(name, f"expected numbers, got {value!r}") from exc


def as_vector(value: Any, name: str, size: int | None = None) -> NDArray[np.float64]:
    """Return ``value`` as a finite 1-D float array, optionally of length ``size``.

    Raises
    ------
    InvalidInputError
        If ``value`` is not numeric, not 1-D, of the wrong length or not finite.
    """
    array = as_array(value, name)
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
    array = as_array(value, name)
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


def positive_number(value: Any, name: str, unit: str = "", *, zero: bool = False) -> float:
    """Return ``value`` as a float if it is a finite real number ``> 0`` (``>= 0`` if ``zero``).

    Parameters
    ----------
    value
        The argument; a ``bool`` or a string is not a number.
    name
        Its name, for the message.
    unit
        Its unit (``"s"``), for the message.
    zero
        Accept 0 too.

    Raises
    ------
    InvalidInputError
        If ``value`` is not a real number, NaN, infinite or below the bound.
    """
    number = float(value) if isinstance(value, numbers.Real) else math.nan
    if (
        isinstance(value, bool)
        or not math.isfinite(number)
        or number < 0.0
        or (number == 0.0 and not zero)
    ):
        bound = ">= 0" if zero else "> 0"
        shown = f" {unit}" if unit else ""
        raise InvalidInputError(name, f"must be a finite number {bound}{shown}, got {value!r}")
    return number


def optional_duration(value: Any, name: str, *, zero: bool = False) -> float | None:
    """:func:`positive_number` in [s], or None (no budget)."""
    return None if value is None else positive_number(value, name, "s", zero=zero)


def count(value: Any, name: str, minimum: int = 1) -> int:
    """Return ``value`` as an int if it is an integer ``>= minimum``.

    Raises
    ------
    InvalidInputError
        If ``value`` is not an integer (a float such as ``2.0``, NaN or a ``bool``
        is not) or is below ``minimum``.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise InvalidInputError(name, f"must be an integer >= {minimum}, got {value!r}")
    return int(value)


@functools.cache
def _keyword_only(func: Callable[..., Any]) -> tuple[str, ...] | None:
    """The keyword-only parameters of ``func``, or None if it takes ``**kwargs``: once per
    function: :func:`inspect.signature` is slow next to a small solve."""
    parameters = inspect.signature(func).parameters.values()
    if any(parameter.kind is inspect.Parameter.VAR_KEYWORD for parameter in parameters):
        return None
    return tuple(p.name for p in parameters if p.kind is inspect.Parameter.KEYWORD_ONLY)


def check_keywords(
    options: Mapping[str, Any], func: Callable[..., Any], name: str, extra: Sequence[str] = ()
) -> None:
    """Raise if ``options`` has a key that is neither a keyword-only parameter of ``func``
    nor in ``extra`` (unless ``func`` takes ``**kwargs``).

    Raises
    ------
    InvalidInputError
        Naming the unknown keys and the valid ones.
    """
    if not options:
        return
    keywords = _keyword_only(func)
    if keywords is None:
        return  # ``func`` takes any keyword
    known = [*keywords, *extra]
    unknown = sorted(str(key) for key in options if key not in known)
    if unknown:
        raise InvalidInputError(name, f"unknown option(s) {unknown}; choose from {sorted(known)}")
