r"""The torque-only direct transcription of the global benchmark (issue 19), and its refinement.

The NLP is :class:`_velocity_peers.transcription.VelocityTranscription` (CasADi +
IPOPT, multiple shooting, ``N`` intervals of piecewise-constant torque, one RK4
step each, minimise :math:`t_f`) with infinite velocity bounds: the torque-only
minimum-time problem. Position limits are not imposed (nor by :func:`lagbang.plan`'s
optimiser: it only checks them afterwards).

Starts (:func:`guesses`, :data:`GUESSES`), all on the straight joint-space path
:math:`q(t) = q_0 + s(t)\,(q_1 - q_0)` and timed from :math:`T_0`, the final time of
:func:`lagbang.plans.planner.joint_space_guess` (1.2 times the slowest joint seen
as a double integrator under its torque limit and :math:`M_{jj}(q_0)`):

- ``"line-<c>"``: quintic rest-to-rest timing :math:`s = 10\sigma^3 - 15\sigma^4 +
  6\sigma^5`, :math:`\sigma = t / (c T_0)`, torques from ``pinocchio.rnea`` at each
  interval's midpoint clipped to the limits;
- ``"bang-<c>"``: double-integrator timing (:math:`s = 2\sigma^2` up to half time,
  then :math:`1 - 2(1-\sigma)^2`), each joint's torque at its limit towards the goal
  and the opposite limit after half time.

:func:`bang_pattern` reads a solve's sign pattern (sign of each control per interval,
equal neighbours merged, switches at the interval boundaries) as a
:class:`lagbang.Schedule`, and :func:`refine` hands it to :func:`lagbang.minimum_time`
(one start: the guess first) for exact switch times and a certificate.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from _velocity_peers.result import Vector
from _velocity_peers.transcription import InitialGuess, VelocityTranscription

import lagbang
from lagbang.exceptions import LagbangError
from lagbang.plans.planner import joint_space_guess

#: Time scales of the straight-line starts and of the bang-bang starts (times :math:`T_0`).
LINE_SCALES, BANG_SCALES = (0.5, 1.0, 2.0), (0.75, 1.5)
#: The start names, in the order they are solved.
GUESSES = tuple(f"line-{c:g}" for c in LINE_SCALES) + tuple(f"bang-{c:g}" for c in BANG_SCALES)


def _timing(name: str, sigma: Vector) -> tuple[Vector, Vector, Vector]:
    """Path parameter ``s`` and its first two derivatives in ``sigma`` (each shape (k,))."""
    if name == "line":
        s = 10 * sigma**3 - 15 * sigma**4 + 6 * sigma**5
        ds = 30 * sigma**2 - 60 * sigma**3 + 30 * sigma**4
        return s, ds, 60 * sigma - 180 * sigma**2 + 120 * sigma**3
    first = sigma <= 0.5
    s = np.where(first, 2 * sigma**2, 1 - 2 * (1 - sigma) ** 2)
    return s, np.where(first, 4 * sigma, 4 * (1 - sigma)), np.where(first, 4.0, -4.0)


def guesses(
    robot: lagbang.Robot, start: Vector, goal: Vector, intervals: int
) -> list[InitialGuess]:
    """The :data:`GUESSES` starts of the rest-to-rest motion ``start`` -> ``goal`` [rad or m].

    Returns
    -------
    list of InitialGuess
        States (N + 1, 2 nv) at the nodes and torques (N, nv) [N·m or N] per interval.
    """
    n = robot.n_joints
    x0, target = np.concatenate([start, np.zeros(n)]), np.concatenate([goal, np.zeros(n)])
    base = joint_space_guess(robot, x0, target, switches=1)
    model, step = robot.model, goal - start
    data = model.createData()
    nodes = np.linspace(0.0, 1.0, intervals + 1)
    mids = 0.5 * (nodes[1:] + nodes[:-1])
    made = []
    for name in GUESSES:
        kind, scale = name.split("-")
        final_time = float(scale) * base.final_time
        s, ds, _ = _timing(kind, nodes)
        states = np.column_stack([start + np.outer(s, step), np.outer(ds, step) / final_time])
        if kind == "bang":
            halfway = lagbang.Schedule(base.initial, [[0.5 * final_time]] * n, final_time)
            controls = halfway.controls(mids * final_time, robot.lower, robot.upper)
        else:
            sm, dsm, ddsm = _timing(kind, mids)
            q, v = start + np.outer(sm, step), np.outer(dsm, step) / final_time
            a = np.outer(ddsm, step) / final_time**2
            torques = [pin.rnea(model, data, q[k], v[k], a[k]) for k in range(intervals)]
            controls = np.clip(torques, robot.lower, robot.upper)
        made.append(InitialGuess(name, final_time, states, controls))
    return made


def bang_pattern(controls: Vector, final_time: float) -> lagbang.Schedule:
    """The sign pattern of ``controls`` (N, m) on ``N`` equal intervals of ``final_time`` [s].

    Each control's sign per interval (a zero keeps the previous sign, +1 at the start),
    equal neighbours merged; a switch at each boundary where the sign changes.
    """
    N, m = controls.shape
    signs = np.sign(controls)
    initial, switches = [], []
    for j in range(m):
        column = signs[:, j].copy()
        for k in range(N):
            if column[k] == 0:
                column[k] = column[k - 1] if k else 1
        flips = np.flatnonzero(column[1:] != column[:-1]) + 1
        initial.append(int(column[0]))
        switches.append(flips * final_time / N)
    return lagbang.Schedule(initial, switches, final_time)


@dataclass(frozen=True)
class Budgets:
    """Wall-time budgets [s]: each IPOPT solve (``max_wall_time``) and each refinement."""

    ipopt: float
    refine: float


def refine(
    robot: lagbang.Robot, start: Vector, goal: Vector, guess: lagbang.Schedule, budget: float
) -> dict[str, Any]:
    """:func:`lagbang.minimum_time` from ``guess`` (one start that reaches the goal: the
    guess, or a generated one if it does not), within ``budget`` [s]."""
    n = robot.n_joints
    x0, target = np.concatenate([start, np.zeros(n)]), np.concatenate([goal, np.zeros(n)])
    began = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        try:
            result = lagbang.minimum_time(robot, x0, target, guess, max_starts=1, max_time=budget)
        except LagbangError as error:  # recorded, so that one motion does not end the run
            return {"status": f"error: {error}", "final_time": None, "wall_s": None}
    return {
        "status": str(result.status),
        "final_time": float(result.final_time),
        "wall_s": time.perf_counter() - began,
        "structure": result.extremals[0].structure if result.extremals else None,
    }


def solve_and_refine(
    transcription: VelocityTranscription,
    robot: lagbang.Robot,
    start: Vector,
    goal: Vector,
    budgets: Budgets,
) -> list[dict[str, Any]]:
    """Each :data:`GUESSES` start solved (within ``budgets.ipopt`` s, set at the build) and
    its bang pattern refined (``budgets.refine`` s), that of a solve IPOPT stopped or
    failed too: the refinement's certificate, not IPOPT's status, decides."""
    n = robot.n_joints
    unbounded = np.full(n, np.inf)
    rows = []
    for guess in guesses(robot, start, goal, transcription.intervals):
        solve = transcription.solve_from(start, goal, robot.upper, unbounded, guess)
        controls = solve.pop("controls")
        solve["guess_final_time"] = guess.final_time
        if np.all(np.isfinite(controls)) and solve["final_time"] > 0:
            pattern = bang_pattern(controls, solve["final_time"])
            solve["switches"] = list(pattern.switch_counts)
            solve["refined"] = refine(robot, start, goal, pattern, budgets.refine)
        else:
            solve["refined"] = {"status": "no pattern", "final_time": None, "wall_s": None}
        rows.append(solve)
    return rows
