r"""Checks of one switching function :math:`\sigma_j = \lambda^T F_j` of a bang-bang schedule.

The sign condition of the minimum principle (eq. 2.10): control ``j`` sits at
its lower bound where :math:`\sigma_j > 0` and at its upper bound where
:math:`\sigma_j < 0`, so :math:`\sigma_j` must vanish and change sign at every
switch of control ``j`` and nowhere else; where it stays near zero for a
finite time the control is not determined (eq. 2.10.c, a singular arc). All
values are divided by the scale :math:`\max_t |\sigma_j(t)|` of the samples,
so the tolerances are dimensionless. :func:`lagbang.certificate.certify` runs
these checks for every control.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..system import ControlAffineSystem
from .costate import SampledTrajectory, switching_function_between

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]
Intervals = tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class ControlCertificate:
    """The minimum-principle checks of one control.

    Attributes
    ----------
    name : str
        The control's name.
    scale : float
        :math:`\\max_t |\\sigma_j(t)|` over the samples; every other
        :math:`\\sigma` value here is divided by it.
    sign_violation : float
        Worst normalised violation of eq. (2.10): :math:`\\max_t s_j(t)\\,
        \\sigma_j(t)/\\text{scale}` clipped at 0, with :math:`s_j = +1` on the
        upper bound and -1 on the lower bound.
    worst_time : float
        Where ``sign_violation`` occurs [s].
    violation_intervals : tuple of (float, float)
        Intervals [s] on which the control sits on the wrong bound. An end is
        a located zero crossing of :math:`\\sigma_j` or a switch when one lies
        between the neighbouring samples, otherwise the sample time.
    switch_times : ndarray, shape (ns,)
        The control's switch times [s].
    switch_residuals : ndarray, shape (ns,)
        :math:`\\sigma_j(t_i)/\\text{scale}` at each switch (should be 0).
    switch_sign_changes : ndarray of bool, shape (ns,)
        Whether :math:`\\sigma_j` changes sign across each switch.
    zero_crossings : ndarray, shape (c,)
        Every sign change of :math:`\\sigma_j` [s], located by
        :func:`scipy.optimize.brentq` on the re-propagated :math:`\\sigma_j`
        (or the switch time where :math:`\\sigma_j \\approx 0` there).
    missing_switches : ndarray, shape (k,)
        Times [s] at which :math:`\\sigma_j` crosses zero with no switch of
        this control.
    singular_intervals : tuple of (float, float)
        Intervals [s] on which :math:`|\\sigma_j|/\\text{scale}` stays below
        ``singular_tol`` for longer than ``singular_duration``.
    """

    name: str
    scale: float
    sign_violation: float
    worst_time: float
    violation_intervals: Intervals
    switch_times: Vector
    switch_residuals: Vector
    switch_sign_changes: NDArray[np.bool_]
    zero_crossings: Vector
    missing_switches: Vector
    singular_intervals: Intervals


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Inclusive index ranges ``(a, b)`` of the maximal runs of True in ``mask``."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip((edges == 1).nonzero()[0], (edges == -1).nonzero()[0] - 1))


def check_switching_function(
    system: ControlAffineSystem,
    trajectory: SampledTrajectory,
    costates: Matrix,
    sigma: Vector,
    j: int,
    switch_times: Vector,
    switch_sigma: Vector,
    sign_tol: float,
    switch_tol: float,
    singular_tol: float,
    singular_duration: float,
    xtol: float,
    rtol: float,
    atol: float,
) -> ControlCertificate:
    """The sign, switch, zero-crossing and singular-arc checks of control ``j``.

    Parameters
    ----------
    system
        The system (for bounds, names and re-propagation).
    trajectory
        Samples of the schedule's trajectory.
    costates : ndarray, shape (N, n)
        :math:`\\lambda` at the samples.
    sigma : ndarray, shape (N,)
        :math:`\\sigma_j` at the samples.
    j
        Control index (0-based).
    switch_times : ndarray, shape (ns,)
        Switch times [s] of control ``j``.
    switch_sigma : ndarray, shape (ns,)
        :math:`\\sigma_j` at those switches (from the terminal multipliers).
    sign_tol, switch_tol, singular_tol, singular_duration
        As for :func:`lagbang.certificate.certify`.
    xtol
        Time tolerance [s] of :func:`scipy.optimize.brentq` on a zero crossing.
    rtol, atol
        Integrator tolerances of the re-propagation.
    """
    t = trajectory.times
    peak = float(abs(sigma).max())
    scale = peak if peak > 0.0 else 1.0
    values = sigma / scale
    on_upper = trajectory.controls[:, j] == system.upper[j]
    wrong = np.where(on_upper, values, -values)  # > 0: on the wrong bound (eq. 2.10)
    worst = int(wrong.argmax())
    slack = 1e-12 * max(1.0, t[-1])

    crossed = np.zeros(switch_times.size, dtype=bool)
    zeros: list[float] = []
    missing: list[float] = []
    magnitude = abs(values)
    significant = (magnitude > switch_tol).nonzero()[0]
    signs = np.sign(values[significant])
    changes = (signs[:-1] != signs[1:]).nonzero()[0]  # consecutive significant samples
    for a, b in zip(significant[changes].tolist(), significant[changes + 1].tolist()):
        inside = (switch_times >= t[a] - slack) & (switch_times <= t[b] + slack)
        crossed |= inside
        if b == a + 1 and t[b] > t[a]:
            zero = _zero_crossing(system, trajectory, costates[b], a, j, values, xtol, rtol, atol)
        elif inside.any():  # sigma is ~0 at the switch itself
            zero = float(switch_times[inside][0])
        else:  # a stretch of near-zero samples: take its middle
            zero = 0.5 * (t[a + 1] + t[b - 1])
        zeros.append(zero)
        if not inside.any():
            missing.append(zero)

    bounds = np.sort(np.concatenate([[t[0], t[-1]], switch_times, zeros]))
    intervals = []
    for a, b in _runs(wrong > sign_tol):  # extend each run to the zero or switch beyond it
        start, end = t[a], t[b]
        if a > 0 and t[a - 1] < t[a]:
            before = bounds[(bounds >= t[a - 1]) & (bounds < t[a])]
            start = before[-1] if before.size else start
        if b < t.size - 1 and t[b + 1] > t[b]:
            after = bounds[(bounds > t[b]) & (bounds <= t[b + 1])]
            end = after[0] if after.size else end
        intervals.append((float(start), float(end)))
    singular = tuple(
        (float(t[a]), float(t[b]))
        for a, b in _runs(magnitude < singular_tol)
        if t[b] - t[a] >= singular_duration
    )
    return ControlCertificate(
        name=system.control_names[j],
        scale=peak,
        sign_violation=max(float(wrong[worst]), 0.0),
        worst_time=float(t[worst]),
        violation_intervals=tuple(intervals),
        switch_times=np.asarray(switch_times, dtype=float),
        switch_residuals=switch_sigma / scale,
        switch_sign_changes=crossed,
        zero_crossings=np.asarray(zeros, dtype=float),
        missing_switches=np.asarray(missing, dtype=float),
        singular_intervals=singular,
    )


def _zero_crossing(
    system: ControlAffineSystem,
    trajectory: SampledTrajectory,
    costate_after: Vector,
    a: int,
    j: int,
    values: Vector,
    xtol: float,
    rtol: float,
    atol: float,
) -> float:
    """Time [s] of the zero of sigma_j between samples ``a`` and ``a + 1`` of one arc."""
    t0, t1 = trajectory.times[a], trajectory.times[a + 1]

    def sigma(t: float) -> float:
        return switching_function_between(system, trajectory, costate_after, a, j, t, rtol, atol)

    if sigma(t0) * sigma(t1) < 0.0:
        return float(brentq(sigma, t0, t1, xtol=xtol))
    # re-propagated ends disagree in sign with the samples: interpolate linearly
    return float(t0 + (t1 - t0) * values[a] / (values[a] - values[a + 1]))
