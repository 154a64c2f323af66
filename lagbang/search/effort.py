"""How hard :func:`lagbang.minimum_time` searches, and what it found: effort levels
and the report of the distinct certified extremals."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..exceptions import InvalidInputError
from ..schedule import Schedule


@dataclass(frozen=True)
class Effort:
    """A search effort level.

    Attributes
    ----------
    name : str
    starts : int
        Starts that reach the target to take through the structure rounds (the
        default of ``max_starts``).
    stop_at_certified : bool
        Whether the first certified extremal ends the search (``"quick"``,
        ``"global"``) or every start is taken and the fastest certified extremal kept
        (``"thorough"``).
    coarse_factors : tuple of float
        The global phase: coarse transcriptions solved from these multiples of the
        system's time scale, whose bang patterns are the first starts
        (:mod:`lagbang.search.transcription`); empty: none.
    after_unprovable : int or None
        Starts tried (reaching the target or not) after the first whose rounds end
        on a singular arc or chatter, while none is certified; None: no limit. Such
        an optimum has no bang-bang certificate, and the starts after it spent the
        rest of the budget failing to reach the target (docs/search-effort.md).
    """

    name: str
    starts: int
    stop_at_certified: bool
    coarse_factors: tuple[float, ...] = ()
    after_unprovable: int | None = None


#: ``after_unprovable`` of the quick and global levels (docs/tuning.md).
AFTER_UNPROVABLE = 12

#: The effort levels of ``minimum_time(effort=...)`` and ``plan(effort=...)``.
EFFORTS = {
    "quick": Effort("quick", starts=6, stop_at_certified=True, after_unprovable=AFTER_UNPROVABLE),
    "global": Effort(
        "global",
        starts=6,
        stop_at_certified=True,
        coarse_factors=(0.75, 1.0, 2.0),
        after_unprovable=AFTER_UNPROVABLE,
    ),
    "thorough": Effort(
        "thorough",
        starts=24,
        stop_at_certified=False,
        coarse_factors=(0.5, 0.75, 1.0, 1.5, 2.0, 3.0),
    ),
}

#: The default effort of :func:`lagbang.plan` (and the CLI): :func:`lagbang.minimum_time`'s
#: is ``"quick"``, whose thesis-size problems take milliseconds from generated starts
#: where the global phase would add tenths of a second (docs/search-effort.md).
PLAN_EFFORT = "global"


def effort_named(name: Any) -> Effort:
    """The :class:`Effort` called ``name``.

    Raises
    ------
    InvalidInputError
        If ``name`` is not one of :data:`EFFORTS`.
    """
    if not isinstance(name, str) or name not in EFFORTS:
        raise InvalidInputError("effort", f"must be one of {sorted(EFFORTS)}, got {name!r}")
    return EFFORTS[name]


@dataclass(frozen=True)
class Extremal:
    """A certified extremal the search found.

    Attributes
    ----------
    final_time : float
        :math:`t_f` [s].
    structure : str
        Signs of every arc of every control, e.g. ``"u1: -+ | u2: +-+"``.
    schedule : Schedule
    """

    final_time: float
    structure: str
    schedule: Schedule


def add_extremal(found: list[Extremal], extremal: Extremal, rtol: float = 1e-4) -> None:
    """Add ``extremal`` to ``found`` (kept sorted by :math:`t_f`) unless one of the
    same structure and :math:`t_f` within ``rtol`` is there."""
    for other in found:
        same_time = abs(other.final_time - extremal.final_time) <= rtol * other.final_time
        if other.structure == extremal.structure and same_time:
            return
    found.append(extremal)
    found.sort(key=lambda e: e.final_time)
