"""Atomic file writes: a file being written is never left half-written."""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from .exceptions import InvalidInputError


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], binary: bool = False) -> Iterator[IO[Any]]:
    """Open a stream whose content replaces ``path`` only if the ``with`` block completes.

    The stream writes a temporary file beside ``path`` (UTF-8 text, or bytes if
    ``binary``); on success it is flushed, synced and renamed over ``path``, on
    any exception it is deleted and ``path`` is left as it was.

    Raises
    ------
    InvalidInputError
        If the directory of ``path`` does not exist.
    """
    destination = Path(path)
    if not destination.parent.is_dir():
        raise InvalidInputError(
            "path", f"directory {destination.parent} does not exist; create it first"
        )
    temporary = destination.with_name(f".{destination.name}.{secrets.token_hex(4)}.tmp")
    descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        stream = (
            os.fdopen(descriptor, "wb")
            if binary
            else os.fdopen(descriptor, "w", encoding="utf-8", newline="")
        )
        with stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, destination)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
