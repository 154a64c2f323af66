"""Output files: a regular file is replaced atomically, a special file is written through.

A regular file (or a path that does not exist yet) is never left half-written:
:func:`atomic_write` writes a temporary file in the *same directory* and renames
it over the target. A symlink keeps the link and has its target replaced. A path
that exists and is not a regular file (``/dev/stdout``, ``/dev/null``, a FIFO, a
terminal) cannot be replaced without breaking what it is, so it is written
through. A write that fails (``ENOSPC`` on ``/dev/full``, a closed pipe) is an
:class:`~lagbang.exceptions.OutputFileError`.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from .exceptions import InvalidInputError, OutputFileError

#: A regular file reached through here is an open file of a process, not one to replace:
#: ``/dev/stdout`` and ``/dev/fd/N`` link to ``/proc/self/fd/N``, which links to the file
#: the shell redirected the output to.
_OPEN_FILES = Path("/proc")
#: Symlinks followed before giving up (the kernel's own limit, ELOOP).
_MAX_LINKS = 40


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], binary: bool = False) -> Iterator[IO[Any]]:
    """Open a stream whose content replaces ``path`` only if the ``with`` block completes.

    For a regular file or a new path the stream writes a temporary file beside the
    target (UTF-8 text, or bytes if ``binary``); on success it is flushed, synced and
    renamed over the target, on any exception (``KeyboardInterrupt`` and
    ``SystemExit`` too) it is deleted and the target is left as it was. A symlink's
    target is replaced and the link kept; the new file keeps the old one's
    permissions. A special file (device, FIFO, ``/dev/stdout``) is written through.

    Raises
    ------
    InvalidInputError
        If ``path`` names no file (empty, a directory, a trailing slash) or its
        directory does not exist.
    OutputFileError
        If the file cannot be created or written (no space, no permission, ...).
    """
    name = check_path(path)
    if _special(name):
        with _written_through(name, binary) as stream:
            yield stream
        return
    target = Path(os.path.realpath(name))  # a symlink's target: the link stays
    temporary = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp")
    try:
        descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as error:
        raise _failed(name, error) from error
    try:
        stream = _stream(descriptor, binary)
        with stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        _keep_mode(target, temporary)
        os.replace(temporary, target)
    except OSError as error:
        temporary.unlink(missing_ok=True)
        raise _failed(name, error) from error
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def check_path(path: str | os.PathLike[str], name: str = "path") -> str:
    """``path`` as a string, if it can name an output file (before any work is done).

    Parameters
    ----------
    path
        The output file.
    name
        How the caller calls it in the error (``"--json"`` on the command line).

    Raises
    ------
    InvalidInputError
        If ``path`` is empty, a directory, ends with a slash, or its directory
        (a symlink's: its target's) does not exist.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise InvalidInputError(
            name, f"must be a file name (str or path), got {type(path).__name__}: {path!r}"
        )
    text = os.fspath(path)
    if not isinstance(text, str) or not text.strip():
        raise InvalidInputError(
            name, f"{text!r} names no file; give a file name such as plan.json"
        )
    if text.endswith(("/", os.sep)) or Path(text).name in ("", ".", ".."):
        raise InvalidInputError(
            name, f"{text!r} names a directory, not a file; add a file name such as plan.json"
        )
    if os.path.isdir(text):
        raise InvalidInputError(name, f"{text!r} is a directory; give a file inside it")
    directory = Path(os.path.realpath(text)).parent
    if not directory.is_dir():
        raise InvalidInputError(name, f"directory {directory} does not exist; create it first")
    return text


def _special(name: str) -> bool:
    """Whether the existing file ``name`` is not a regular file, or is reached through
    ``/proc`` (``/dev/stdout`` redirected to a file): not to be replaced."""
    try:
        mode = os.stat(name).st_mode  # through symlinks
    except FileNotFoundError:
        return False  # a new file (or a dangling symlink, whose target is created)
    except OSError:
        return True  # it exists but cannot be examined: write through, report errors
    if not stat.S_ISREG(mode):
        return True
    link = Path(os.path.abspath(name))
    for _ in range(_MAX_LINKS):
        if link.is_relative_to(_OPEN_FILES):
            return True
        if not link.is_symlink():
            return False
        link = Path(os.path.normpath(link.parent / os.readlink(link)))
    return True


def _stream(descriptor: int, binary: bool) -> IO[Any]:
    """A stream on an open descriptor: bytes, or UTF-8 text with newlines as written."""
    if binary:
        return os.fdopen(descriptor, "wb")
    return os.fdopen(descriptor, "w", encoding="utf-8", newline="")


@contextlib.contextmanager
def _written_through(name: str, binary: bool) -> Iterator[IO[Any]]:
    """A stream on the special file ``name`` itself, appending (a redirected stdout
    keeps what was printed before; devices and FIFOs ignore the offset)."""
    try:
        descriptor = os.open(name, os.O_WRONLY | os.O_APPEND)
    except OSError as error:
        raise _failed(name, error) from error
    try:
        stream = _stream(descriptor, binary)
        with stream:
            yield stream
            stream.flush()
    except OSError as error:
        raise _failed(name, error) from error


def _keep_mode(target: Path, temporary: Path) -> None:
    """Give ``temporary`` the permissions of the file it replaces, if there is one."""
    with contextlib.suppress(FileNotFoundError):
        os.chmod(temporary, stat.S_IMODE(target.stat().st_mode))


def _failed(name: str, error: OSError) -> OutputFileError:
    """The error of writing ``name``, from the ``OSError`` that stopped it."""
    return OutputFileError(name, error)
