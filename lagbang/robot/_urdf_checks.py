"""Checks of a URDF's elements that Pinocchio accepts but that no physical robot has.

Pinocchio reads a negative mass, an inertia that is not positive
semi-definite, a zero joint axis or a NaN limit without complaint; the
planner then fails far from the cause ("dynamics not finite at x0"). These
checks name the link or joint and the attribute instead. ``<mimic>`` joints
are refused too: :class:`lagbang.Robot` gives every joint its own torque, so
planning a mimic joint as a free one would silently ignore the coupling.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Collection
from pathlib import Path

import numpy as np

from ..exceptions import RobotModelError

#: URDF joint types with one degree of freedom (``fixed`` joints move nothing).
MOVABLE = ("revolute", "continuous", "prismatic")
#: Relative tolerance [-] on the eigenvalues of a rotational inertia: the smallest may
#: be this much of the largest below zero (round-off in a URDF's printed values).
INERTIA_RTOL = 1e-9


def _numbers(element: ET.Element, attribute: str, count: int, where: str) -> list[float] | None:
    """The ``count`` numbers of ``element``'s ``attribute`` (None if it is absent)."""
    text = element.get(attribute)
    if text is None:
        return None
    try:
        values = [float(item) for item in text.split()]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise RobotModelError(
            f"{where}: <{element.tag} {attribute}={text!r}> must be {count} finite number(s); "
            "fix the URDF"
        )
    return values


def _check_inertial(link: ET.Element, path: Path) -> None:
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return
    where = f"URDF {path}, link {name!r}"
    origin = inertial.find("origin")
    if origin is not None:
        _numbers(origin, "xyz", 3, where)
        _numbers(origin, "rpy", 3, where)
    mass_element = inertial.find("mass")
    if mass_element is not None:
        mass = _numbers(mass_element, "value", 1, where)
        if mass is not None and mass[0] < 0.0:
            raise RobotModelError(
                f"{where} has mass {mass[0]!r} kg; a mass must be >= 0 kg: fix <mass value>"
            )
    inertia = inertial.find("inertia")
    if inertia is None:
        return
    keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    values = {key: (_numbers(inertia, key, 1, where) or [0.0])[0] for key in keys}
    matrix = np.array(
        [
            [values["ixx"], values["ixy"], values["ixz"]],
            [values["ixy"], values["iyy"], values["iyz"]],
            [values["ixz"], values["iyz"], values["izz"]],
        ]
    )
    eigenvalues = np.linalg.eigvalsh(matrix)
    if eigenvalues[0] < -INERTIA_RTOL * max(abs(eigenvalues[-1]), 1e-300):
        raise RobotModelError(
            f"{where} has an inertia that is not positive semi-definite (principal moments "
            f"{', '.join(f'{e:.6g}' for e in eigenvalues)} kg·m²), which no body has: fix "
            "<inertia ixx ixy ixz iyy iyz izz>"
        )


def _check_joint(joint: ET.Element, path: Path, locked: Collection[str]) -> None:
    name = joint.get("name")
    kind = joint.get("type")
    where = f"URDF {path}, joint {name!r}"
    if kind not in MOVABLE:
        return
    mimic = joint.find("mimic")
    if mimic is not None and name not in locked:
        raise RobotModelError(
            f"{where} mimics joint {mimic.get('joint')!r} (<mimic>), which lagbang does not "
            "support: it plans every joint with a torque of its own. Remove the <mimic> "
            "element to plan the joint independently, or make it a fixed joint"
        )
    axis = joint.find("axis")
    if axis is not None:
        xyz = _numbers(axis, "xyz", 3, where)
        squared = None if xyz is None else sum(v * v for v in xyz)
        if xyz is not None and not (squared is not None and 0.0 < squared < math.inf):
            what = "an axis too long or short to normalise" if any(xyz) else "the zero axis"
            raise RobotModelError(
                f"{where} has {what} <axis xyz={axis.get('xyz')!r}>; give the direction it "
                'turns or slides along as a unit vector, e.g. xyz="0 0 1"'
            )
    limit = joint.find("limit")
    if limit is None:
        return
    for attribute in ("lower", "upper", "effort", "velocity"):
        value = _numbers(limit, attribute, 1, where)
        if value is not None and attribute in ("effort", "velocity") and value[0] < 0.0:
            raise RobotModelError(
                f"{where} has <limit {attribute}={limit.get(attribute)!r}>; an {attribute} "
                "limit must be >= 0 (0: none): fix the URDF"
            )


def check_urdf_elements(root: ET.Element, path: Path, locked: Collection[str] = ()) -> None:
    """Raise :class:`RobotModelError` on the first physically impossible element of ``root``.

    Parameters
    ----------
    root
        The ``<robot>`` element.
    path
        The URDF file, for the message.
    locked
        Joints that will be locked (removed from the model): they may mimic others.

    Raises
    ------
    RobotModelError
        A negative or non-finite mass, a rotational inertia that is not positive
        semi-definite, a non-finite or zero joint axis, a non-finite limit, a
        negative effort or velocity limit, or a ``<mimic>`` on a movable joint;
        the message names the link or joint.
    """
    for link in root.iter("link"):
        _check_inertial(link, path)
    for joint in root.iter("joint"):
        _check_joint(joint, path, locked)
