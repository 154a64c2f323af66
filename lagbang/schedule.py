r"""Control schedules: initial signs, switch times per control and final time.

A :class:`Schedule` is the thesis's pair of vectors T and S (eq. 3.1) in a form
that cannot be misread: ``initial[j]`` is ``+1`` when control ``j`` starts at
its upper bound and ``-1`` at its lower bound, and every switch flips it.

With state bounds (:class:`lagbang.StateBounds`) an arc may instead *hold* a
bound: each control then has an explicit kind per arc (:data:`UPPER`,
:data:`LOWER`, :data:`HOLD_UPPER`, :data:`HOLD_LOWER`), or *coast*
(:data:`COAST`: hold its state component at the value it has, a singular arc
of a control that does not limit :math:`t_f`), and its switch times are the
instants where the kind changes (switches and junctions).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _schedule_values as checked
from ._schedule_values import COAST, HOLD_LOWER, HOLD_UPPER, KIND_NAMES, LOWER, UPPER
from .exceptions import InvalidScheduleError

__all__ = ["COAST", "HOLD_LOWER", "HOLD_UPPER", "KIND_NAMES", "LOWER", "UPPER", "Schedule"]

Vector = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Schedule:
    r"""A control schedule on :math:`[0, t_f]`: bang-bang, or with arcs that hold state bounds.

    Parameters
    ----------
    initial : array_like of int, shape (m,)
        ``+1``: control ``j`` starts at its upper bound; ``-1``: at its lower bound.
    switch_times : sequence of m array_like
        ``switch_times[j]``: the times [s] at which control ``j`` flips, with
        ``0 <= t_j1 <= t_j2 <= ... <= t_f`` (the constraints are ``<=``: switches
        may sit at 0 or at :math:`t_f` and may coincide, eq. 3.2).
    final_time : float
        :math:`t_f` [s], ``>= 0``. ``0`` is the schedule of no motion (a start
        that is its own target); every switch then sits at 0. The solvers need
        ``t_f > 0``.
    kinds : sequence of m array_like of int, optional
        ``kinds[j]``: the kind of each of control ``j``'s ``ns_j + 1`` arcs
        (:data:`UPPER`, :data:`LOWER`, :data:`HOLD_UPPER`, :data:`HOLD_LOWER`,
        :data:`COAST`; consecutive kinds differ), for schedules that hold state bounds. The
        sign of ``kinds[j][0]`` must be ``initial[j]``. None (default), or
        kinds that only alternate between the bounds, is a bang-bang schedule.

    Raises
    ------
    InvalidScheduleError
        On no controls, values that are not real numbers, non-finite values,
        signs other than +-1, unordered switch times, switch times outside
        ``[0, t_f]``, ``t_f < 0`` or inconsistent kinds.
    """

    initial: NDArray[np.int64]
    switch_times: tuple[Vector, ...]
    final_time: float
    #: the arc kinds per control, or None for a bang-bang schedule
    kinds: tuple[NDArray[np.int64], ...] | None

    def __init__(
        self,
        initial: ArrayLike,
        switch_times: Sequence[ArrayLike],
        final_time: float,
        kinds: Sequence[ArrayLike] | None = None,
    ) -> None:
        signs = checked.signs(initial)
        if isinstance(switch_times, str | bytes) or not hasattr(switch_times, "__len__"):
            raise InvalidScheduleError(
                "switch_times",
                f"expected a sequence of switch times per control, got {switch_times!r}",
            )
        if len(switch_times) != signs.size:
            raise InvalidScheduleError(
                "switch_times",
                f"expected one sequence of switch times per control ({signs.size}), "
                f"got {len(switch_times)}",
            )
        tf = checked.real(final_time, "final_time")
        if not np.isfinite(tf) or tf < 0.0:
            raise InvalidScheduleError(
                "final_time", f"must be a finite time >= 0 s, got {final_time!r}"
            )
        times = []
        for j, given in enumerate(switch_times):
            t = checked.switch_times(given, j)
            if not np.isfinite(t).all():
                raise InvalidScheduleError(
                    "switch_times", f"control {j} has NaN or infinite times {t}"
                )
            if (t[1:] < t[:-1]).any():
                raise InvalidScheduleError(
                    "switch_times", f"control {j}: switch times must be sorted ascending, got {t}"
                )
            if t.size and (t[0] < 0.0 or t[-1] > tf):
                raise InvalidScheduleError(
                    "switch_times",
                    f"control {j}: switch times must lie in [0, final_time={tf}], got {t}",
                )
            t.setflags(write=False)
            times.append(t)
        signs.setflags(write=False)
        object.__setattr__(self, "initial", signs)
        object.__setattr__(self, "switch_times", tuple(times))
        object.__setattr__(self, "final_time", tf)
        object.__setattr__(self, "kinds", checked.kinds(kinds, signs, times))

    # -- sizes -------------------------------------------------------------
    @property
    def n_controls(self) -> int:
        """Number of controls ``m``."""
        return int(self.initial.size)

    @property
    def switch_counts(self) -> tuple[int, ...]:
        """Number of switches of each control, ``(ns_1, ..., ns_m)``."""
        return tuple(t.size for t in self.switch_times)

    @property
    def holds(self) -> bool:
        """Whether some arc holds a state component (a bound, or :data:`COAST`)."""
        return self.kinds is not None

    def arc_kinds(self, j: int) -> NDArray[np.int64]:
        """The kind of each of control ``j``'s ``ns_j + 1`` arcs, shape (ns_j + 1,)."""
        if self.kinds is not None:
            return self.kinds[j]
        return checked.alternating(int(self.initial[j]), self.switch_times[j].size)

    # -- thesis vectors (eq. 3.1) -----------------------------------------
    def to_vector(self) -> Vector:
        """The switching-time vector T of eq. (3.1.a): switches grouped by control, then t_f.

        Returns
        -------
        ndarray, shape (sum(ns) + 1,)
        """
        return np.concatenate([*self.switch_times, [self.final_time]])

    def control_vector(self) -> NDArray[np.int64]:
        """The control vector S of eq. (3.1.b): 1-based control index per entry of T, 0 for t_f."""
        return np.concatenate(
            [np.full(n, j + 1, dtype=np.int64) for j, n in enumerate(self.switch_counts)]
            + [np.zeros(1, dtype=np.int64)]
        )

    @classmethod
    def from_vector(cls, initial: ArrayLike, T: ArrayLike, S: ArrayLike) -> Schedule:
        """Build a schedule from the thesis's T and S vectors (eq. 3.1).

        ``S[i]`` is the 1-based control that switches at ``T[i]``; the entry with
        ``S = 0`` is the final time. Entries of one control are taken in the
        order given (the thesis stores them ascending).
        """
        T = checked.reals(T, "T").ravel()
        S = checked.reals(S, "S").ravel()
        signs = np.atleast_1d(np.asarray(initial))
        if T.shape != S.shape or np.count_nonzero(S == 0) != 1:
            raise InvalidScheduleError(
                "S", "T and S must have the same length and S exactly one 0 (the final time)"
            )
        if np.any((S < 0) | (S > signs.size)):
            raise InvalidScheduleError("S", f"entries must be in 0..{signs.size}, got {S}")
        switches = [T[S == j + 1] for j in range(signs.size)]
        return cls(signs, switches, float(T[S == 0][0]))

    def with_vector(self, T: ArrayLike) -> Schedule:
        """A schedule with this one's signs and counts and the times of vector ``T``."""
        T = checked.reals(T, "T").ravel()
        if T.size != sum(self.switch_counts) + 1:
            raise InvalidScheduleError(
                "T",
                f"expected {sum(self.switch_counts) + 1} times (the switches, then t_f), "
                f"got {T.size}",
            )
        times, start = [], 0
        for count in self.switch_counts:
            times.append(T[start : start + count])
            start += count
        return Schedule(self.initial, times, float(T[-1]), self.kinds)

    def constraint_matrix(self) -> NDArray[np.float64]:
        r"""The normalised constraint matrix :math:`B^T` of eq. (3.3), with :math:`B^T T \le 0`.

        For each control ``r`` the rows are ``-t_r1 <= 0``,
        ``t_ri - t_r,i+1 <= 0`` and ``t_r,ns - t_f <= 0``, each scaled to unit
        length (hence the thesis's 1 and 0.707 entries). A control with no
        switch contributes the row ``-t_f <= 0``.

        Returns
        -------
        ndarray, shape (n_constraints, sum(ns) + 1)
        """
        return _constraint_matrix(self.switch_counts).copy()

    # -- simplification ----------------------------------------------------
    def void_switches(self, tol: float) -> NDArray[np.bool_]:
        """Which entries of :meth:`to_vector` :meth:`without_void_switches` removes.

        Returns
        -------
        ndarray of bool, shape (sum(ns) + 1,)
            True at each void switch; the last entry (:math:`t_f`) is False.
        """
        masks = []
        for times in self.switch_times:
            void = np.zeros(times.size, dtype=bool)
            kept: list[int] = []  # indices of the switches kept so far
            for i, t in enumerate(times):
                if t <= tol or t >= self.final_time - tol:
                    void[i] = True
                elif kept and t - times[kept[-1]] <= tol:
                    void[i] = void[kept.pop()] = True
                else:
                    kept.append(i)
            masks.append(void)
        return np.concatenate([*masks, [False]])

    def without_void_switches(self, tol: float) -> tuple[Schedule, int]:
        """This schedule without switches that change nothing, and how many were removed.

        A switch within ``tol`` [s] of 0 is removed by flipping the initial sign
        (what Ex. 3.1 shows a switch at 0 means); one within ``tol`` of
        :math:`t_f` is removed; two switches of one control closer than ``tol``
        cancel and are both removed (:meth:`void_switches` says which).
        """
        tol = checked.real(tol, "tol")
        if self.kinds is not None:
            return self._without_short_arcs(tol)
        void = self.void_switches(tol)
        removed = int(void.sum())
        if not removed:  # nothing void: this (immutable) schedule itself
            return self, 0
        blocks = np.split(void[:-1], np.cumsum(self.switch_counts)[:-1])
        flips = np.array([int((times <= tol).sum()) for times in self.switch_times])
        initial = np.where(flips % 2 == 1, -self.initial, self.initial)
        kept = [times[~mask] for times, mask in zip(self.switch_times, blocks)]
        return Schedule(initial, kept, self.final_time), removed

    def _without_short_arcs(self, tol: float) -> tuple[Schedule, int]:
        """:meth:`without_void_switches` of a schedule with kinds: arcs of at most ``tol``
        [s] are dropped and neighbours of one kind merged."""
        kinds, times, removed = [], [], 0
        for j, switches in enumerate(self.switch_times):
            ends = np.concatenate([[0.0], switches, [self.final_time]])
            kept_kinds: list[int] = []
            kept_starts: list[float] = []
            for kind, start, end in zip(self.arc_kinds(j), ends[:-1], ends[1:]):
                if end - start <= tol and len(ends) > 2:
                    continue
                if kept_kinds and kept_kinds[-1] == kind:
                    continue
                kept_kinds.append(int(kind))
                kept_starts.append(float(start))
            if not kept_kinds:  # every arc short: keep the first
                kept_kinds, kept_starts = [int(self.arc_kinds(j)[0])], [0.0]
            kept_starts[0] = 0.0
            removed += switches.size - (len(kept_kinds) - 1)
            kinds.append(np.array(kept_kinds))
            times.append(np.array(kept_starts[1:]))
        if not removed:
            return self, 0
        initial = [int(np.sign(k[0])) for k in kinds]
        return Schedule(initial, times, self.final_time, kinds), removed

    # -- sampling ----------------------------------------------------------
    def signs(self, t: ArrayLike) -> NDArray[np.int64]:
        """Bang-bang signs at times ``t`` [s]; right-continuous at switches.

        Returns
        -------
        ndarray of int, shape (len(t), m) (or (m,) for scalar ``t``)
        """
        times = checked.reals(t, "t")
        flat = np.atleast_1d(times)
        flips = np.stack(
            [np.searchsorted(s, flat, side="right") for s in self.switch_times], axis=-1
        )
        if self.kinds is None:
            out = self.initial * np.where(flips % 2 == 0, 1, -1)
        else:
            out = np.stack([k[flips[:, j]] for j, k in enumerate(self.kinds)], axis=-1)
        return out[0] if times.ndim == 0 else out

    def controls(self, t: ArrayLike, lower: ArrayLike, upper: ArrayLike) -> Vector:
        """Control values ``u(t)`` for bounds ``lower``/``upper``, shape like :meth:`signs`.

        On an arc that holds a state bound the control depends on the state
        (:func:`lagbang.simulate.sample_controls`); here it is NaN.
        """
        if self.kinds is not None:
            signs = self.signs(t)
            values = np.where(signs > 0, np.asarray(upper, float), np.asarray(lower, float))
            return np.where(np.abs(signs) >= 2, np.nan, values)
        return np.where(self.signs(t) > 0, np.asarray(upper, float), np.asarray(lower, float))

    # -- serialisation -----------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict; floats are kept exactly (``repr`` round-trips)."""
        out: dict[str, Any] = {
            "initial": [int(s) for s in self.initial],
            "switch_times": [[float(v) for v in t] for t in self.switch_times],
            "final_time": self.final_time,
        }
        if self.kinds is not None:
            out["kinds"] = [[int(k) for k in kinds] for kinds in self.kinds]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Schedule:
        """Inverse of :meth:`to_dict`."""
        if not isinstance(data, dict):
            raise InvalidScheduleError(
                "schedule", f"expected a dict from Schedule.to_dict, got {type(data).__name__}"
            )
        try:
            return cls(
                data["initial"], data["switch_times"], data["final_time"], data.get("kinds")
            )
        except KeyError as exc:
            raise InvalidScheduleError("schedule", f"missing field {exc.args[0]!r}") from exc

    def to_json(self) -> str:
        """JSON text of :meth:`to_dict`."""
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> Schedule:
        """Inverse of :meth:`to_json`."""
        try:
            data = json.loads(text)
        except (TypeError, ValueError) as exc:
            raise InvalidScheduleError(
                "schedule", f"is not JSON text from Schedule.to_json ({exc})"
            ) from exc
        return cls.from_dict(data)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Schedule):
            return NotImplemented
        return (
            np.array_equal(self.initial, other.initial)
            and self.final_time == other.final_time
            and len(self.switch_times) == len(other.switch_times)
            and all(np.array_equal(a, b) for a, b in zip(self.switch_times, other.switch_times))
            and all(
                np.array_equal(self.arc_kinds(j), other.arc_kinds(j))
                for j in range(self.n_controls)
            )
        )

    def __repr__(self) -> str:
        times = ", ".join(
            np.array2string(t, precision=6, separator=", ") for t in self.switch_times
        )
        kinds = "" if self.kinds is None else f", kinds={[k.tolist() for k in self.kinds]}"
        return (
            f"Schedule(initial={self.initial.tolist()}, switch_times=[{times}], "
            f"final_time={self.final_time:.9g}{kinds})"
        )


@functools.cache
def _constraint_matrix(switch_counts: tuple[int, ...]) -> NDArray[np.float64]:
    """:meth:`Schedule.constraint_matrix` of a structure (read-only: built once per counts)."""
    p = sum(switch_counts) + 1
    rows: list[Vector] = []
    offset = 0
    for count in switch_counts:
        chain = [*range(offset, offset + count), p - 1]
        first = np.zeros(p)
        first[chain[0]] = -1.0
        rows.append(first)
        for a, b in zip(chain[:-1], chain[1:]):
            row = np.zeros(p)
            row[a], row[b] = 1.0, -1.0
            rows.append(row / np.sqrt(2.0))
        offset += count
    unique = {tuple(row): row for row in rows}  # several switch-free controls: one -t_f row
    matrix = np.array(list(unique.values()))
    matrix.setflags(write=False)
    return matrix
