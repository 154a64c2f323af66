"""Many plans at once, on local processes or a Dask cluster (:func:`plan_many`).

``lagbang batch`` (:mod:`lagbang.batch.command`) runs a CSV of queries into a
JSON Lines file that an interrupted run resumes; ``docs/batch.md`` has the formats.
"""

from .many import plan_many, plans_as_completed
from .worker import FailureStatus, PlanFailure, Query

__all__ = ["FailureStatus", "PlanFailure", "Query", "plan_many", "plans_as_completed"]
