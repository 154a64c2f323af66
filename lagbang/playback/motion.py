"""Validation and resampling of a sampled robot motion ``(times, configurations)``."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InvalidInputError


def check_motion(
    model: pin.Model, times: ArrayLike, configurations: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validate a sampled motion and return it as float arrays.

    Parameters
    ----------
    model
        Pinocchio model of the robot.
    times
        Sample times, shape (N,), strictly increasing, in [s].
    configurations
        Configurations in Pinocchio's format, shape (N, nq) (angles in [rad],
        positions in [m], unit quaternions for spherical and free-flyer joints).

    Returns
    -------
    :
        ``times`` of shape (N,) and ``configurations`` of shape (N, nq), as copies.

    Raises
    ------
    InvalidInputError
        If a shape is wrong, a value is not finite or ``times`` is not increasing.
    """
    times_array = np.array(times, dtype=float)
    q = np.array(configurations, dtype=float)
    if times_array.ndim != 1 or times_array.size == 0:
        raise InvalidInputError(
            "times", f"expected a non-empty 1-D array, got shape {times_array.shape}"
        )
    if q.shape != (times_array.size, model.nq):
        raise InvalidInputError(
            "configurations",
            f"expected shape (len(times), model.nq) = ({times_array.size}, {model.nq}), "
            f"got {q.shape}; pass one Pinocchio configuration per row",
        )
    if not np.all(np.isfinite(times_array)):
        raise InvalidInputError("times", "contains NaN or infinite values")
    if not np.all(np.isfinite(q)):
        raise InvalidInputError("configurations", "contains NaN or infinite values")
    if np.any(np.diff(times_array) <= 0.0):
        raise InvalidInputError(
            "times", "must be strictly increasing; drop repeated samples first"
        )
    return times_array, q


def resample(
    model: pin.Model,
    times: NDArray[np.float64],
    configurations: NDArray[np.float64],
    fps: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Resample a checked motion at a uniform frame rate.

    Between samples, configurations are interpolated on the configuration manifold
    (``pin.interpolate``), so quaternions stay normalised.

    Parameters
    ----------
    model
        Pinocchio model of the robot.
    times
        Sample times, shape (N,), strictly increasing, in [s].
    configurations
        Configurations, shape (N, nq).
    fps
        Frame rate, in [1/s].

    Returns
    -------
    :
        Frame times of shape (M,) from ``times[0]`` to ``times[-1]`` inclusive, in [s],
        and the configurations at those times, shape (M, nq).

    Raises
    ------
    InvalidInputError
        If ``fps`` is not positive and finite.
    """
    if not (np.isfinite(fps) and fps > 0.0):
        raise InvalidInputError("fps", f"must be a positive frame rate in [1/s], got {fps}")
    duration = times[-1] - times[0]
    frame_count = int(np.ceil(duration * fps - 1e-9)) + 1
    frame_times = np.linspace(times[0], times[-1], max(frame_count, 1))
    return frame_times, interpolate(model, times, configurations, frame_times)


def interpolate(
    model: pin.Model,
    times: NDArray[np.float64],
    configurations: NDArray[np.float64],
    query_times: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Configurations of a checked motion at ``query_times``, held outside its span.

    Parameters
    ----------
    model
        Pinocchio model of the robot.
    times
        Sample times, shape (N,), strictly increasing, in [s].
    configurations
        Configurations, shape (N, nq).
    query_times
        Times to evaluate, shape (M,), in [s].

    Returns
    -------
    :
        Configurations, shape (M, nq).
    """
    if times.size == 1:
        return np.repeat(configurations, query_times.size, axis=0)
    index = np.clip(np.searchsorted(times, query_times, side="right") - 1, 0, times.size - 2)
    alpha = np.clip((query_times - times[index]) / (times[index + 1] - times[index]), 0, 1)
    return np.array(
        [
            pin.interpolate(model, configurations[i], configurations[i + 1], a)
            for i, a in zip(index, alpha, strict=True)
        ]
    ).reshape(query_times.size, model.nq)
