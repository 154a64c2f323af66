"""Guarded access to meshcat 0.3.2: a quiet import and a client that can be closed.

Two traps of meshcat 0.3.2 are handled here:

- ``import meshcat`` emits a :class:`DeprecationWarning` (it imports
  ``zmq.eventloop.ioloop``); it is silenced for that import only, which is also where
  ``pinocchio.visualize`` (which imports meshcat) is first imported.
- ``meshcat.Visualizer.close()`` raises (``ViewerWindow`` has no ``close``), its window
  prints the URL on creation, and a ``recv`` on its ZeroMQ socket blocks forever when the
  server is gone. :class:`ClientWindow` connects to a running server without printing,
  bounds every reply by a timeout and can be closed.
"""

from __future__ import annotations

import warnings
from typing import Any

import zmq

from ..exceptions import MeshcatServerError

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.animation
    import meshcat.visualizer
    from pinocchio.visualize import MeshcatVisualizer  # imports meshcat too
    from pinocchio.visualize.meshcat_visualizer import DaeMeshGeometry

__all__ = ["ClientWindow", "DaeMeshGeometry", "MeshcatVisualizer", "connect", "meshcat"]


class ClientWindow(meshcat.visualizer.ViewerWindow):
    """ZeroMQ client of a meshcat server that someone else started.

    Parameters
    ----------
    zmq_url
        ZeroMQ address of the server, e.g. ``"tcp://127.0.0.1:6000"``.
    web_url
        Address of the server's web page.
    reply_timeout
        Longest wait for each reply of the server, in [s].
    """

    def __init__(self, zmq_url: str, web_url: str, reply_timeout: float) -> None:
        # The parent __init__ is skipped on purpose: it prints the URL, may start a
        # server and asks for the URL with an unbounded recv.
        self.server_proc = None
        self.zmq_url = zmq_url
        self.web_url = web_url
        self._timeout_ms = max(1, round(1000.0 * reply_timeout))
        self.connect_zmq()

    def connect_zmq(self) -> None:
        self.zmq_socket = self.context.socket(zmq.REQ)
        self.zmq_socket.setsockopt(zmq.LINGER, 0)
        self.zmq_socket.setsockopt(zmq.RCVTIMEO, self._timeout_ms)
        self.zmq_socket.setsockopt(zmq.SNDTIMEO, self._timeout_ms)
        self.zmq_socket.connect(self.zmq_url)

    def send(self, command: Any) -> None:
        try:
            super().send(command)
        except zmq.Again as error:
            raise self._no_reply() from error

    def get_scene(self) -> str:
        try:
            scene: str = super().get_scene()
        except zmq.Again as error:
            raise self._no_reply() from error
        return scene

    def close(self) -> None:
        """Close the ZeroMQ socket; the server keeps running."""
        self.zmq_socket.close(linger=0)

    def _no_reply(self) -> MeshcatServerError:
        return MeshcatServerError(
            f"the meshcat server at {self.zmq_url} did not answer within "
            f"{self._timeout_ms / 1000.0:g} s; check that it is still running, or raise "
            "reply_timeout of MeshcatServer"
        )


def connect(zmq_url: str, web_url: str, reply_timeout: float) -> meshcat.Visualizer:
    """Return a ``meshcat.Visualizer`` talking to the server at ``zmq_url``.

    Parameters
    ----------
    zmq_url
        ZeroMQ address of the server.
    web_url
        Address of the server's web page.
    reply_timeout
        Longest wait for each reply of the server, in [s].

    Returns
    -------
    :
        A visualizer rooted at ``/meshcat``; close it with ``visualizer.window.close()``.
    """
    return meshcat.Visualizer(window=ClientWindow(zmq_url, web_url, reply_timeout))
