"""The switching-time optimisers of thesis Chapters II-III and our default method."""

from .solve import METHODS, SwitchingTimeResult, solve_switching_times

__all__ = ["METHODS", "SwitchingTimeResult", "solve_switching_times"]
