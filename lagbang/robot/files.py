"""URDF files and example-robot-data: where a :class:`~lagbang.Robot`'s model comes from."""

from __future__ import annotations

import importlib.metadata
import logging
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pinocchio as pin

from ..exceptions import RobotModelError
from ._urdf_checks import check_urdf_elements

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class _ExampleRobot:
    """Where an example-robot-data robot lives and how it is prepared."""

    urdf: str  # relative to share/example-robot-data/robots
    locked_joints: tuple[str, ...] = ()  # locked at pinocchio.neutral


#: Fixed-base robots of example-robot-data 6 that :meth:`Robot.from_example_robot_data`
#: loads. Panda's two finger joints are locked closed (0 m) with
#: :func:`pinocchio.buildReducedModel`: they are a gripper, not part of the arm
#: motion, and left free they would need torques of their own; locked, their mass
#: rides on the hand. The double pendulums ship ``effort="0"``: pass ``torque_limits``.
EXAMPLE_ROBOTS: dict[str, _ExampleRobot] = {
    "double_pendulum": _ExampleRobot("double_pendulum_description/urdf/double_pendulum.urdf"),
    "double_pendulum_continuous": _ExampleRobot(
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf"
    ),
    "double_pendulum_simple": _ExampleRobot(
        "double_pendulum_description/urdf/double_pendulum_simple.urdf"
    ),
    "panda": _ExampleRobot(
        "panda_description/urdf/panda.urdf",
        locked_joints=("panda_finger_joint1", "panda_finger_joint2"),
    ),
    "ur3": _ExampleRobot("ur_description/urdf/ur3_robot.urdf"),
    "ur5": _ExampleRobot("ur_description/urdf/ur5_robot.urdf"),
    "ur10": _ExampleRobot("ur_description/urdf/ur10_robot.urdf"),
}


def example_robot_data_share() -> Path:
    """The ``share`` folder of the installed example-robot-data (holds ``example-robot-data/``).

    Raises
    ------
    RobotModelError
        If example-robot-data is not installed or has no robots folder.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotModelError(
            "example-robot-data is not installed: install it by `pip install example-robot-data`"
        ) from exc
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / "example-robot-data" / "robots").is_dir():
        raise RobotModelError(
            f"example-robot-data has no robots folder under {share}; reinstall it by "
            "`pip install --force-reinstall example-robot-data`"
        )
    return share


def check_urdf_file(path: Path, locked_joints: Sequence[str] = ()) -> None:
    """Fail with a clear message before Pinocchio sees a missing or malformed file, or
    one that describes no physical robot (``locked_joints`` may mimic others)."""
    if not path.is_file():
        raise RobotModelError(f"URDF file {path} does not exist; pass the path of a .urdf file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise RobotModelError(
            f"URDF file {path} is not well-formed XML ({exc}); fix the XML syntax"
        ) from exc
    if root.tag != "robot":
        raise RobotModelError(
            f"URDF file {path} has root element <{root.tag}>; a URDF's root must be <robot>"
        )
    check_urdf_elements(root, path, locked_joints)


def load_urdf(
    path: Path, package_dirs: Sequence[str | Path], locked_joints: Sequence[str] = ()
) -> tuple[pin.Model, pin.GeometryModel | None]:
    """Build the kinematic model and, if its meshes resolve, the visual geometry."""
    check_urdf_file(path, locked_joints)
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (ValueError, RuntimeError) as exc:
        raise RobotModelError(f"Pinocchio cannot read {path}: {exc}; fix the URDF") from exc
    dirs = [str(d) for d in package_dirs]
    try:
        visual = pin.buildGeomFromUrdf(
            model, str(path), pin.GeometryType.VISUAL, package_dirs=dirs
        )
    except (ValueError, RuntimeError) as exc:
        logger.warning("no visual model for %s (%s); pass package_dirs to find meshes", path, exc)
        visual = None
    if locked_joints:
        ids = [model.getJointId(name) for name in locked_joints]
        q0 = pin.neutral(model)
        if visual is None:
            model = pin.buildReducedModel(model, ids, q0)
        else:
            model, (visual,) = pin.buildReducedModel(model, [visual], ids, q0)
    return model, visual
