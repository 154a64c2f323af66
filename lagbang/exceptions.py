"""Exceptions raised by lagbang.

Every error lagbang raises on misuse derives from :class:`LagbangError`, and the
message names what to change. Failure to converge is *not* an exception: it is
reported by the ``success``/``status``/``message`` fields of a result.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


class LagbangError(Exception):
    """Root of every exception raised by lagbang."""


class InvalidInputError(LagbangError, ValueError):
    """An argument has the wrong shape, a non-finite value or violates a bound.

    Parameters
    ----------
    name
        Name of the offending argument.
    message
        What is wrong and how to fix it (kept as :attr:`reason`).
    """

    def __init__(self, name: str, message: str) -> None:
        self.name = name
        self.reason = message
        super().__init__(f"{name}: {message}")


class PlanFileError(InvalidInputError):
    """A plan file is not a well-formed plan: a field is missing, of the wrong type,
    not finite, of the wrong length, or disagrees with another field.

    Parameters
    ----------
    field
        Path of the offending field in the file, e.g. ``"controls[0].switch_times"``
        (``""`` for the file as a whole).
    problem
        What is wrong with it, as a predicate: ``"is missing"``, ``"must be ..., got ..."``.
    """

    def __init__(self, field: str, problem: str) -> None:
        self.field = field
        self.problem = problem
        where = f"field {field!r} " if field else ""
        super().__init__(
            "plan file",
            f"{where}{problem}; correct it, or write the plan again with Plan.to_json "
            "(lagbang plan --json)",
        )


class SymbolicModelError(InvalidInputError):
    """Symbolic equations that cannot define a control-affine system (:mod:`lagbang.symbolic`).

    Parameters
    ----------
    name
        The offending argument (``"rates"``, ``"controls"``, ``"actuated"``...).
    offending
        The symbol or expression at fault, kept as :attr:`offending`; the message
        names it.
    message
        What is wrong with it and how to fix it.
    """

    def __init__(self, name: str, offending: object, message: str) -> None:
        self.offending = offending
        super().__init__(name, message)


class InvalidScheduleError(InvalidInputError):
    """A switching schedule is not admissible (unordered, outside ``[0, t_f]``...)."""


class ExecutorError(LagbangError):
    """The executor running a batch of plans failed (a lost Dask scheduler, worker
    processes that keep dying); the message says how many queries were not planned."""


class RobotModelError(LagbangError):
    """A robot description cannot be loaded or is not supported."""


class LimitViolationError(LagbangError):
    """A plan violates a joint position or velocity limit.

    Parameters
    ----------
    message
        Which limits are violated, where in time, and what to change.
    violations
        The :class:`lagbang.LimitViolation` records.
    """

    def __init__(self, message: str, violations: Sequence[Any] = ()) -> None:
        self.violations = tuple(violations)
        super().__init__(message)


class NumericalError(LagbangError, FloatingPointError):
    """A quantity cannot be computed in floating point: the problem is too badly scaled.

    A subclass of :class:`FloatingPointError`, which the integrators raise on
    diverging dynamics. The message names the quantity and what to rescale.
    """


class CompilationError(LagbangError):
    """Generated C (:mod:`lagbang.symbolic`) could not be compiled or loaded.

    The message holds the compiler's command and output, and names the fix: a
    working compiler in ``LAGBANG_CC``, or ``backend="numpy"``.
    """


class PerformanceWarning(UserWarning):
    """A system will be slow as written, and how to make it fast (shown once per call site)."""


class MeshcatServerError(LagbangError):
    """The meshcat server subprocess failed to start, died, or stopped answering."""


class OutOfTime(LagbangError):
    """A wall-time budget (``max_time``) ran out before a computation ended.

    The solvers catch it and report a ``"time_limit"`` status with their best
    point; it reaches the caller only from work that has no partial result
    (sampling a trajectory for a file, for instance).

    Parameters
    ----------
    message
        What ran out of time, and what to change.
    max_time
        The budget [s] that was left when the computation started.
    """

    def __init__(self, message: str, max_time: float) -> None:
        self.max_time = max_time
        super().__init__(message)


class OutputFileError(LagbangError, OSError):
    """An output file cannot be created or written (no space left, no permission, ...).

    Parameters
    ----------
    path
        The file named by the caller.
    error
        The ``OSError`` that stopped the write; its ``errno`` is kept.
    """

    def __init__(self, path: str, error: OSError) -> None:
        self.path = path
        reason = error.strerror or str(error)
        super().__init__(
            error.errno,
            f"cannot write {path}: {reason}; free space, fix the permissions or choose "
            "another path",
        )

    def __str__(self) -> str:
        return str(self.strerror)
