"""lagbang: time-optimal bang-bang controls by switching-time optimisation.

The method is the constrained switching-time iteration of *Determination of
Bang-Bang Controls for Large Nonlinear Systems* (the "thesis"), with Pinocchio
supplying robot dynamics and their analytic derivatives.
"""

import logging

from .batch import PlanFailure, plan_many
from .bounded import BoundedCertificate, StateBounds, certify_bounded, minimum_time_bounded
from .certificate import Certificate, ControlCertificate, certify
from .exceptions import (
    ExecutorError,
    InvalidInputError,
    InvalidScheduleError,
    LagbangError,
    LimitViolationError,
    MeshcatServerError,
    NumericalError,
    OutOfTime,
    OutputFileError,
    PlanFileError,
    RobotModelError,
)
from .linear import LinearSystem
from .optimize import (
    GaussNewtonOptions,
    ProjectionOptions,
    SwitchingTimeResult,
    solve_switching_times,
)
from .plans import LimitViolation, Plan, plan
from .robot import Robot
from .schedule import Schedule
from .search import MinimumTimeResult, minimum_time
from .simulate import Simulation, sample_states, simulate
from .status import Status
from .system import ControlAffineSystem

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "BoundedCertificate",
    "Certificate",
    "ControlAffineSystem",
    "ControlCertificate",
    "ExecutorError",
    "GaussNewtonOptions",
    "InvalidInputError",
    "InvalidScheduleError",
    "LagbangError",
    "LimitViolation",
    "LimitViolationError",
    "LinearSystem",
    "MeshcatServerError",
    "MinimumTimeResult",
    "NumericalError",
    "OutOfTime",
    "OutputFileError",
    "Plan",
    "PlanFailure",
    "PlanFileError",
    "ProjectionOptions",
    "Robot",
    "RobotModelError",
    "Schedule",
    "Simulation",
    "StateBounds",
    "Status",
    "SwitchingTimeResult",
    "certify",
    "certify_bounded",
    "minimum_time",
    "minimum_time_bounded",
    "plan",
    "plan_many",
    "sample_states",
    "simulate",
    "solve_switching_times",
]
