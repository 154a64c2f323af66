"""Repairs of a schedule against its state bounds: where a bang arc crosses a bound,
and where a holding control leaves its own bounds (:func:`lagbang.minimum_time_bounded`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..schedule import COAST, Schedule
from ..system import ControlAffineSystem
from .bounds import StateBounds

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class Crossing:
    """Control ``control``'s component leaves its bound on ``[start, end]`` [s], sign ``sign``."""

    control: int
    start: float
    end: float
    sign: int


def crossings(
    bounds: StateBounds, schedule: Schedule, times: Vector, states: Vector, tol: float
) -> list[Crossing]:
    """The first stretch per bounded control where a non-held arc leaves the bound."""
    signs = schedule.signs(times)
    out = []
    for b in range(bounds.size):
        j, i, c = int(bounds.controls[b]), int(bounds.states[b]), float(bounds.limits[b])
        x = states[:, i]
        over = (np.abs(x) > c * (1.0 + tol)) & (np.abs(signs[:, j]) != 2)  # coasts too
        if not over.any():
            continue
        first = int(np.argmax(over))
        sign = int(np.sign(x[first]))
        inside = np.flatnonzero(sign * x[first:] <= c)
        last = first + int(inside[0]) if inside.size else times.size - 1
        # linear interpolation of the crossings between samples
        start = _interpolate(times, sign * x - c, first - 1, first) if first else 0.0
        end = _interpolate(times, sign * x - c, last - 1, last)
        out.append(Crossing(j, start, end, sign))
    return out


def _interpolate(t: Vector, g: Vector, a: int, b: int) -> float:
    if g[a] == g[b]:
        return float(t[b])
    return float(t[a] + (t[b] - t[a]) * g[a] / (g[a] - g[b]))


def saturations(
    system: ControlAffineSystem, schedule: Schedule, times: Vector, controls: Vector
) -> list[Crossing]:
    """The first stretch per control where its holding value leaves the control bounds
    (``sign``: the bound it exceeds), on arcs where a bang arc of that sign is the
    repair: a coast, or a bound held with that sign (the bound cannot be held there, the
    control saturates and the component falls back inside). Holding an upper bound
    with a control below its lower bound has no such repair (the certificate fails)."""
    signs = schedule.signs(times)
    out = []
    for j in range(system.n_controls):
        u = controls[:, j]
        held = np.abs(signs[:, j]) >= 2
        coast = signs[:, j] == COAST
        above = held & (u > system.upper[j]) & (coast | (signs[:, j] > 0))
        below = held & (u < system.lower[j]) & (coast | (signs[:, j] < 0))
        if not (above.any() or below.any()):
            continue
        first = int(np.argmax(above | below))
        sign = 1 if above[first] else -1
        limit = system.upper[j] if sign > 0 else system.lower[j]
        g = sign * (u - limit)
        inside = np.flatnonzero((g[first:] <= 0.0) | ~held[first:])
        last = first + int(inside[0]) if inside.size else times.size - 1
        start = (
            _interpolate(times, g, first - 1, first) if first and held[first - 1] else times[first]
        )
        end = _interpolate(times, g, last - 1, last) if held[last] else times[last]
        out.append(_snapped(schedule, Crossing(j, float(start), float(end), sign)))
    return out


def _snapped(schedule: Schedule, crossing: Crossing) -> Crossing:
    """``crossing`` widened to the ends of the coast it lies in where the rest of the
    coast there is shorter than the crossing: else the repair leaves a sliver of coast
    whose holding value is out of bounds all along (the solve cannot shrink it away: the
    value at its end does not depend on its length), and the next solve regrows it. A
    held bound keeps its crossing: it ends where its holding value reaches the limit."""
    ends = np.concatenate([[0.0], schedule.switch_times[crossing.control], [schedule.final_time]])
    k = int(np.searchsorted(ends, crossing.start, side="right")) - 1
    if schedule.arc_kinds(crossing.control)[min(k, ends.size - 2)] != COAST:
        return crossing
    a, b = float(ends[k]), float(ends[min(k + 1, ends.size - 1)])
    length = crossing.end - crossing.start
    start = a if crossing.start - a < length else crossing.start
    end = b if b - crossing.end < length and crossing.end <= b else crossing.end
    return Crossing(crossing.control, start, end, crossing.sign)


