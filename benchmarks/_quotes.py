"""Blocks of Markdown generated from a benchmark's committed JSON, and their formatting.

A document quotes a benchmark's figures between two HTML comments (:func:`markers`);
the script that renders the block rewrites it there (:func:`write_block`) and a test
checks that the committed document holds exactly what the committed JSON renders
(:func:`quoted`), so every figure in the docs names the run it comes from.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from lagbang._files import atomic_write


def markers(name: str, command: str) -> tuple[str, str]:
    """The begin and end markers of the block that quotes ``name`` (``"examples.json"``).

    The begin marker names the ``command`` that rewrites the block.
    """
    return f"<!-- {name}: begin ({command}) -->", f"<!-- {name}: end -->"


def _split(path: Path, begin: str, end: str) -> tuple[str, str, str]:
    """``path``'s text before ``begin``, between the markers, and after ``end``."""
    text = path.read_text()
    if begin not in text or end not in text.split(begin, 1)[1]:
        raise ValueError(f"{path} has no block {begin} ... {end}: add both markers where it goes")
    head, rest = text.split(begin, 1)
    block, tail = rest.split(end, 1)
    return head, block, tail


def quoted(path: Path, begin: str, end: str) -> str:
    """The block of ``path`` between ``begin`` and ``end``, without the newlines around it."""
    return _split(path, begin, end)[1].strip("\n")


def write_block(path: Path, begin: str, end: str, block: str) -> bool:
    """Replace the block of ``path`` between ``begin`` and ``end`` by ``block``.

    Returns True if the file changed. The file is replaced atomically.
    """
    head, old, tail = _split(path, begin, end)
    if old.strip("\n") == block:
        return False
    with atomic_write(path) as stream:
        stream.write(f"{head}{begin}\n{block}\n{end}{tail}")
    return True


def fmt(value: Any, spec: str) -> str:
    """``value`` formatted by ``spec``; a dash for a missing or non-finite value."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return format(value, spec)


def span(values: Iterable[float], spec: str) -> str:
    """``lo-hi`` of ``values`` formatted by ``spec``, one figure if both print alike."""
    values = list(values)
    lo, hi = format(min(values), spec), format(max(values), spec)
    return lo if lo == hi else f"{lo}-{hi}"


def listing(items: Iterable[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``; ``none`` for no items."""
    items = list(items)
    if not items:
        return "none"
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])} and {items[-1]}"


def met(ok: bool) -> str:
    """The verdict on a target."""
    return "met" if ok else "not met"
