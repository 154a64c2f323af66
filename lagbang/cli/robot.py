"""The robot options of ``lagbang plan`` and ``lagbang batch``: ROBOT, gravity, limits."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..exceptions import RobotModelError
from ..robot import EXAMPLE_ROBOTS, Robot
from .parser import _UsageError


def load_robot(
    spec: str, gravity: float | None = None, torque_limits: Sequence[float] | None = None
) -> Robot:
    """The robot named by ``spec``: a URDF path, or an example-robot-data name.

    Raises
    ------
    RobotModelError
        If ``spec`` is neither an existing file nor a known name, or cannot be loaded.
    """
    limits = None if torque_limits is None else np.array(torque_limits, dtype=float)
    if limits is not None and limits.size == 1:
        limits = limits[0]
    if spec in EXAMPLE_ROBOTS and not Path(spec).exists():
        return Robot.from_example_robot_data(spec, gravity=gravity, torque_limits=limits)
    if not Path(spec).exists():
        raise RobotModelError(
            f"robot {spec!r} is neither a URDF file nor an example-robot-data name; give the "
            f"path of a .urdf file or one of {', '.join(sorted(EXAMPLE_ROBOTS))}"
        )
    return Robot.from_urdf(spec, gravity=gravity, torque_limits=limits)


def velocity_limits(values: list[str] | None) -> str | list[float] | None:
    """``--velocity-limit``'s value for :func:`lagbang.plan`'s ``velocity_limits``."""
    if values is None:
        return None
    if values == ["urdf"]:
        return "urdf"
    try:
        return [float(v) for v in values]
    except ValueError:
        raise _UsageError(
            f"--velocity-limit: expected 'urdf' or one number per joint, got {' '.join(values)}"
        ) from None
