"""The minimum-time structure search (:func:`minimum_time`).

``minimum_time.py`` is the public function; ``problem.py`` the state one search
shares (:class:`~lagbang.search.problem.Search`); ``transcription.py`` the global
phase (coarse direct transcriptions whose bang patterns are the first starts);
``starts.py`` the generated starts;
``rounds.py`` the rounds of one start, made of ``shortest.py`` (SLSQP on one
structure, simplify, polish) and ``repairs.py`` (what a failed certificate asks to
change); ``result.py`` the result; ``effort.py`` the effort levels and the report of
certified extremals.
"""

from .minimum_time import minimum_time
from .result import MinimumTimeResult, describe_structure

__all__ = ["MinimumTimeResult", "describe_structure", "minimum_time"]
