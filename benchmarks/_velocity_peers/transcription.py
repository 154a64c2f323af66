r"""CasADi + IPOPT direct transcription with torque and velocity bounds (issue 18, item 6).

Multiple shooting on ``N`` equal intervals of piecewise-constant torque, one RK4
step each, the dynamics of :func:`.casadi_dynamics.forward_dynamics`:

.. math::

    \min_{t_f, X_0..X_N, U_0..U_{N-1}} t_f \quad\text{s.t.}\quad
    X_0 = [q_0; 0],\; X_N = [q_1; 0],\;
    X_{k+1} = \mathrm{RK4}(X_k, U_k, t_f / N),\;
    |U_k| \le \tau^{max},\; |\dot q(X_k)| \le v^{max}.

The velocity bound holds at the nodes only; :func:`.resimulate.resimulate` reports
how far the replayed trajectory goes between them. The NLP is built once per model
(:class:`VelocityTranscription`); boundary states and both bounds are IPOPT box
bounds, so one build serves every motion of a robot. :func:`solve_transcription`
solves from each start of :func:`initial_guesses` and keeps the lowest ``t_f``
among the successful solves. The starts:

- ``"toppra"`` (:data:`STARTS`, the benchmark's only start): TOPP-RA's
  straight-path trajectory (states at the nodes, its ``t_f``, the ``rnea`` torque
  at each interval's midpoint, clipped to the bounds);
- ``"toppra_faster"``: the same path with time scaled by :data:`FASTER`, a start
  on the other side of the optimum (the straight path's ``t_f`` bounds the
  free-path one from above). On UR5-M1, ``pendulum-5.4`` and ``r_theta-5.2`` it
  reached the same ``t_f`` as ``"toppra"`` (to 1e-9 s) in as many or more
  iterations, so it did not help and is not run by default.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from _casadi_models import shooting_nlp
from numpy.typing import ArrayLike

from .casadi_dynamics import ca, forward_dynamics
from .resimulate import resimulate
from .result import PeerResult, Vector

#: Shooting intervals (issue 18: at least 100).
INTERVALS = 100
#: IPOPT's convergence tolerance and iteration limit.
IPOPT_TOL, IPOPT_MAX_ITER = 1e-8, 3000
#: IPOPT's ``max_wall_time`` [s] per solve: an arm's iteration takes 1-3 s on this
#: shared 2-core machine, so a solve that wanders is stopped (status
#: ``Maximum_WallTime_Exceeded``, a failure) rather than holding the benchmark for an hour.
IPOPT_MAX_WALL_TIME = 600.0
#: Time scale of the second start (``"toppra_faster"``).
FASTER = 0.8
#: The starts :func:`initial_guesses` makes by default.
STARTS = ("toppra",)
_SCALES = {"toppra": 1.0, "toppra_faster": FASTER}


@dataclass(frozen=True)
class InitialGuess:
    """A start of the NLP.

    Attributes
    ----------
    name : str
    final_time : float
        [s]
    states : ndarray, shape (N + 1, 2 nv)
        ``[q; v]`` at the nodes [rad, rad/s].
    controls : ndarray, shape (N, nv)
        [N·m or N].
    """

    name: str
    final_time: float
    states: Vector
    controls: Vector


class VelocityTranscription:
    """The multiple-shooting NLP of one robot model, built once and solved many times.

    Parameters
    ----------
    model
        Pinocchio model (its gravity is used); one-DoF revolute or prismatic joints.
    intervals
        Number of shooting intervals ``N``.
    tol, max_iter, max_wall_time
        IPOPT's ``tol``, ``max_iter`` and ``max_wall_time`` [s].
    max_cpu_time
        IPOPT's ``max_cpu_time`` [s], if given: a limit that a busy machine does not
        shorten.
    """

    def __init__(
        self,
        model: pin.Model,
        intervals: int = INTERVALS,
        *,
        tol: float = IPOPT_TOL,
        max_iter: int = IPOPT_MAX_ITER,
        max_wall_time: float = IPOPT_MAX_WALL_TIME,
        max_cpu_time: float | None = None,
    ) -> None:
        start = time.perf_counter()
        self.model, self.intervals = model, intervals
        n, N = model.nv, intervals
        nlp = shooting_nlp(forward_dynamics(model), 2 * n, n, N)
        options: dict[str, Any] = {
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.max_iter": max_iter,
            "ipopt.max_wall_time": max_wall_time,
            "ipopt.tol": tol,
        }
        if max_cpu_time is not None:
            options["ipopt.max_cpu_time"] = max_cpu_time
        self.solver = ca.nlpsol("velocity_minimum_time", "ipopt", nlp, options)
        self.build_time = time.perf_counter() - start

    def solve_from(
        self,
        start: Vector,
        goal: Vector,
        torque_limit: Vector,
        velocity_limit: Vector,
        guess: InitialGuess,
    ) -> dict[str, Any]:
        """One IPOPT solve from ``guess``: ``t_f``, status, iterations, times, controls."""
        n, N = self.model.nv, self.intervals
        x_lower = np.tile(np.concatenate([np.full(n, -np.inf), -velocity_limit]), (N + 1, 1))
        x_upper = -x_lower
        x_lower[0] = x_upper[0] = np.concatenate([start, np.zeros(n)])
        x_lower[N] = x_upper[N] = np.concatenate([goal, np.zeros(n)])
        t_lower = 1e-3 * guess.final_time
        lbx = np.concatenate([[t_lower], x_lower.ravel(), np.tile(-torque_limit, N)])
        ubx = np.concatenate([[np.inf], x_upper.ravel(), np.tile(torque_limit, N)])
        initial = np.concatenate(
            [[guess.final_time], guess.states.ravel(), guess.controls.ravel()]
        )
        wall, cpu = time.perf_counter(), time.process_time()
        out = self.solver(x0=initial, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        stats = self.solver.stats()
        w = out["x"].full().ravel()
        return {
            "start": guess.name,
            "final_time": float(w[0]),
            "status": str(stats["return_status"]),
            "success": bool(stats["success"]),
            "iterations": int(stats["iter_count"]),
            "wall_time": wall,
            "cpu_time": cpu,
            "controls": w[1 + 2 * n * (N + 1) :].reshape(N, n),
        }


def initial_guesses(
    model: pin.Model,
    trajectory: Any,
    final_time: float,
    torque_limit: Vector,
    intervals: int = INTERVALS,
    starts: Sequence[str] = STARTS,
) -> list[InitialGuess]:
    """The ``starts`` (``"toppra"``, ``"toppra_faster"``) from TOPP-RA's ``trajectory``
    (``trajectory(t, order)``, duration ``final_time`` [s]) on ``intervals`` intervals."""
    unknown = set(starts) - set(_SCALES)
    if unknown:
        raise ValueError(f"unknown starts {sorted(unknown)}; choose from {sorted(_SCALES)}")
    data = model.createData()
    guesses = []
    for name in starts:
        scale = _SCALES[name]
        nodes = np.linspace(0.0, final_time, intervals + 1)
        mids = 0.5 * (nodes[1:] + nodes[:-1])
        q, v = trajectory(nodes, 0), trajectory(nodes, 1) / scale
        qm, vm, am = trajectory(mids, 0), trajectory(mids, 1), trajectory(mids, 2)
        tau = np.array(
            [
                pin.rnea(model, data, qm[k], vm[k] / scale, am[k] / scale**2)
                for k in range(len(mids))
            ]
        )
        states = np.column_stack([q, v])
        controls = np.clip(tau, -torque_limit, torque_limit)
        guesses.append(InitialGuess(name, scale * final_time, states, controls))
    return guesses


def solve_transcription(
    transcription: VelocityTranscription,
    start: ArrayLike,
    goal: ArrayLike,
    torque_limit: ArrayLike,
    velocity_limit: ArrayLike,
    guesses: Sequence[InitialGuess],
    position_limits: tuple[Vector, Vector] | None = None,
) -> tuple[PeerResult, Vector | None]:
    """Solve from every guess; keep the lowest successful ``t_f`` and replay it (the
    replay measures how far it leaves ``position_limits``, (lower, upper) [rad or m],
    if given: the transcription does not bound positions).

    Returns
    -------
    result : PeerResult
        ``status`` is IPOPT's ``return_status`` of the kept solve (of the first
        start when none succeeded); ``wall_time``, ``cpu_time`` and ``iterations``
        sum over all starts; ``details["starts"]`` has each solve.
    controls : ndarray, shape (N, nv), or None
        The kept solve's torques [N·m or N]; None when no start succeeded.
    """
    q0, q1 = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    tau_max = np.asarray(torque_limit, dtype=float)
    v_max = np.asarray(velocity_limit, dtype=float)
    solves = [transcription.solve_from(q0, q1, tau_max, v_max, guess) for guess in guesses]
    succeeded = [s for s in solves if s["success"]]
    best = min(succeeded, key=lambda s: s["final_time"]) if succeeded else solves[0]
    details = {
        "intervals": transcription.intervals,
        "build_time": transcription.build_time,
        "kept_start": best["start"] if succeeded else None,
        "starts": [{k: v for k, v in s.items() if k != "controls"} for s in solves],
    }
    check = resimulate(
        transcription.model,
        q0,
        q1,
        best["controls"],
        best["final_time"],
        tau_max,
        v_max,
        position_limits=position_limits,
    )
    message = (
        f"IPOPT {best['status']} from the {best['start']!r} start"
        if succeeded
        else f"IPOPT failed from every start: {[s['status'] for s in solves]}"
    )
    result = PeerResult(
        method="direct_transcription",
        success=bool(succeeded),
        status=best["status"],
        message=message,
        final_time=best["final_time"],
        wall_time=sum(s["wall_time"] for s in solves),
        cpu_time=sum(s["cpu_time"] for s in solves),
        iterations=sum(s["iterations"] for s in solves),
        check=check,
        details=details,
    )
    return result, best["controls"] if succeeded else None
