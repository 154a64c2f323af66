"""Rest-to-rest motions with joint velocity limits (issue 18), shared by benchmark and tests.

One list, :data:`VELOCITY_MOTIONS`: ``benchmarks/bench_velocity_limits.py`` runs
lagbang, TOPP-RA and the direct transcription on each, and the tests of the
velocity-limited planner can load the same motions (the module needs only
numpy and lagbang)::

    spec = importlib.util.spec_from_file_location("velocity_motions", ROOT / "benchmarks"
                                                  / "velocity_motions.py")

Gravity is the robot's (``-9.81`` m/s² along ``-z``), torque limits the URDF
``effort`` ones. The UR5 and Panda motions use the URDF velocity limits (UR5
3.15/3.2 rad/s, Panda 2.175/2.61 rad/s); the two thesis robots of ``robots/``
ship 20 and 10 rad/s, which no thesis motion reaches, so their motions set lower
limits that bind (the torque-only optimum of each exceeds them):

- double pendulum, Ex. 5.4 (350/100 N·m, [0, 0] -> [-60°, 120°]): the torque-only
  optimum (t_f = 0.4600 s) peaks at 3.20 and 6.15 rad/s, so 2.5 and 4 rad/s bind
  on both joints (``pendulum-5.4``), and 4 and 6 rad/s on the elbow only, by 2.4 %
  (``pendulum-5.4-elbow``: a short velocity arc);
- r-theta arm, Ex. 5.2 (1 N·m, 1 N, [θ, r] = [0, 1] -> [π/2, 1]): the torque-only
  optimum (t_f = 1.9644 s) peaks at 2.15 rad/s and 0.52 m/s; the limits are
  1 rad/s and 0.3 m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from lagbang import Robot

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
#: Robots of example-robot-data (:meth:`lagbang.Robot.from_example_robot_data`); the
#: others are ``robots/<name>.urdf``.
EXAMPLE_ROBOT_DATA = ("ur5", "panda")


@dataclass(frozen=True)
class VelocityMotion:
    """A rest-to-rest motion of one robot with velocity limits.

    Attributes
    ----------
    name : str
        Short identifier (``"UR5-M1"``).
    robot : str
        ``"ur5"``, ``"panda"`` (example-robot-data) or a URDF of ``robots/``
        (``"double_pendulum"``, ``"r_theta"``).
    start, goal : tuple of float, length nv
        Joint positions [rad or m] in the robot's joint order.
    velocity_limits : tuple of float or None
        [rad/s or m/s] per joint; None for the URDF's ``<limit velocity>``.
    """

    name: str
    robot: str
    start: tuple[float, ...]
    goal: tuple[float, ...]
    velocity_limits: tuple[float, ...] | None = None

    @property
    def start_array(self) -> NDArray[np.float64]:
        return np.array(self.start, dtype=float)

    @property
    def goal_array(self) -> NDArray[np.float64]:
        return np.array(self.goal, dtype=float)

    def load_robot(self) -> Robot:
        """The :class:`lagbang.Robot` (gravity and torque limits of its URDF)."""
        if self.robot in EXAMPLE_ROBOT_DATA:
            return Robot.from_example_robot_data(self.robot)
        return Robot.from_urdf(ROBOTS_DIR / f"{self.robot}.urdf")

    def velocity_limit(self, robot: Robot) -> NDArray[np.float64]:
        """The limits [rad/s or m/s], shape (nv,): this motion's, else ``robot``'s URDF ones."""
        if self.velocity_limits is None:
            return np.array(robot.velocity_limit, dtype=float)
        return np.array(self.velocity_limits, dtype=float)


_UR5_ZERO = (0.0,) * 6
_PANDA_READY = (0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8)
_PANDA_BENT = (0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0)

#: Every motion of the velocity-limit benchmark, in the order of its table.
VELOCITY_MOTIONS: tuple[VelocityMotion, ...] = (
    VelocityMotion("UR5-M1", "ur5", _UR5_ZERO, (0.8, -0.6, 0.7, -0.4, 0.5, 1.0)),
    VelocityMotion(
        "UR5-M2", "ur5", (0.0, -1.2, 1.0, -0.5, 0.8, 0.3), (1.2, -0.2, 0.0, -1.5, 1.8, 1.5)
    ),
    VelocityMotion("UR5-M3", "ur5", _UR5_ZERO, (1.5, -1.0, 1.2, 0.0, 0.0, 0.0)),
    VelocityMotion(
        "UR5-M4", "ur5", (0.0, -1.57, 1.57, 0.0, 0.0, 0.0), (-1.0, -0.5, 0.5, 1.0, -1.0, 2.0)
    ),
    VelocityMotion("UR5-M5", "ur5", _UR5_ZERO, (0.3, 0.2, -0.2, 0.1, 0.0, 0.0)),
    VelocityMotion("Panda-P1", "panda", _PANDA_READY, (1.0, 0.3, 0.5, -1.2, 0.8, 2.8, -0.5)),
    VelocityMotion("Panda-P2", "panda", _PANDA_BENT, (-1.2, 0.8, -1.0, -2.5, 1.0, 1.0, 1.5)),
    VelocityMotion(
        "Panda-P3",
        "panda",
        (0.5, -0.5, 0.3, -2.0, -0.5, 1.5, 0.0),
        (-0.7, 0.6, -0.8, -0.8, 0.7, 2.7, 1.2),
    ),
    VelocityMotion("Panda-P4", "panda", _PANDA_READY, (0.3, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8)),
    VelocityMotion("Panda-P5", "panda", _PANDA_BENT, (1.5, 0.5, 1.5, -1.0, 1.5, 2.0, -1.5)),
    VelocityMotion(
        "pendulum-5.4",
        "double_pendulum",
        (0.0, 0.0),
        (-math.pi / 3, 2 * math.pi / 3),
        velocity_limits=(2.5, 4.0),
    ),
    VelocityMotion(
        "pendulum-5.4-elbow",
        "double_pendulum",
        (0.0, 0.0),
        (-math.pi / 3, 2 * math.pi / 3),
        velocity_limits=(4.0, 6.0),
    ),
    VelocityMotion(
        "r_theta-5.2",
        "r_theta",
        (0.0, 1.0),
        (math.pi / 2, 1.0),
        velocity_limits=(1.0, 0.3),
    ),
)
