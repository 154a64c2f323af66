"""Replay piecewise-constant torques through ``pinocchio.aba`` and SciPy: the independent
check of the direct transcription (it shares no code with the transcription's RK4)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .result import TrajectoryCheck, Vector

#: Relative and absolute tolerances of the replay's DOP853.
RTOL, ATOL = 1e-10, 1e-10


def resimulate(
    model: pin.Model,
    start: Vector,
    goal: Vector,
    controls: Vector,
    final_time: float,
    tau_max: Vector,
    v_max: Vector,
    *,
    samples_per_interval: int = 10,
    position_limits: tuple[Vector, Vector] | None = None,
) -> TrajectoryCheck:
    """Integrate :math:`\\ddot q = \\mathrm{ABA}(q, \\dot q, U_k)` over each interval.

    Parameters
    ----------
    model
        Pinocchio model, ``nq == nv``.
    start, goal : ndarray, shape (nv,)
        Rest positions [rad or m].
    controls : ndarray, shape (N, nv)
        Torque of each of the ``N`` equal intervals [N·m or N].
    final_time
        :math:`t_f` [s].
    tau_max, v_max : ndarray, shape (nv,)
        The limits [N·m or N], [rad/s or m/s].
    samples_per_interval
        Dense-output instants per interval at which the velocity is checked
        (besides both ends).
    position_limits : (lower, upper), ndarrays of shape (nv,), optional
        Position limits [rad or m] to measure the trajectory against
        (``TrajectoryCheck.position_excess``); None: not measured.
    """
    n, N = model.nv, len(controls)
    data = model.createData()
    h = final_time / N
    x = np.concatenate([start, np.zeros(n)])
    worst_v = 0.0
    excess = np.zeros(n)
    for k in range(N):
        tau = controls[k]

        def rhs(_t: float, y: Vector, tau: Vector = tau) -> Vector:
            return np.concatenate([y[n:], pin.aba(model, data, y[:n], y[n:], tau)])

        sol = solve_ivp(rhs, (0.0, h), x, method="DOP853", rtol=RTOL, atol=ATOL, dense_output=True)
        dense = sol.sol(np.linspace(0.0, h, samples_per_interval + 2))
        worst_v = max(worst_v, float(np.max(np.abs(dense[n:].T) / v_max)))
        if position_limits is not None:
            lower, upper = position_limits
            q = dense[:n].T
            excess = np.maximum(excess, np.max(np.maximum(lower - q, q - upper), axis=0))
        x = sol.y[:, -1]
    goal_error = max(float(np.max(np.abs(x[:n] - goal))), float(np.max(np.abs(x[n:]))))
    return TrajectoryCheck(
        samples=N * (samples_per_interval + 2),
        goal_error=goal_error,
        max_velocity_ratio=worst_v,
        max_torque_ratio=float(np.max(np.abs(controls) / tau_max)),
        how=(
            f"piecewise-constant torques replayed by pinocchio.aba + scipy DOP853 "
            f"(rtol {RTOL:g}, atol {ATOL:g}), {samples_per_interval + 2} instants per interval"
        ),
        position_excess=(
            None if position_limits is None else tuple(float(e) for e in np.maximum(excess, 0.0))
        ),
    )
