"""Real-time playback of a robot motion in a live meshcat viewer."""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..exceptions import InvalidInputError
from .camera import framing_camera
from .motion import check_motion, interpolate
from .scene import RobotScene
from .server import MeshcatServer

logger = logging.getLogger(__name__)


def play(
    model: pin.Model,
    visual_model: pin.GeometryModel,
    times: ArrayLike,
    configurations: ArrayLike,
    *,
    loop: bool = True,
    speed: float = 1.0,
    fps: float = 30.0,
    server: MeshcatServer | None = None,
    on_ready: Callable[[str], None] | None = None,
) -> None:
    """Play a motion in real time in a meshcat viewer, looping until Ctrl-C.

    The robot is loaded with Pinocchio's ``MeshcatVisualizer`` and the camera placed to
    frame the whole motion (:func:`lagbang.playback.camera.framing_camera`; the user
    can still orbit and zoom); the motion is also sent
    as one meshcat animation (not started), which the viewer's "Animations" panel can
    play or scrub; while this loop runs it moves the robot between scrubs.

    Parameters
    ----------
    model
        Pinocchio model of the robot.
    visual_model
        Visual geometry of the robot.
    times
        Sample times, shape (N,), strictly increasing, in [s].
    configurations
        Configurations in Pinocchio's format, shape (N, nq).
    loop
        Repeat the motion until interrupted; if false, play it once and return.
    speed
        Playback rate relative to real time (2.0 plays twice as fast).
    fps
        Rate at which poses are sent to the viewer, in [1/s].
    server
        Server to draw in. If omitted, a private :class:`MeshcatServer` is started and
        stopped before returning (also on Ctrl-C).
    on_ready
        Called with the viewer's URL once the robot is drawn and before the motion
        starts; the URL is also logged at INFO level. This function prints nothing.

    Raises
    ------
    InvalidInputError
        If the motion's shapes or values are wrong, or ``speed``/``fps`` is not
        positive.
    KeyboardInterrupt
        On Ctrl-C, after a private server has been stopped.
    """
    checked_times, checked_q = check_motion(model, times, configurations)
    for name, value in (("speed", speed), ("fps", fps)):
        if not (np.isfinite(value) and value > 0.0):
            raise InvalidInputError(name, f"must be positive and finite, got {value}")
    owner = MeshcatServer() if server is None else contextlib.nullcontext(server)
    with owner as active_server:
        _play(
            active_server,
            model,
            visual_model,
            checked_times,
            checked_q,
            loop=loop,
            speed=speed,
            fps=fps,
            on_ready=on_ready,
        )


def _play(
    server: MeshcatServer,
    model: pin.Model,
    visual_model: pin.GeometryModel,
    times: np.ndarray,
    configurations: np.ndarray,
    *,
    loop: bool,
    speed: float,
    fps: float,
    on_ready: Callable[[str], None] | None,
) -> None:
    scene = RobotScene(server.visualizer(), model, visual_model)
    scene.set_camera(framing_camera(model, configurations, visual_model))
    scene.display(configurations[0])
    scene.set_animation(times, configurations, fps=fps, play=False, loop=loop)
    logger.info("playing %.3f s of motion at %s", times[-1] - times[0], server.web_url)
    if on_ready is not None:
        on_ready(server.web_url)
    duration = (times[-1] - times[0]) / speed
    frame_period = 1.0 / fps
    while True:
        start = time.monotonic()
        elapsed = 0.0
        while elapsed < duration:
            t = np.array([times[0] + speed * elapsed])
            scene.display(interpolate(model, times, configurations, t)[0])
            time.sleep(max(0.0, frame_period - (time.monotonic() - start - elapsed)))
            elapsed = time.monotonic() - start
        scene.display(configurations[-1])
        if not loop:
            return
