r"""A probe of singular arcs (issue 19): indirect shooting on a bang-singular structure.

On most motions of ``results/global.json`` that nothing certifies, ``plan``'s best
schedule chatters: a control switches many times where its switching function
:math:`\sigma_j = \lambda^T F_j` stays near zero. This probe asks whether the optimum
there is a singular arc, and how far the bang-bang schedule is from it, on the robots of
:data:`PROBED` (dynamics in CasADi from the ``pin.Model``, :func:`robot_field`). It is
not part of lagbang (``docs/limitations.md`` says what a robot would need).

- :func:`singular_structure` replaces each cluster of chattering switches of a control
  (at least :data:`CLUSTER_SWITCHES` switches, each within :data:`CLUSTER_GAP` of
  :math:`t_f` of the next) by a singular arc ``"S"``, from its first to its last switch;
  a schedule without such a cluster is not probed.
- On an ``"S"`` arc the control keeps :math:`\sigma_j = 0`: :math:`\ddot\sigma_j` is
  affine in :math:`u_j` (an order-1 singular arc), so :math:`u_j(x, \lambda)` solves
  :math:`\ddot\sigma_j = 0`; state and costate are integrated together
  (:math:`\dot\lambda = -\partial H / \partial x`, :math:`H = 1 + \lambda^T f`).
- Unknowns: :math:`\lambda(0)` and the arc durations. Conditions: the target,
  :math:`H(t_f) = 0`, :math:`\sigma_j = 0` at each switch of a bang arc, and
  :math:`\sigma_j = \dot\sigma_j = 0` at each entry of a singular arc. Levenberg-Marquardt
  on CasADi's exact Jacobian through :data:`STEPS` RK4 steps per arc, from the costate
  and switch times of ``plan``'s certificate.
- :func:`check` re-integrates state and costate by DOP853 at 1e-12 and samples every
  necessary condition (the minimum principle on the bang arcs, :math:`\sigma_j = 0` and
  the singular control inside its bounds on the singular arcs, Kelley's condition
  :math:`\partial \ddot\sigma_j / \partial u_j < 0`, :math:`H \equiv 0`); :func:`replay`
  drives ``pinocchio.aba`` + SciPy with the controls and reports the terminal error.

``python benchmarks/singular_probe.py`` (needs ``pip install -e ".[bench]"``) writes
``benchmarks/results/singular_probe.json`` and prints its rows.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import json
import os
import platform
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

if importlib.util.find_spec("casadi") is None:
    sys.exit('singular_probe.py needs CasADi: pip install -e ".[bench]"')

import casadi as ca
import numpy as np
import pinocchio as pin
from _casadi_models import rk4
from _velocity_peers.casadi_dynamics import forward_dynamics
from bench_global import ROBOTS, _commit
from scipy.integrate import solve_ivp

import lagbang
from lagbang._files import atomic_write

#: RK4 steps per arc of the Levenberg-Marquardt solve.
STEPS = 200
#: A chattering cluster: at least this many switches of one control ...
CLUSTER_SWITCHES = 3
#: ... each within this share of t_f of the next.
CLUSTER_GAP = 0.1
#: Samples per arc of :func:`check` and :func:`replay`.
SAMPLES = 200
#: An extremal: the solve's residual below :data:`RESIDUAL` and every sampled condition
#: below :data:`TOLERANCE`, in the units of H (none) and of the switching functions
#: sigma = dH/du [1/(N m) or 1/N], unscaled.
RESIDUAL, TOLERANCE = 1e-10, 1e-8
RESULTS = Path(__file__).parent / "results" / "singular_probe.json"

Kind = Literal[-1, 1, "S"]  # the lower bound, the upper bound, singular
Kinds = list[Kind]  # one per control


def robot_field(robot: lagbang.Robot) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The robot's state rates ``[v; M^-1 (tau - h)]`` in CasADi
    (``_velocity_peers/casadi_dynamics.py``: RNEA written out from the ``pin.Model``)."""
    n = robot.model.nv
    x, u = ca.SX.sym("x", 2 * n), ca.SX.sym("u", n)
    return x, u, forward_dynamics(robot.model)(x, u)


