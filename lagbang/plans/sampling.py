"""Times at which a trajectory is sampled: checked times, and steps of ``dt``."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import positive_number
from ..exceptions import InvalidInputError

Vector = NDArray[np.float64]


def checked_times(t: ArrayLike, final_time: float) -> Vector:
    """``t`` [s] as a float array, if every entry is a finite time in ``[0, final_time]``."""
    try:
        given = np.asarray(t)
    except ValueError as exc:  # ragged nesting
        raise InvalidInputError("t", f"expected times in [s], got {t!r}") from exc
    if not (np.issubdtype(given.dtype, np.integer) or np.issubdtype(given.dtype, np.floating)):
        raise InvalidInputError("t", f"expected times in [s], got {t!r}")
    times = given.astype(float)
    if not np.all(np.isfinite(times)) or np.any(times < 0.0) or np.any(times > final_time):
        raise InvalidInputError(
            "t", f"times must be finite and lie in [0, t_f = {final_time!r}] s, got {t!r}"
        )
    return times


#: Most samples :func:`sample_times` makes (CSV rows, trajectory points, playback
#: frames): a million rows of a 7-joint robot are ~0.5 GB of CSV, and each sample
#: costs an integration stop. More is refused up front, naming the step to raise.
MAX_SAMPLES = 1_000_000


def sample_count(final_time: float, dt: float, name: str = "dt") -> int:
    """Number of samples of :func:`sample_times`, at most :data:`MAX_SAMPLES`.

    Parameters
    ----------
    final_time
        Duration [s] of the trajectory, finite and >= 0.
    dt
        Sample step [s], > 0.
    name
        How the caller calls ``dt`` in the error (``"--dt"`` on the command line).

    Raises
    ------
    InvalidInputError
        If ``dt`` is not a positive step, or gives more than :data:`MAX_SAMPLES` samples.
    """
    dt = positive_number(dt, name, "s")
    if not (np.isfinite(final_time) and final_time >= 0.0):
        raise InvalidInputError(
            "final_time", f"must be a finite duration >= 0 s to sample, got {final_time!r}"
        )
    count = float(np.ceil(final_time / dt)) + 1.0
    if count > MAX_SAMPLES:
        raise InvalidInputError(
            name,
            f"a step of {dt:.6g} s over t_f = {final_time:.6g} s gives {count:.3g} samples, "
            f"more than MAX_SAMPLES = {MAX_SAMPLES:,}: raise {name} to at least "
            f"{final_time / (MAX_SAMPLES - 1):.3g} s",
        )
    return int(count)


def sample_times(final_time: float, dt: float, name: str = "dt") -> Vector:
    """``0, dt, 2 dt, ...`` below ``final_time`` [s], then ``final_time``; shape (N,).

    Raises :class:`InvalidInputError` (naming ``name``) as :func:`sample_count`.
    """
    count = sample_count(final_time, dt, name) - 1
    times = dt * np.arange(count)
    times = times[times < final_time]
    return np.append(times, final_time)
