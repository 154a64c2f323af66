"""States and controls along a schedule with held arcs, at given times."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._budget import checked
from ..exceptions import InvalidInputError
from ..schedule import Schedule
from ..simulate import Arcs
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem
from .bounds import StateBounds
from .flow import arc_fields

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


def sample_bounded(
    system: ControlAffineSystem,
    bounds: StateBounds,
    x0: Vector,
    schedule: Schedule,
    times: ArrayLike,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> tuple[Matrix, Matrix]:
    """States and controls at ``times`` [s] in ``[0, t_f]``.

    Each arc is integrated once (DOP853 dense output, :func:`scipy.integrate.solve_ivp`);
    a sample at an arc boundary takes the later arc's control.

    Returns
    -------
    states : ndarray, shape (len(times), n)
    controls : ndarray, shape (len(times), m)
        The bounds, and the holding control on held arcs.
    """
    t = np.asarray(times, dtype=float).ravel()
    if t.size and (not np.isfinite(t).all() or t.min() < 0.0 or t.max() > schedule.final_time):
        raise InvalidInputError(
            "times", f"sample times must be finite and lie in [0, {schedule.final_time}]"
        )
    arcs = Arcs.of(schedule)
    fields = arc_fields(system, bounds, arcs)
    states = np.empty((t.size, system.n_states))
    controls = np.empty((t.size, system.n_controls))
    x = np.array(x0, dtype=float)
    K = len(fields)
    for k, field in enumerate(fields):
        start, end = arcs.nodes[k], arcs.nodes[k + 1]
        mask = (t >= start) & ((t < end) | ((k == K - 1) & (t <= end)))
        duration = end - start
        if duration <= 0.0:
            continue
        local = np.minimum(t[mask] - start, duration)
        order = np.argsort(local, kind="stable")
        evaluate = np.append(local[order], duration)
        solution = solve_ivp(
            checked(field.rhs(False)),
            (0.0, duration),
            x,
            "DOP853",
            dense_output=True,
            rtol=rtol,
            atol=atol,
        )
        if solution.status != 0 or not np.isfinite(solution.y).all():
            raise FloatingPointError(f"integration failed on the arc from {start:.6g} s")
        y = solution.sol(evaluate).T
        y[-1] = solution.y[:, -1]
        inside = np.empty_like(y[:-1])
        inside[order] = y[:-1]
        states[mask] = inside
        if inside.size:
            controls[mask] = [field.control(s) for s in inside]
        x = y[-1]
    return states, controls
