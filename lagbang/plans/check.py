"""What re-checking a plan read from a file found (:func:`lagbang.plans.recheck.recheck_plan`).

A plan file is evidence, not a verdict: its schedule, start, goal, gravity and
torque limits are re-simulated on the robot it names, and the terminal error,
the joint-limit checks and the Pontryagin certificate are recomputed. The
verdict of the loaded :class:`~lagbang.Plan` is the :class:`PlanCheck`'s.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

#: Largest ``|X(t_f) - X_d|`` (max norm, state units) of a plan that reaches its goal;
#: the default ``target_tol`` of :func:`lagbang.certify`, which ``minimum_time`` applies.
DEFAULT_GOAL_TOL = 1e-6


class CheckStatus(enum.StrEnum):
    """Verdict of re-checking a plan file."""

    #: Reaches the goal on the robot the file names, that robot is the one the plan
    #: was made for, and the certificate holds.
    CERTIFIED = "certified"
    #: Reaches the goal on the same robot, but the certificate fails.
    NOT_CERTIFIED = "not_certified"
    #: Re-simulated, the schedule does not end at the goal (or diverges).
    GOAL_MISSED = "goal_missed"
    #: Reaches the goal, but on a robot other than the one the plan was made for.
    ROBOT_CHANGED = "robot_changed"
    #: The wall-time budget ran out before the re-check was done: nothing is verified.
    TIME_LIMIT = "time_limit"
    #: A plan of 0 s whose start is its goal (on the same robot): nothing to certify.
    AT_TARGET = "at_target"


@dataclass(frozen=True)
class PlanCheck:
    """Outcome of re-checking a plan read from a file.

    Attributes
    ----------
    status : CheckStatus
    success : bool
        True only for :attr:`CheckStatus.CERTIFIED` and :attr:`CheckStatus.AT_TARGET`.
    message : str
        What was recomputed and, unless certified, what differs and what to do.
    goal_error : float
        ``max |X(t_f) - X_d|`` re-simulated (state units; inf if the simulation
        diverged or ran out of time).
    goal_tol : float
        The bound on ``goal_error`` applied.
    claimed_status : str
        The verdict the file stored.
    claimed_terminal_error : ndarray, shape (2 nv,)
        The terminal error the file stored.
    robot_differences : tuple of str
        How the robot differs from the one the plan was made for (fingerprint,
        gravity, torque limits, joint limits); empty when it is the same.
    fingerprint_checked : bool
        False for files of format ``lagbang.plan/1`` or ``/2``, which store no
        fingerprint (the re-simulation alone decides for them).
    """

    status: CheckStatus
    message: str
    goal_error: float
    goal_tol: float
    claimed_status: str
    claimed_terminal_error: NDArray[np.float64]
    robot_differences: tuple[str, ...]
    fingerprint_checked: bool

    @property
    def success(self) -> bool:
        """True only when the plan is certified on the robot it was made for (or is a
        plan of 0 s from its goal)."""
        return self.status in (CheckStatus.CERTIFIED, CheckStatus.AT_TARGET)
