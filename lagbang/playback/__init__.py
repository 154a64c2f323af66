"""Playback of robot motions in meshcat: live in a browser, or as an offline HTML page.

Inputs are plain Pinocchio objects: a ``pin.Model``, its visual ``pin.GeometryModel``,
sample ``times`` of shape (N,) in [s] and ``configurations`` of shape (N, nq).
"""

from ..exceptions import MeshcatServerError
from .html import write_html
from .live import play
from .scene import RobotScene
from .server import MeshcatServer

__all__ = [
    "MeshcatServer",
    "MeshcatServerError",
    "RobotScene",
    "play",
    "write_html",
]