#: The robots of ``global.json`` the probe takes; not :data:`ARMS`, since
#: :func:`conditions` unrolls :data:`STEPS` RK4 steps per arc into one expression (the
#: JSON's ``arm_field_nodes`` measures one field evaluation of theirs).
PROBED = ("r_theta", "double_pendulum", "three_link", "three_link_no_gravity")
ARMS = ("ur5", "panda")


def field_nodes(robot: lagbang.Robot) -> int:
    """CasADi nodes of the state-costate field on an arc where the first joint is singular."""
    model = Model.of(*robot_field(robot), robot.lower, robot.upper)
    upper: Kind = 1
    kinds: Kinds = ["S", *[upper] * (robot.n_joints - 1)]
    return int(model.arc(kinds)[0].n_nodes())


@dataclass
class Model:
    """The state-costate field of ``x' = f(x, u)``, ``lower <= u <= upper``, and its
    switching functions. Where the input fields depend on the positions only (a robot:
    ``F = [0; M(q)^-1]``), their brackets vanish and sigma' has no control in it, so it
    may be evaluated with the controls of either side of an event."""

    n: int
    z: ca.SX
    u: ca.SX
    rates: ca.SX
    sigma_accel: ca.SX  # sigma'' with u held
    switching: ca.Function  # (z, u) -> sigma, sigma', H
    lower: np.ndarray
    upper: np.ndarray
    _arcs: dict[tuple[Kind, ...], tuple[ca.Function, ca.Function, ca.Function]] = field(
        default_factory=dict, repr=False, compare=False
    )

    @classmethod
    def of(cls, x: ca.SX, u: ca.SX, f: ca.SX, lower: np.ndarray, upper: np.ndarray) -> Model:
        """From states ``x`` (n,), controls ``u`` (m,), rates ``f(x, u)`` and the bounds."""
        lam = ca.SX.sym("lam", x.shape[0])
        hamiltonian = 1 + ca.dot(lam, f)
        lam_rate = -ca.gradient(hamiltonian, x)
        sigma = ca.gradient(hamiltonian, u)
        z = ca.vertcat(x, lam)
        rates = ca.vertcat(f, lam_rate)

        def rate_of(e: ca.SX) -> ca.SX:  # d/dt with u held
            return ca.jacobian(e, z) @ rates

        sigma_rate = rate_of(sigma)
        switching = ca.Function("s", [z, u], [sigma, sigma_rate, hamiltonian])
        return cls(x.shape[0], z, u, rates, rate_of(sigma_rate), switching, lower, upper)

    def value(self, j: int, kind: Kind) -> float:
        """Control ``j`` on a bang arc of ``kind`` (1: upper bound, -1: lower), 0 on ``"S"``."""
        return 0.0 if kind == "S" else float(self.upper[j] if kind == 1 else self.lower[j])

    def arc(self, kinds: Kinds) -> tuple[ca.Function, ca.Function, ca.Function]:
        """Rates, controls and Kelley's gain matrix (d sigma_S''/d u_S) on an arc of these
        kinds, each a function of the state-costate z (2n,); built once per kinds."""
        key = tuple(kinds)
        if key not in self._arcs:
            self._arcs[key] = self._arc(kinds)
        return self._arcs[key]

    def _arc(self, kinds: Kinds) -> tuple[ca.Function, ca.Function, ca.Function]:
        bang = ca.SX(ca.vertcat(*[self.value(j, k) for j, k in enumerate(kinds)]))
        singular = [j for j, k in enumerate(kinds) if k == "S"]
        if singular:
            accel = ca.vertcat(*[self.sigma_accel[j] for j in singular])
            gain = ca.jacobian(accel, ca.vertcat(*[self.u[j] for j in singular]))
            gain, offset = ca.substitute(gain, self.u, bang), ca.substitute(accel, self.u, bang)
            held = -ca.solve(gain, offset)
            controls = ca.vertcat(
                *[
                    held[singular.index(j)] if k == "S" else self.value(j, k)
                    for j, k in enumerate(kinds)
                ]
            )
            kelley = gain
        else:
            controls, kelley = bang, ca.SX.zeros(0)
        rates = ca.substitute(self.rates, self.u, controls)
        return (
            ca.Function("g", [self.z], [rates]),
            ca.Function("u", [self.z], [controls]),
            ca.Function("k", [self.z], [kelley]),
        )


