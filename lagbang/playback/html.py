"""Export of a robot motion as one self-contained, offline HTML page."""

from __future__ import annotations

import logging
import os
from pathlib import Path

import pinocchio as pin
from numpy.typing import ArrayLike

from .._files import atomic_write, check_path
from .camera import framing_camera
from .motion import check_motion
from .scene import RobotScene
from .server import MeshcatServer

logger = logging.getLogger(__name__)


def write_html(
    path: str | os.PathLike[str],
    model: pin.Model,
    visual_model: pin.GeometryModel,
    times: ArrayLike,
    configurations: ArrayLike,
    *,
    fps: float = 30.0,
    loop: bool = True,
    camera_position: ArrayLike | None = None,
) -> Path:
    """Write an HTML page that plays the motion offline, with nothing to download.

    The page holds meshcat's viewer script, every mesh (STL, DAE, OBJ) and the motion
    as a meshcat animation that starts on load and can be paused and scrubbed in the
    viewer's "Animations" panel. A private meshcat server assembles the page
    (``Visualizer.static_html``) and is stopped before returning. The file is written
    atomically: readers see the old file or the complete new one.

    Parameters
    ----------
    path
        Destination file; its directory must exist.
    model
        Pinocchio model of the robot.
    visual_model
        Visual geometry of the robot.
    times
        Sample times, shape (N,), strictly increasing, in [s].
    configurations
        Configurations in Pinocchio's format, shape (N, nq).
    fps
        Key-frame rate of the animation, in [1/s].
    loop
        Whether the animation repeats forever, rather than playing once.
    camera_position
        Camera position, shape (3,), world frame, in [m]; the camera looks at the world
        origin. If omitted, the position that frames the whole motion
        (:func:`lagbang.playback.camera.framing_camera`).

    Returns
    -------
    :
        The path written.

    Raises
    ------
    InvalidInputError
        If the motion is invalid or ``path`` names no file in an existing directory.
    """
    destination = Path(check_path(path))  # before the meshcat server starts
    checked_times, checked_q = check_motion(model, times, configurations)
    with MeshcatServer() as server:
        scene = RobotScene(server.visualizer(), model, visual_model)
        scene.set_camera(
            framing_camera(model, checked_q, visual_model)
            if camera_position is None
            else camera_position
        )
        scene.display(checked_q[0])
        scene.set_animation(checked_times, checked_q, fps=fps, play=True, loop=loop)
        page = scene.visualizer.static_html()
    with atomic_write(destination, binary=True) as stream:
        stream.write(page.encode("utf-8"))
    logger.info("wrote %s (%d bytes)", destination, len(page))
    return destination
