"""Generated C compiled by the system's C compiler into a shared library, cached by its hash.

The library of a source lives at ``<cache>/<sha256 of compiler, flags and
source>.so``, so a system built twice (or in another process) is compiled once.
``<cache>`` is ``$LAGBANG_CACHE_DIR``, else ``$XDG_CACHE_HOME/lagbang/symbolic``,
else ``~/.cache/lagbang/symbolic``. The compiler is ``$LAGBANG_CC``, else
``$CC``, else the first of ``cc``, ``gcc`` and ``clang`` on the ``PATH``. A
library is written under a temporary name in the cache folder and renamed into
place, so a concurrent build or an interrupted one never leaves a torn file.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import secrets
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

from ..exceptions import CompilationError

#: Optimisation as the extension's (CMake's Release); IEEE arithmetic kept (no fast-math).
FLAGS = ("-O3", "-std=c99", "-fPIC", "-shared")
#: Seconds a compilation may take before it counts as failed.
TIMEOUT = 300.0


def find_compiler() -> list[str] | None:
    """The C compiler command (``$LAGBANG_CC``, ``$CC``, ``cc``, ``gcc``, ``clang``), or None."""
    for variable in ("LAGBANG_CC", "CC"):
        command = shlex.split(os.environ.get(variable, ""))
        if command and shutil.which(command[0]):
            return command
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name)
        if found:
            return [found]
    return None


def cache_dir() -> Path:
    """The folder of the compiled libraries (created on first use)."""
    explicit = os.environ.get("LAGBANG_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "lagbang" / "symbolic"


def compiled_library(source: str, compiler: list[str]) -> Path:
    """The shared library of the C ``source``, compiled by ``compiler`` unless cached.

    Raises
    ------
    CompilationError
        If the cache folder cannot be written or the compiler fails (its output is
        in the message).
    """
    key = hashlib.sha256("\0".join([*compiler, *FLAGS, source]).encode()).hexdigest()
    folder = cache_dir()
    library = folder / f"{key}.so"
    if library.is_file():
        return library
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CompilationError(
            f"cannot create the cache folder {folder} ({exc.strerror}): set LAGBANG_CACHE_DIR "
            "to a writable folder"
        ) from exc
    partial = folder / f".{key}.{secrets.token_hex(4)}.tmp"
    with tempfile.TemporaryDirectory(prefix="lagbang-") as scratch:
        path = Path(scratch) / f"{key}.c"
        path.write_text(source)
        command = [*compiler, *FLAGS, "-o", str(partial), str(path), "-lm"]
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise CompilationError(
                f"the C compiler {shlex.join(command)} did not run ({exc}): set LAGBANG_CC to "
                "a working C compiler, or pass backend='numpy'"
            ) from exc
    if done.returncode != 0:
        partial.unlink(missing_ok=True)
        raise CompilationError(
            f"the C compiler {shlex.join(command)} failed:\n{done.stderr.strip()}\nset LAGBANG_CC "
            "to a working C compiler, or pass backend='numpy'"
        )
    os.replace(partial, library)
    return library


def function_addresses(library: ctypes.CDLL, names: list[str]) -> list[int]:
    """The addresses of the C functions ``names`` of a loaded ``library``."""
    addresses = []
    for name in names:
        address = ctypes.cast(getattr(library, name), ctypes.c_void_p).value
        if not address:
            raise CompilationError(f"{name} has no address in {library._name}")
        addresses.append(address)
    return addresses