@dataclass
class Structure:
    """Arcs in time order: the kinds of every control on each, and what happens at its end."""

    arcs: list[Kinds]
    events: list[tuple[int, str]]  # (control, "switch" | "entry" | "exit") at the end of arc k
    times: list[float]  # the guessed end of every arc, the last is t_f


def singular_structure(schedule: lagbang.Schedule) -> Structure:
    """Each chattering cluster of a bang-bang schedule as one singular arc."""
    tf = schedule.final_time
    per_control: list[list[tuple[float, str, Any]]] = []  # (time, event, kind after)
    for j, switches in enumerate(schedule.switch_times):
        kind = int(schedule.initial[j])
        kinds_after = [kind * (-1) ** (k + 1) for k in range(len(switches))]
        events: list[tuple[float, str, Any]] = []
        k = 0
        while k < len(switches):
            end = k
            while end + 1 < len(switches) and switches[end + 1] - switches[end] < CLUSTER_GAP * tf:
                end += 1
            if end - k + 1 >= CLUSTER_SWITCHES:
                events += [(switches[k], "entry", "S"), (switches[end], "exit", kinds_after[end])]
            else:
                events += [(switches[i], "switch", kinds_after[i]) for i in range(k, end + 1)]
            k = end + 1
        per_control.append(events)
    merged = sorted((t, j, e, kind) for j, evs in enumerate(per_control) for t, e, kind in evs)
    kinds: Kinds = [1 if k > 0 else -1 for k in schedule.initial]
    arcs: list[Kinds] = []
    order: list[tuple[int, str]] = []
    times: list[float] = []
    for t, j, event, kind in merged:
        arcs.append(list(kinds))
        order.append((j, event))
        times.append(float(t))
        kinds[j] = kind
    arcs.append(list(kinds))
    times.append(tf)
    return Structure(arcs, order, times)


def conditions(
    model: Model, structure: Structure, x0: np.ndarray, goal: np.ndarray
) -> tuple[ca.Function, ca.Function]:
    """``p = (lambda(0), durations) -> residual``, and ``p -> its Jacobian``."""
    lam0 = ca.SX.sym("lam0", model.n)
    durations = ca.SX.sym("d", len(structure.arcs))
    z = ca.vertcat(ca.DM(x0), lam0)
    rows = []
    arcs = [model.arc(kinds) for kinds in structure.arcs]
    for k, (rates, controls, _) in enumerate(arcs):
        z = rk4(rates, z, durations[k], STEPS)
        if k < len(structure.events):
            j, event = structure.events[k]
            sigma, sigma_rate, _ = model.switching(z, controls(z))
            rows += {"switch": [sigma[j]], "entry": [sigma[j], sigma_rate[j]], "exit": []}[event]
    hamiltonian = model.switching(z, arcs[-1][1](z))[2]
    residual = ca.vertcat(z[: model.n] - ca.DM(goal), hamiltonian, *rows)
    p = ca.vertcat(lam0, durations)
    return ca.Function("R", [p], [residual]), ca.Function("J", [p], [ca.jacobian(residual, p)])


def solve(
    residual: ca.Function, jacobian: ca.Function, p: np.ndarray, iterations: int = 60
) -> tuple[np.ndarray, int]:
    """Levenberg-Marquardt (damping from 1e-3, divided by 10 on a decrease, times 10
    otherwise, given up at 1e8) to a residual below 1e-12; the unknowns and the iterations."""
    damping = 1e-3
    for iteration in range(iterations):
        r = np.asarray(residual(p), float).ravel()
        if np.linalg.norm(r) < 1e-12:
            return p, iteration
        jac = np.asarray(jacobian(p), float)
        while damping < 1e8:
            step = np.linalg.solve(jac.T @ jac + damping * np.eye(p.size), -jac.T @ r)
            if np.linalg.norm(np.asarray(residual(p + step)).ravel()) < np.linalg.norm(r):
                p, damping = p + step, max(damping / 10, 1e-12)
                break
            damping *= 10
        else:
            return p, iteration
    return p, iterations


