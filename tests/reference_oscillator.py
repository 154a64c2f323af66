r"""Independent reference: the time-optimal schedule of the harmonic oscillator (Ex. 5.1).

For :math:`\ddot y + y = u`, :math:`|u| \le 1` (eq. 5.1, ``x = [y, \dot y]``)
the optimal feedback is known in closed form (Oldenburger and Thompson, thesis
eqs. 5.2-5.3): the switching curve is made of unit semicircles centred at the
odd integers of the :math:`x_1` axis, below the axis for :math:`x_1 > 0` and
above it for :math:`x_1 < 0`,

.. math:: x_2 = c(x_1) = -\operatorname{sign}(x_1)\sqrt{1 - (x_1 - b)^2},

with ``b`` the odd integer nearest :math:`x_1` (same sign), and :math:`u = -1`
above the curve, :math:`u = +1` below it. The two semicircles through the
origin (centred at :math:`\pm 1`) are themselves optimal trajectories.

This module follows that feedback forward *without* the switching-time engine
or the minimum principle: under constant :math:`u` the flow is an exact
clockwise rotation at 1 rad/s about :math:`(u, 0)`, and each crossing of the
curve is located by :func:`scipy.optimize.brentq` (to ``1e-14`` rad) on
:math:`x_2 - c(x_1)` along the rotation, after a scan at ``1e-3`` rad steps.
Switch times and :math:`t_f` are exact to about ``1e-13`` s, good for checking
any solver's :math:`t_f` to ``1e-6``:

>>> from tests.reference_oscillator import optimal_schedule
>>> optimal_schedule([3.0, 0.5]).final_time  # doctest: +SKIP

The thesis's own printed analytic numbers for case 5.1a are inconsistent (they
list one switch; the feedback gives two); use these instead.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from lagbang import Schedule

Vector = NDArray[np.float64]

#: Angular step [rad] of the scan that brackets a crossing before brentq refines it.
SCAN_STEP = 1e-3
#: Distance below which a point counts as lying on a curve or at the origin.
ON_CURVE_TOL = 1e-9


def flow(x: ArrayLike, u: float, t: ArrayLike) -> Vector:
    """State after time(s) ``t`` [s] from ``x`` under constant ``u``: rotation about (u, 0).

    Returns
    -------
    ndarray, shape (2,) or (len(t), 2)
    """
    x = np.asarray(x, dtype=float)
    t = np.asarray(t, dtype=float)
    z, v = x[0] - u, x[1]
    c, s = np.cos(t), np.sin(t)
    return np.stack([u + z * c + v * s, -z * s + v * c], axis=-1)


def switching_curve(x1: ArrayLike) -> Vector:
    """:math:`c(x_1)` of eq. (5.2); continuous, zero at every even integer."""
    x1 = np.asarray(x1, dtype=float)
    b = np.sign(x1) * (2.0 * np.floor(np.abs(x1) / 2.0) + 1.0)
    return -np.sign(x1) * np.sqrt(np.clip(1.0 - (x1 - b) ** 2, 0.0, None))


def feedback(x: ArrayLike) -> float:
    """The optimal control of eq. (5.3): -1 above the switching curve, +1 below."""
    x = np.asarray(x, dtype=float)
    return -1.0 if x[1] > switching_curve(x[0]) else 1.0


def _angle(x: Vector, u: float) -> float:
    """Clockwise phase [rad] of ``x`` about (u, 0); it grows at 1 rad/s under ``u``."""
    return float(np.arctan2(-x[1], x[0] - u))


def _on_final_arc(x: Vector, u: float) -> bool:
    """True if ``x`` lies on the semicircle that ``u`` follows into the origin."""
    radius = np.hypot(x[0] - u, x[1])
    right_half = x[1] <= ON_CURVE_TOL if u > 0 else x[1] >= -ON_CURVE_TOL
    return bool(abs(radius - 1.0) < ON_CURVE_TOL and right_half)


def _next_crossing(x: Vector, u: float) -> float:
    """Time [s] of the first sign change of ``x2 - c(x1)`` along the flow, after leaving x."""

    def gap(t: float) -> float:
        y = flow(x, u, t)
        return float(y[1] - switching_curve(y[0]))

    grid = np.arange(SCAN_STEP, 2.0 * np.pi + SCAN_STEP, SCAN_STEP)
    states = flow(x, u, grid)
    gaps = states[:, 1] - switching_curve(states[:, 0])
    change = np.flatnonzero(np.sign(gaps[1:]) != np.sign(gaps[:-1]))
    if change.size == 0:
        raise RuntimeError(f"the flow from {x} under u={u} never meets the switching curve")
    k = change[0]
    return float(brentq(gap, grid[k], grid[k + 1], xtol=1e-14, rtol=4 * np.finfo(float).eps))


def optimal_schedule(x0: ArrayLike, max_switches: int = 100) -> Schedule:
    """The time-optimal schedule from ``x0`` to the origin, by following eq. (5.3).

    Parameters
    ----------
    x0 : array_like, shape (2,)
        Initial state ``[y, ydot]``, not the origin.
    max_switches
        Safety bound on the number of switches.

    Returns
    -------
    Schedule
        Initial sign, switch times [s] and :math:`t_f` [s].
    """
    x = np.asarray(x0, dtype=float)
    u = feedback(x)
    initial = int(u)
    t = 0.0
    switches: list[float] = []
    while not _on_final_arc(x, u):
        if len(switches) >= max_switches:
            raise RuntimeError(f"more than {max_switches} switches from {x0}")
        dt = _next_crossing(x, u)
        x, t, u = flow(x, u, dt), t + dt, -u
        switches.append(t)
    to_origin = (_angle(np.zeros(2), u) - _angle(x, u)) % (2.0 * np.pi)
    return Schedule([initial], [switches], t + to_origin)
