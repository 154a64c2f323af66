"""Checks that the arguments of a :class:`lagbang.Schedule` are real numbers, and its arc kinds.

numpy converts strings and complex numbers to floats or raises its own
``TypeError``/``ValueError``; these raise :class:`InvalidScheduleError` naming
the argument instead.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import InvalidScheduleError

Vector = NDArray[np.float64]

#: Arc kinds: the control at its upper or lower bound, or holding the upper or lower
#: bound of its state component (:class:`lagbang.StateBounds`).
UPPER, LOWER, HOLD_UPPER, HOLD_LOWER, COAST = 1, -1, 2, -2, 3
KIND_NAMES = {UPPER: "+", LOWER: "-", HOLD_UPPER: "V+", HOLD_LOWER: "V-", COAST: "C"}


def signs(initial: ArrayLike) -> NDArray[np.int64]:
    """``initial`` as a 1-D array of +-1, one per control (at least one)."""
    signs = np.atleast_1d(np.asarray(initial))
    if (
        signs.ndim != 1
        or signs.size == 0
        or not real_dtype(signs)
        or not np.all(np.abs(signs) == 1)
    ):
        raise InvalidScheduleError(
            "initial",
            "expected one sign per control (at least one), each +1 (upper bound) or -1 "
            f"(lower), got {initial!r}",
        )
    return signs.astype(np.int64)


def real(value: Any, name: str) -> float:
    """``value`` as a float, if it is a real number (not a string, complex or bool)."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and real_dtype(value):
        return float(value)
    if isinstance(value, bool | str | bytes) or not isinstance(value, numbers.Real):
        raise InvalidScheduleError(name, f"must be a real number [s], got {value!r}")
    return float(value)


def real_dtype(array: NDArray[Any]) -> bool:
    """Whether ``array`` holds integers or floats (not bools, strings, complex, objects)."""
    return bool(np.issubdtype(array.dtype, np.integer) or np.issubdtype(array.dtype, np.floating))


def switch_times(values: ArrayLike, control: int) -> Vector:
    """Switch times of ``control`` as a 1-D float array, if they are real numbers."""
    try:
        array = np.asarray(values)
    except ValueError as exc:  # ragged nesting
        raise InvalidScheduleError(
            "switch_times", f"control {control}: expected a flat sequence of times, got {values!r}"
        ) from exc
    if array.dtype == object:
        array = np.asarray([real(v, "switch_times") for v in array.reshape(-1)])
    if array.size and not real_dtype(array):
        raise InvalidScheduleError(
            "switch_times", f"control {control}: expected real numbers [s], got {values!r}"
        )
    return np.asarray(array, dtype=float).reshape(-1)


def reals(values: ArrayLike, name: str) -> Vector:
    """``values`` as a float array, if they are real numbers."""
    try:
        array = np.asarray(values)
    except ValueError as exc:  # ragged nesting
        raise InvalidScheduleError(name, f"expected real numbers, got {values!r}") from exc
    if array.size and not real_dtype(array):
        raise InvalidScheduleError(name, f"expected real numbers, got {values!r}")
    return array.astype(float)


def alternating(initial: int, switches: int) -> NDArray[np.int64]:
    """Bang-bang kinds: ``initial`` flipped at each of ``switches`` switches."""
    return initial * (1 - 2 * (np.arange(switches + 1, dtype=np.int64) & 1))


def kinds(
    kinds: Sequence[ArrayLike] | None, initial: NDArray[np.int64], times: list[Vector]
) -> tuple[NDArray[np.int64], ...] | None:
    """The validated, read-only kinds of a schedule; None when they are bang-bang."""
    if kinds is None:
        return None
    if len(kinds) != initial.size:
        raise InvalidScheduleError(
            "kinds", f"expected one sequence of arc kinds per control ({initial.size})"
        )
    out, bang_bang = [], True
    for j, (values, switches) in enumerate(zip(kinds, times)):
        k = np.asarray(values).reshape(-1)
        if k.size != switches.size + 1 or not np.isin(k, list(KIND_NAMES)).all():
            raise InvalidScheduleError(
                "kinds",
                f"control {j}: expected {switches.size + 1} arc kinds from "
                f"{sorted(KIND_NAMES)} (one per arc), got {values!r}",
            )
        k = k.astype(np.int64)
        if (k[1:] == k[:-1]).any() or np.sign(k[0]) != initial[j]:
            raise InvalidScheduleError(
                "kinds",
                f"control {j}: consecutive arcs must differ in kind and the first must have "
                f"the sign of initial ({int(initial[j])}), got {k.tolist()}",
            )
        k.setflags(write=False)
        out.append(k)
        bang_bang &= bool(np.array_equal(k, alternating(int(initial[j]), switches.size)))
    return None if bang_bang else tuple(out)
