"""Independent re-simulation of a schedule, for checking that plans reach their goal.

Uses :func:`scipy.integrate.solve_ivp` (not lagbang's integrator) arc by arc, with
the control evaluated from the schedule's own sign function.
"""

import numpy as np
from scipy.integrate import solve_ivp


def resimulate(system, x0, schedule):
    """Terminal state of ``system`` under ``schedule``, integrated with solve_ivp (RK45)."""
    times = np.unique(np.concatenate([[0.0], *schedule.switch_times, [schedule.final_time]]))
    x = np.asarray(x0, dtype=float)
    for start, end in zip(times[:-1], times[1:]):
        mid = 0.5 * (start + end)
        u = system.control(schedule.signs(mid))
        solution = solve_ivp(
            lambda _t, y, u=u: system.drift(y) + system.input_matrix(y) @ u,
            (start, end),
            x,
            method="RK45",
            rtol=1e-11,
            atol=1e-12,
        )
        x = solution.y[:, -1]
    return x
