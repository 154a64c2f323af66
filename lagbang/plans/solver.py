"""What the solver said of a plan, carried as one value from the search to
:class:`~lagbang.Plan`, into a plan file's ``solver`` object and back."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class SolverReport:
    """The search's own verdict on a plan, before the plan's limit checks.

    Attributes
    ----------
    status, message : str
        What :func:`lagbang.minimum_time` (or ``minimum_time_bounded``) reported.
    success : bool
        Whether the solver reached the goal.
    iterations : int
        Solver iterations.
    wall_time : float
        Solve time [s].
    """

    status: str
    message: str
    success: bool
    iterations: int
    wall_time: float

    @classmethod
    def of(cls, result: Any) -> SolverReport:
        """The report of a search result (anything with these five attributes)."""
        return cls(
            status=str(result.status),
            message=str(result.message),
            success=bool(result.success),
            iterations=int(result.iterations),
            wall_time=float(result.wall_time),
        )

    def to_json(self) -> dict[str, Any]:
        """The plan file's ``solver`` object."""
        return asdict(self)
