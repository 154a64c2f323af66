"""What :func:`lagbang.minimum_time` returns, and how two checked schedules compare."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Generic, TypeVar

import numpy as np
from numpy.typing import NDArray

from ..certificate import Certificate
from ..schedule import Schedule
from ..status import Status
from ..system import ControlAffineSystem
from .effort import Extremal

Vector = NDArray[np.float64]

#: A switching structure after a round: initial signs, switch counts, t_f [s].
Structure = tuple[tuple[int, ...], tuple[int, ...], float]

#: The certificate type of a :class:`MinimumTimeResult`.
CertificateT = TypeVar("CertificateT")


@dataclass(frozen=True)
class MinimumTimeResult(Generic[CertificateT]):
    """Outcome of :func:`minimum_time`.

    Attributes
    ----------
    schedule : Schedule
        The minimal-structure schedule found; when the status is
        ``"unreachable"``, the start that came nearest the target (its
        ``terminal_error`` says how near; infinite if no start was simulated).
    final_time : float
        :math:`t_f` [s].
    certificate : Certificate, BoundedCertificate or None
        Pontryagin check of ``schedule`` (None if no schedule reached the
        target, or if ``x0`` is the target); a
        :class:`lagbang.bounded.BoundedCertificate` from
        :func:`lagbang.minimum_time_bounded`.
    success : bool
        True when the target is reached and the certificate is ``ok``, or when
        ``x0`` is the target.
    status : str
        ``"certified"``, ``"not_certified"`` (reaches the target, fails the
        certificate), ``"unreachable"`` (no structure tried reaches the target)
        or ``"at_target"`` (``|x0 - target| <= tol``: the schedule has
        :math:`t_f = 0`, no switches, and is optimal without a certificate).
    message : str
        Reason, with what to change on failure.
    terminal_error : ndarray, shape (n,)
        :math:`X(t_f) - X_d`.
    iterations : int
        Optimiser iterations over all rounds.
    rounds : int
        Structure rounds (solve, simplify, certify).
    wall_time : float
        Seconds.
    structures : list of tuple
        ``(initial signs, switch counts, t_f)`` after every round.
    extremals : list of Extremal
        Every distinct certified extremal found, fastest first (the optimality
        report: with ``effort="thorough"`` the result is the first of them).
    starts : int
        Starts that reached the target and went through the rounds.
    """

    schedule: Schedule
    final_time: float
    certificate: CertificateT | None
    success: bool
    status: str
    message: str
    terminal_error: Vector
    iterations: int
    rounds: int
    wall_time: float
    structures: list[Structure] = field(repr=False)
    extremals: list[Extremal] = field(default_factory=list, repr=False)
    starts: int = 0

    @property
    def structure(self) -> str:
        """The switching structure, e.g. ``"u1: -+ | u2: +-+"``."""
        return describe_structure(self.schedule)


def describe_structure(schedule: Schedule, names: list[str] | None = None) -> str:
    """Signs of every arc of every control, e.g. ``"u1: -+ | u2: +-+"``."""
    parts = []
    for j, (sign, times) in enumerate(zip(schedule.initial, schedule.switch_times)):
        signs = "".join("+" if sign * (-1) ** k > 0 else "-" for k in range(times.size + 1))
        parts.append(f"{names[j] if names else f'u{j + 1}'}: {signs}")
    return " | ".join(parts)


def better(a: Schedule, cert_a: Certificate, b: Schedule, cert_b: Certificate) -> bool:
    """Certified beats uncertified, reaching the target beats missing it; then the
    shorter final time wins."""
    rank_a = (cert_a.ok, "target" not in cert_a.failed_checks)
    rank_b = (cert_b.ok, "target" not in cert_b.failed_checks)
    if rank_a != rank_b:
        return rank_a > rank_b
    return a.final_time < b.final_time


def make_result(
    start: float,
    system: ControlAffineSystem,
    *,
    schedule: Schedule | None,
    certificate: Certificate | None,
    status: str,
    message: str,
    iterations: int,
    structures: list[Structure],
    error: Vector | None = None,
    extremals: list[Extremal] | None = None,
    starts: int = 0,
) -> MinimumTimeResult:
    """The result of ``schedule`` with its certificate, whose simulation gives the
    terminal error; an unreachable target comes with the nearest start and its
    ``error`` or, when no start was simulated, a placeholder schedule."""
    if schedule is None:
        schedule = Schedule(
            np.ones(system.n_controls, dtype=int), [[] for _ in range(system.n_controls)], 1.0
        )
    if error is None and certificate is not None and certificate.terminal_error is not None:
        error = certificate.terminal_error  # the certificate simulated this schedule
    if error is None:
        error = np.full(system.n_states, np.inf)
    if status == Status.CERTIFIED:
        message = f"certified minimum time t_f = {schedule.final_time:.9g} s"
    elif status == Status.NOT_CERTIFIED:
        message = (
            f"reaches the target in t_f = {schedule.final_time:.9g} s but is not "
            f"certified time-optimal: {message}"
        )
    return MinimumTimeResult(
        schedule=schedule,
        final_time=schedule.final_time,
        certificate=certificate,
        success=status in (Status.CERTIFIED, Status.AT_TARGET),
        status=status,
        message=message,
        terminal_error=error,
        iterations=iterations,
        rounds=len(structures),
        wall_time=time.perf_counter() - start,
        structures=structures,
        extremals=[] if extremals is None else extremals,
        starts=starts,
    )