def with_arc(schedule: Schedule, control: int, start: float, end: float, kind: int) -> Schedule:
    """``schedule`` with ``control`` on an arc of ``kind`` over ``[start, end]`` [s].

    After a new held arc, an arc that would drive the component further out (the
    bound's own sign) is turned towards the other bound. A stretch with
    ``end <= start`` (a crossing between two samples whose interpolated ends cross)
    leaves ``schedule`` as it is.
    """
    if end <= start:
        return schedule
    tf = schedule.final_time
    kinds, times = [], []
    for c in range(schedule.n_controls):
        k, s = schedule.arc_kinds(c), schedule.switch_times[c]
        if c != control:
            kinds.append(k)
            times.append(s)
            continue
        ends = np.concatenate([[0.0], s, [tf]])
        arcs = [(int(kind_), a, b) for kind_, a, b in zip(k, ends[:-1], ends[1:])]
        before = [(kind_, a, min(b, start)) for kind_, a, b in arcs if a < start]
        after = [(kind_, max(a, end), b) for kind_, a, b in arcs if b > end]
        if abs(kind) == 2 and after and after[0][0] == np.sign(kind):
            after[0] = (-int(np.sign(kind)), after[0][1], after[0][2])
        merged: list[tuple[int, float, float]] = []
        for arc in [*before, (kind, start, end), *after]:
            if merged and merged[-1][0] == arc[0]:
                merged[-1] = (arc[0], merged[-1][1], arc[2])
            else:
                merged.append(arc)
        kinds.append(np.array([arc[0] for arc in merged]))
        times.append(np.array([arc[1] for arc in merged[1:]]))
    initial = [int(np.sign(k[0])) for k in kinds]
    return Schedule(initial, times, tf, kinds)


def reshaped_coasts(
    schedule: Schedule,
    times: Vector,
    switching_functions: Vector,
    tol: float,
    fraction: float,
) -> Schedule | None:
    r"""``schedule`` with every coast whose switching function does not vanish reshaped.

    A coasting control is interior, so the minimum principle needs
    :math:`\sigma_j = 0` there; where :math:`|\sigma_j|` exceeds ``tol`` (relative
    to its largest value on the schedule) the control is not free: it should push
    its joint the way :math:`-\operatorname{sign}\sigma_j` says (e.g. the radius
    of an r-θ arm pulled in while θ accelerates). The coast ``[a, b]`` becomes
    ``s C -s C s`` with ``s = -sign σ_j`` at its largest :math:`|\sigma_j|`, bang
    arcs of ``fraction (b - a)`` at its ends and twice that in its middle: the
    same end velocity and (to first order) the same displacement, so the target
    stays near and the switching-time problem can grow the arcs that lower
    :math:`t_f`. None when no coast fails.

    Parameters
    ----------
    schedule
        The schedule the certificate sampled.
    times : ndarray, shape (N,)
        The certificate's sample times [s].
    switching_functions : ndarray, shape (N, m)
        :math:`\sigma` at ``times``.
    tol
        Relative size of :math:`\sigma_j` above which a coast fails.
    fraction
        Length of the end bang arcs relative to the coast.
    """
    signs = schedule.signs(times)
    tf = schedule.final_time
    candidate, changed = schedule, False
    for j in range(schedule.n_controls):
        sigma = switching_functions[:, j]
        scale = float(abs(sigma).max(initial=0.0))
        if scale == 0.0:
            continue
        ends = np.concatenate([[0.0], schedule.switch_times[j], [tf]])
        for kind, a, b in zip(schedule.arc_kinds(j), ends[:-1], ends[1:]):
            inside = (times > a) & (times < b) & (signs[:, j] == COAST)
            if kind != COAST or not inside.any():
                continue
            k = int(np.argmax(np.where(inside, abs(sigma), -1.0)))
            if abs(sigma[k]) <= tol * scale:
                continue
            s = -int(np.sign(sigma[k]))
            d, m = fraction * (b - a), 0.5 * (a + b)
            candidate = with_arc(candidate, j, a, a + d, s)
            candidate = with_arc(candidate, j, m - d, m + d, -s)
            candidate = with_arc(candidate, j, b - d, b, s)
            changed = True
    return candidate if changed else None
