"""A fingerprint of a robot's dynamics, stored in plan files to recognise the robot.

Two robots with the same joint names may still differ in every mass and
length; a plan made for one does not move the other to its goal. The
fingerprint hashes what the equations of motion depend on: the kinematic tree
(parent of every joint, its Pinocchio type, placement and motion subspace,
hence its axis) and the inertia of every body (mass, centre of mass,
rotational inertia), plus the rotor armature. Gravity, torque bounds and joint
limits are not in it: plan files store those as fields of their own.

Values are rounded to :data:`SIGNIFICANT_DIGITS` (and to :data:`DECIMALS`
decimals, so that round-off around zero does not count) before hashing: the
fingerprint does not depend on the last bits of URDF parsing, and whitespace,
comments, link names or visual meshes of the URDF do not change it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable

import numpy as np
import pinocchio as pin

from .model import Robot

#: Significant digits of each value hashed by :func:`robot_fingerprint`.
SIGNIFICANT_DIGITS = 12
#: Decimals [SI units] to which each value is rounded before that.
DECIMALS = 12


def _numbers(values: Iterable[float]) -> str:
    rounded = (round(float(v), DECIMALS) + 0.0 for v in values)  # + 0.0: no "-0"
    return ",".join(f"{v:.{SIGNIFICANT_DIGITS}g}" for v in rounded)


def robot_fingerprint(robot: Robot) -> str:
    """``"sha256:<hex>"`` of the dynamics of ``robot`` (see the module docstring)."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    parts = [f"nq={model.nq};nv={model.nv}", f"armature={_numbers(model.armature)}"]
    for i in range(1, model.njoints):
        parts.append(
            ";".join(
                (
                    model.joints[i].shortname(),
                    f"parent={model.parents[i]}",
                    f"placement={_numbers(np.ravel(model.jointPlacements[i].homogeneous))}",
                    f"subspace={_numbers(np.ravel(data.joints[i].S))}",
                    f"inertia={_numbers(model.inertias[i].toDynamicParameters())}",
                )
            )
        )
    digest = hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()
    return f"sha256:{digest}"
