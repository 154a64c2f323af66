"""The switching-time optimisers of thesis Chapters II-III and our default method."""

from .options import GaussNewtonOptions, ProjectionOptions
from .solve import METHODS, SwitchingTimeResult, solve_switching_times

__all__ = [
    "METHODS",
    "GaussNewtonOptions",
    "ProjectionOptions",
    "SwitchingTimeResult",
    "solve_switching_times",
]