Arc = tuple[Kinds, ca.Function, ca.Function, Any, tuple[float, float]]


def trajectory(model: Model, structure: Structure, p: np.ndarray, x0: np.ndarray) -> list[Arc]:
    """Per arc: its kinds, controls and Kelley functions, DOP853 dense solution of z (2n,)
    and time span [s], for the unknowns ``p = (lambda(0), durations)``."""
    arcs: list[Arc] = []
    z, t = np.concatenate([x0, p[: model.n]]), 0.0
    for kinds, duration in zip(structure.arcs, p[model.n :]):
        rates, controls, kelley = model.arc(kinds)
        sol = solve_ivp(
            lambda _t, z, g=rates: np.asarray(g(z)).ravel(),
            (t, t + duration),
            z,
            method="DOP853",
            rtol=1e-12,
            atol=1e-12,
            dense_output=True,
        )
        arcs.append((kinds, controls, kelley, sol.sol, (t, t + duration)))
        z, t = sol.y[:, -1], t + duration
    return arcs


def check(model: Model, arcs: list[Arc], goal: np.ndarray) -> dict[str, float]:
    """The necessary conditions sampled along a :func:`trajectory` (worst values)."""
    worst = {"wrong_sign": 0.0, "sigma_on_singular": 0.0, "hamiltonian": 0.0}
    worst |= {"singular_control": 0.0, "kelley": -np.inf}
    for kinds, controls, kelley, sol, (a, b) in arcs:
        for t in np.linspace(a, b, SAMPLES):
            z = sol(t)
            u = np.asarray(controls(z)).ravel()
            sigma, _, hamiltonian = (np.asarray(v).ravel() for v in model.switching(z, u))
            worst["hamiltonian"] = max(worst["hamiltonian"], abs(hamiltonian[0]))
            for j, kind in enumerate(kinds):
                if kind == "S":
                    worst["sigma_on_singular"] = max(worst["sigma_on_singular"], abs(sigma[j]))
                    middle, half = (
                        (model.upper[j] + model.lower[j]) / 2,
                        (model.upper[j] - model.lower[j]) / 2,
                    )
                    share = abs(u[j] - middle) / half  # 1 on a bound
                    worst["singular_control"] = max(worst["singular_control"], share)
                else:  # u_j = -sign(sigma_j) minimises H
                    worst["wrong_sign"] = max(worst["wrong_sign"], kind * sigma[j])
            if any(kind == "S" for kind in kinds):
                gain = np.atleast_2d(np.asarray(kelley(z)))  # negative definite wanted
                largest = float(np.linalg.eigvalsh((gain + gain.T) / 2).max())
                worst["kelley"] = max(worst["kelley"], largest)
    worst["terminal_error"] = float(np.abs(sol(b)[: model.n] - goal).max())
    worst["shortest_arc"] = min(b - a for *_, (a, b) in arcs)
    return {k: float(v) for k, v in worst.items()}


def replay(robot: lagbang.Robot, arcs: list[Arc], x0: np.ndarray, goal: np.ndarray) -> float:
    """Terminal error of ``pinocchio.aba`` + SciPy (RK45, 1e-10) driven by the probe's controls."""
    nq = robot.model.nq
    data = robot.model.createData()
    x = np.array(x0, float)
    for _, controls, _, sol, (a, b) in arcs:

        def rates(t, x, controls=controls, sol=sol):
            tau = np.asarray(controls(sol(t))).ravel()
            return np.concatenate([x[nq:], pin.aba(robot.model, data, x[:nq], x[nq:], tau)])

        x = solve_ivp(rates, (a, b), x, rtol=1e-10, atol=1e-10).y[:, -1]
    return float(np.abs(x - goal).max())


