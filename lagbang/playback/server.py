"""A meshcat server subprocess whose lifetime lagbang owns."""

from __future__ import annotations

import json
import logging
import os
import select
import signal
import subprocess
import sys
import threading
import time
import weakref
from pathlib import Path
from types import FrameType, TracebackType
from typing import Any

from ..exceptions import MeshcatServerError
from ._meshcat import connect, meshcat

logger = logging.getLogger(__name__)

_LAUNCHER = Path(__file__).with_name("_zmqserver.py")


def _stop_process_group(process: subprocess.Popen[bytes], grace: float) -> None:
    """SIGTERM the server's process group, then SIGKILL it after ``grace`` [s]."""
    if process.poll() is not None:
        return
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(process.pid, sig)
        except ProcessLookupError:
            break
        try:
            process.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            continue
        break
    process.wait()
    logger.debug("meshcat server %d stopped", process.pid)


class MeshcatServer:
    """A meshcat server on ``127.0.0.1``, stopped for sure when lagbang is done with it.

    Use it as a context manager. The server runs in its own process group and session;
    it is stopped (with its children) on leaving the ``with`` block, whether by normal
    exit, exception or :class:`KeyboardInterrupt`, and when this process receives
    SIGTERM while the server runs. On Linux the child also asks the kernel to kill it
    if its parent dies in any other way (``PR_SET_PDEATHSIG``), so a SIGKILL of this
    process leaves nothing behind either; that signal follows the *thread* that started
    the server, so start it from a thread that outlives its use.

    Both the ZeroMQ port and the web port are bound to ``127.0.0.1`` on free ports;
    nothing listens on other interfaces.

    Parameters
    ----------
    startup_timeout
        Longest wait for the server to report its addresses, in [s].
    reply_timeout
        Longest wait for each reply of the server to a client command, in [s].
    stop_timeout
        Time the server gets to exit after SIGTERM before it is killed, in [s].

    Examples
    --------
    >>> with MeshcatServer() as server:  # doctest: +SKIP
    ...     visualizer = server.visualizer()
    ...     print(server.web_url)
    """

    def __init__(
        self,
        *,
        startup_timeout: float = 30.0,
        reply_timeout: float = 10.0,
        stop_timeout: float = 2.0,
    ) -> None:
        self.startup_timeout = startup_timeout
        self.reply_timeout = reply_timeout
        self.stop_timeout = stop_timeout
        self._process: subprocess.Popen[bytes] | None = None
        self._finalizer: weakref.finalize | None = None
        self._clients: list[meshcat.Visualizer] = []
        self._zmq_url = ""
        self._web_url = ""
        self._previous_sigterm: Any = signal.SIG_DFL
        self._sigterm_installed = False
        self._sigterm_handler = self._on_sigterm

    @property
    def running(self) -> bool:
        """Whether the server subprocess is alive."""
        return self._process is not None and self._process.poll() is None

    @property
    def pid(self) -> int:
        """Process id of the server subprocess (also its process group id)."""
        return self._require_process().pid

    @property
    def web_url(self) -> str:
        """Address of the viewer page, ``http://127.0.0.1:<port>/static/``."""
        self._require_process()
        return self._web_url

    @property
    def zmq_url(self) -> str:
        """ZeroMQ address of the server, ``tcp://127.0.0.1:<port>``."""
        self._require_process()
        return self._zmq_url

    def start(self) -> MeshcatServer:
        """Start the server subprocess and wait until it serves.

        Returns
        -------
        :
            This server, for chaining.

        Raises
        ------
        MeshcatServerError
            If the server is already running, exits early or does not report its
            addresses within ``startup_timeout``.
        """
        if self._process is not None:
            raise MeshcatServerError(
                "this MeshcatServer was already started; create a new one instead"
            )
        read_fd, write_fd = os.pipe()
        try:
            self._process = subprocess.Popen(
                [
                    sys.executable,
                    "-P",
                    str(_LAUNCHER),
                    "--ready-fd",
                    str(write_fd),
                    "--parent-pid",
                    str(os.getpid()),
                ],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                pass_fds=(write_fd,),
                start_new_session=True,
            )
        finally:
            os.close(write_fd)
        self._finalizer = weakref.finalize(
            self, _stop_process_group, self._process, self.stop_timeout
        )
        try:
            report = self._read_report(read_fd, self._process)
        except BaseException:
            self.close()
            raise
        finally:
            os.close(read_fd)
        self._zmq_url, self._web_url = report["zmq_url"], report["web_url"]
        self._install_sigterm_handler()
        logger.info("meshcat server %d serving %s", self._process.pid, self._web_url)
        return self

    def visualizer(self) -> meshcat.Visualizer:
        """Connect a new meshcat client to this server.

        Returns
        -------
        :
            A ``meshcat.Visualizer`` rooted at ``/meshcat``; it is closed with the
            server.
        """
        self._require_process()
        client = connect(self._zmq_url, self._web_url, self.reply_timeout)
        self._clients.append(client)
        return client

    def close(self) -> None:
        """Stop the server and its children and close the clients. Idempotent."""
        self._restore_sigterm_handler()
        for client in self._clients:
            client.window.close()
        self._clients.clear()
        if self._finalizer is not None:
            self._finalizer()

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def _require_process(self) -> subprocess.Popen[bytes]:
        if self._process is None or self._process.poll() is not None:
            raise MeshcatServerError(
                "the meshcat server is not running; use it inside `with MeshcatServer() "
                "as server:` or call start() first"
            )
        return self._process

    def _read_report(self, read_fd: int, process: subprocess.Popen[bytes]) -> dict[str, str]:
        """Read the launcher's JSON line from ``read_fd`` until EOF or timeout."""
        deadline = time.monotonic() + self.startup_timeout
        chunks: list[bytes] = []
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise MeshcatServerError(
                    f"the meshcat server did not start within {self.startup_timeout:g} s; "
                    "raise startup_timeout or check `python -m meshcat.servers.zmqserver`"
                )
            readable, _, _ = select.select([read_fd], [], [], remaining)
            if not readable:
                continue
            chunk = os.read(read_fd, 65536)
            if not chunk:
                break
            chunks.append(chunk)
        text = b"".join(chunks).decode("utf-8").strip()
        if not text:
            raise MeshcatServerError(
                f"the meshcat server exited with code {process.wait()} before "
                "serving; check that meshcat, tornado and pyzmq import in "
                f"{sys.executable}"
            )
        report: dict[str, str] = json.loads(text)
        if "error" in report:
            raise MeshcatServerError(f"the meshcat server failed to bind: {report['error']}")
        return report

    def _install_sigterm_handler(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            logger.debug("not in the main thread: no SIGTERM handler for the server")
            return
        previous = signal.getsignal(signal.SIGTERM)
        if previous is signal.SIG_IGN:
            return
        self._previous_sigterm = signal.SIG_DFL if previous is None else previous
        signal.signal(signal.SIGTERM, self._sigterm_handler)
        self._sigterm_installed = True

    def _restore_sigterm_handler(self) -> None:
        if not self._sigterm_installed:
            return
        if signal.getsignal(signal.SIGTERM) is self._sigterm_handler:
            signal.signal(signal.SIGTERM, self._previous_sigterm)
        self._sigterm_installed = False

    def _on_sigterm(self, signum: int, frame: FrameType | None) -> None:
        """Stop the server, then let SIGTERM do what it did before we were started."""
        previous = self._previous_sigterm
        self.close()
        if callable(previous):
            previous(signum, frame)
            return
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
