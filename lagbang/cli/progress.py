"""The spinner ``lagbang`` shows on a terminal while it solves."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from typing import TextIO

#: Frames of the progress indicator.
_SPINNER = "|/-\\"


@contextlib.contextmanager
def progress(label: str, stream: TextIO) -> Iterator[Callable[[str], None]]:
    """Show a spinner, the elapsed time and the latest status line on a terminal ``stream``.

    Yields the function that sets the status line (the solver's ``progress``
    callback); on anything but a terminal nothing is shown.
    """
    latest = [""]
    if not stream.isatty():
        yield latest.append
        return
    done = threading.Event()
    start = time.monotonic()

    def spin() -> None:
        frame = 0
        while not done.wait(0.1):
            elapsed = time.monotonic() - start
            spinner = _SPINNER[frame % len(_SPINNER)]
            stream.write(f"\r\033[K{label} {spinner} {elapsed:.1f} s  {latest[-1]}")
            stream.flush()
            frame += 1
        stream.write("\r\033[K")
        stream.flush()

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield latest.append
    finally:
        done.set()
        thread.join()