def probe(robot: lagbang.Robot, start: np.ndarray, goal: np.ndarray) -> dict[str, Any]:
    """Plan the motion, replace its chattering by singular arcs, solve, check and replay."""
    with warnings.catch_warnings(record=True) as caught:  # torque only: speed warnings
        warnings.simplefilter("always")
        plan = lagbang.plan(robot, start, goal, velocity_limits=None)
    x0 = np.concatenate([start, np.zeros(len(start))])
    xg = np.concatenate([goal, np.zeros(len(goal))])
    summary = {
        "status": str(plan.status),
        "final_time": plan.final_time,
        "switches": [len(s) for s in plan.schedule.switch_times],
        "warnings": [str(w.message).split(":")[0] for w in caught],
    }
    structure = singular_structure(plan.schedule)
    if not any("S" in kinds for kinds in structure.arcs):
        return {"plan": summary, "structure": None, "extremal": False}  # no cluster: no probe
    model = Model.of(*robot_field(robot), robot.lower, robot.upper)
    guess = np.concatenate([plan.certificate.costates[0], np.diff([0.0, *structure.times])])
    clock = time.perf_counter()
    residual, jacobian = conditions(model, structure, x0, xg)
    p, iterations = solve(residual, jacobian, guess)
    wall = time.perf_counter() - clock
    final_time = float(np.sum(p[model.n :]))
    arcs = trajectory(model, structure, p, x0)
    row = {
        "plan": summary,
        "structure": [[str(k) for k in kinds] for kinds in structure.arcs],
        "events": [list(e) for e in structure.events],
        "final_time": final_time,
        "arc_ends": np.cumsum(p[model.n :]).tolist(),
        "costate_0": p[: model.n].tolist(),
        "residual": float(np.linalg.norm(np.asarray(residual(p)))),
        "iterations": iterations,
        "wall_s": wall,
        "check": check(model, arcs, xg),
        "replay_terminal_error": replay(robot, arcs, x0, xg),
        "below_plan": plan.final_time - final_time,
    }
    row["extremal"] = is_extremal(row)
    return row


def is_extremal(row: dict[str, Any]) -> bool:
    """Every necessary condition holds: solved, sampled conditions within :data:`TOLERANCE`,
    the singular controls inside their bounds, Kelley's condition strict, no negative arc."""
    check = row["check"]
    worst = max(check[k] for k in ("wrong_sign", "sigma_on_singular", "hamiltonian"))
    return bool(
        row["residual"] < RESIDUAL
        and max(worst, check["terminal_error"], row["replay_terminal_error"]) < TOLERANCE
        and check["singular_control"] <= 1
        and check["kelley"] < 0
        and check["shortest_arc"] > 0
    )


def main() -> dict[str, Any]:
    robots = json.loads((RESULTS.parent / "global.json").read_text())["robots"]
    rows = []
    for name in PROBED:
        robot = ROBOTS[name][0]()
        for index, motion in enumerate(robots[name]["motions"]):
            if motion["reference"] is not None:
                continue
            row = {"robot": name, "motion": index, "ipopt_best": motion["ipopt_best"]}
            row |= probe(robot, np.array(motion["start"]), np.array(motion["goal"]))
            rows.append(row)
            print(name, index, row["plan"]["final_time"], row.get("final_time"), row["extremal"])
    return {
        "commit": _commit(),
        "python": platform.python_version(),
        "casadi": importlib.metadata.version("casadi"),
        "steps": STEPS,
        "motions": rows,
        "arm_field_nodes": {name: field_nodes(ROBOTS[name][0]()) for name in ARMS},
    }


if __name__ == "__main__":
    load, clock = os.getloadavg()[0], time.perf_counter()
    results = main()
    results |= {"load_average_start": load, "load_average_end": os.getloadavg()[0]}
    results["wall_s"] = time.perf_counter() - clock
    with atomic_write(RESULTS) as stream:
        stream.write(json.dumps(results, indent=1) + "\n")
