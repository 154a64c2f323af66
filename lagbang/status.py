"""Statuses of a minimum-time search and of a plan (plain strings in JSON: a StrEnum)."""

from __future__ import annotations

import enum


class Status(enum.StrEnum):
    """What :func:`lagbang.minimum_time`, :func:`lagbang.minimum_time_bounded` or
    :func:`lagbang.plan` came to (``MinimumTimeResult.status``, ``Plan.status``)."""

    #: Reaches the target and the certificate of the minimum principle holds.
    CERTIFIED = "certified"
    #: Reaches the target; the certificate fails (the message says which check).
    NOT_CERTIFIED = "not_certified"
    #: No structure tried reaches the target (the nearest attempt is returned).
    UNREACHABLE = "unreachable"
    #: The start is the target: t_f = 0, nothing to certify.
    AT_TARGET = "at_target"
    #: A plan that reaches its goal but whose limits could not be checked in the budget.
    TIME_LIMIT = "time_limit"
    #: A plan that reaches its goal but leaves a joint limit.
    LIMIT_VIOLATION = "limit_violation"
