"""Entry point of the meshcat server subprocess, bound to the loopback interface only.

meshcat's own ``python -m meshcat.servers.zmqserver`` binds its web port on every
interface (``web_url`` says ``127.0.0.1`` but tornado listens on ``0.0.0.0``) and has no
option to change that. This launcher runs the same bridge with both the ZeroMQ socket and
the HTTP/websocket port bound to ``127.0.0.1`` on free ephemeral ports.

It is started by :class:`lagbang.playback.server.MeshcatServer` as a script
(``python -P _zmqserver.py``) so that the child does not import lagbang, numpy or
Pinocchio. It writes one JSON line, ``{"zmq_url": ..., "web_url": ...}`` or
``{"error": ...}``, to the file descriptor given by ``--ready-fd`` and closes it; its
stdout and stderr, where meshcat prints a line per browser connection, are discarded by
the parent.
"""

from __future__ import annotations

import argparse
import ctypes
import importlib.util
import json
import os
import signal
import sys
import types
import warnings
from typing import Any

import tornado.httpserver
import tornado.netutil
import tornado.web
import zmq


def _skip_meshcat_init() -> None:
    """Register ``meshcat`` as a bare package so its ``__init__`` is not run here.

    ``meshcat/__init__.py`` imports the client (IPython, Pillow, umsgpack), about a
    second of start-up this server process does not need.
    """
    spec = importlib.util.find_spec("meshcat")
    if spec is None or spec.submodule_search_locations is None:
        return  # let the import below fail with its usual message
    package = types.ModuleType("meshcat")
    package.__path__ = list(spec.submodule_search_locations)
    sys.modules.setdefault("meshcat", package)


_skip_meshcat_init()
with warnings.catch_warnings():
    # meshcat imports zmq.eventloop.ioloop, deprecated since pyzmq 17.
    warnings.simplefilter("ignore", DeprecationWarning)
    from meshcat.servers.zmqserver import (
        VIEWER_HTML,
        VIEWER_ROOT,
        StaticFileHandlerNoCache,
        WebSocketHandler,
        ZMQWebSocketBridge,
    )

LOOPBACK = "127.0.0.1"
_PR_SET_PDEATHSIG = 1


class _LoopbackApplication(tornado.web.Application):
    """Tornado application whose ``listen`` binds ``127.0.0.1`` and records the port."""

    bound_port: int = 0

    def listen(
        self, port: int, address: str | None = None, **kwargs: Any
    ) -> tornado.httpserver.HTTPServer:
        sockets = tornado.netutil.bind_sockets(port, address=LOOPBACK)
        server = tornado.httpserver.HTTPServer(self, **kwargs)
        server.add_sockets(sockets)
        self.bound_port = sockets[0].getsockname()[1]
        return server


class _LoopbackBridge(ZMQWebSocketBridge):
    """meshcat's ZeroMQ-to-websocket bridge, serving on the loopback interface only."""

    def make_app(self) -> _LoopbackApplication:
        return _LoopbackApplication(
            [
                (
                    r"/static/(.*)",
                    StaticFileHandlerNoCache,
                    {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML},
                ),
                (r"/", WebSocketHandler, {"bridge": self}),
            ]
        )


def _die_with_parent(parent_pid: int) -> None:
    """Ask Linux to send us SIGTERM when the parent dies, even by SIGKILL."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        sys.exit(0)


def main(argv: list[str] | None = None) -> int:
    """Start the bridge, report its URLs on ``--ready-fd`` and serve until killed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ready-fd", type=int, required=True)
    parser.add_argument("--parent-pid", type=int, required=True)
    args = parser.parse_args(argv)
    _die_with_parent(args.parent_pid)
    with os.fdopen(args.ready_fd, "w") as ready:
        try:
            bridge = _LoopbackBridge(zmq_url=f"tcp://{LOOPBACK}:*", port=0)
        except (OSError, zmq.ZMQError) as error:
            ready.write(json.dumps({"error": f"{type(error).__name__}: {error}"}) + "\n")
            return 1
        bridge.zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
        bridge.fileserver_port = bridge.app.bound_port
        bridge.web_url = f"http://{LOOPBACK}:{bridge.fileserver_port}/static/"
        ready.write(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}) + "\n")
    bridge.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
