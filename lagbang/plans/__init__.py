"""Point-to-point motion plans of a robot (:func:`plan`, :class:`Plan`).

``planner.py`` is :func:`plan`; ``motion.py`` the :class:`Plan` it returns;
``limits.py`` the joint-limit checks along a trajectory; ``sampling.py`` the sample
times; ``files.py`` the JSON, CSV and ROS forms of a plan, ``fields.py`` reads a plan
file's fields with their types checked, ``recheck.py`` re-simulates and re-certifies
a plan read from a file and ``check.py`` holds what that found; ``solver.py`` is what
the search reported (:class:`SolverReport`); ``plots.py`` draws a plan.
"""

from .limits import LimitViolation
from .motion import Plan
from .planner import plan
from .solver import SolverReport

__all__ = ["LimitViolation", "Plan", "SolverReport", "plan"]
