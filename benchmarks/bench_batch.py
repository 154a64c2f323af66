"""Batch planning throughput and the tally of what the plans are worth (issue 21).

Plans :data:`PENDULUM_QUERIES` seeded random double-pendulum motions
(``robots/double_pendulum.urdf``) and :data:`UR5_QUERIES` UR5 motions
(example-robot-data, with gravity, as ``lagbang plan ur5`` loads it) with
:func:`lagbang.plan_many` on the default local process pool, once with 1 worker
and once with 2: wall time (:func:`time.perf_counter`, from the call to the
last result, pool start-up included), plans per second, the same after the first
result (without the start-up of the worker processes) and the scaling ratio
(2-worker throughput / 1-worker throughput). Every plan has a finite budget
(:data:`MAX_TIME` [s] per robot).

The tally counts each query of the 2-worker run as

- **certified**: the plan's status is ``certified``, and an independent
  re-simulation confirms it: its torques (:meth:`lagbang.Plan.torque` at the
  middle of each arc) drive :func:`scipy.integrate.solve_ivp` (RK45,
  ``rtol`` 1e-10, ``atol`` 1e-12) over Pinocchio's ``aba``, sharing nothing with
  lagbang's integrator, to within :data:`GOAL_TOL` of the goal, with every joint
  position and speed inside its URDF limits (:data:`LIMIT_TOL`) at
  :data:`LIMIT_SAMPLES` points per arc;
- **explicit failure**: any other status, or a failure record;
- **silent wrong**: ``certified``, but the re-simulation misses the goal or leaves
  a limit. It must be 0.

The 1-worker run's plans are compared with the 2-worker run's (final times and
statuses): ``runs_disagree`` counts the queries where they differ.

Run ``python benchmarks/bench_batch.py [--pendulum N] [--ur5 N]``; results go to
``benchmarks/results/batch.json``, and its table (:func:`readme_block`) to
``benchmarks/README.md`` and ``README.md`` (``--report`` rewrites them from the
JSON alone; ``tests/test_batch_command.py`` checks that they are current).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one thread per worker process
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import collections
import json
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from _quotes import markers, write_block
from scipy.integrate import solve_ivp

from lagbang import Plan, PlanFailure, Robot
from lagbang.batch import Query, plans_as_completed

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "batch.json"
#: Files that quote :func:`readme_block` between :data:`BEGIN` and :data:`END`.
READMES = (HERE / "README.md", HERE.parent / "docs" / "benchmarks.md")
BEGIN, END = markers("batch.json", "python benchmarks/bench_batch.py --report")
PENDULUM_URDF = HERE.parent / "robots" / "double_pendulum.urdf"

PENDULUM_QUERIES = 1000
UR5_QUERIES = 100
SEED = 21
#: Budget [s] of each plan, per robot.
MAX_TIME = {"double_pendulum": 10.0, "ur5": 5.0}
#: Largest max |X(t_f) - X_d| of the re-simulation of a certified plan (state units).
GOAL_TOL = 1e-5
#: Excess over a joint limit [rad, rad/s] the re-simulation tolerates.
LIMIT_TOL = 1e-6
#: Points per arc at which the re-simulation checks the limits.
LIMIT_SAMPLES = 50
WORKER_COUNTS = (1, 2)


def pendulum_queries(count: int, rng: np.random.Generator) -> tuple[list, list]:
    """Rest-to-rest motions: starts uniform in [-1, 1] rad, displacements in [-0.6, 0.6] rad."""
    starts = [rng.uniform(-1.0, 1.0, 2) for _ in range(count)]
    return starts, [start + rng.uniform(-0.6, 0.6, 2) for start in starts]


def ur5_queries(count: int, rng: np.random.Generator) -> tuple[list, list]:
    """Rest-to-rest motions: starts uniform in [-1, 1] rad, displacements in [-0.3, 0.3] rad."""
    starts = [rng.uniform(-1.0, 1.0, 6) for _ in range(count)]
    return starts, [start + rng.uniform(-0.3, 0.3, 6) for start in starts]


def resimulate(plan: Plan) -> tuple[float, float]:
    """``(max |X(t_f) - X_d|, worst excess over a joint limit)`` of ``plan`` replayed by
    solve_ivp over pinocchio.aba (the robot's nq = nv joints)."""
    robot = plan.robot
    model = robot.model
    data = model.createData()
    n = model.nv
    nodes = np.unique(np.concatenate([[0.0], *plan.schedule.switch_times, [plan.final_time]]))
    x = plan.start.copy()
    excess = 0.0
    for start, end in zip(nodes[:-1], nodes[1:]):
        tau = plan.torque(0.5 * (start + end))

        def rhs(_t: float, y: np.ndarray, tau: np.ndarray = tau) -> np.ndarray:
            return np.concatenate((y[n:], pin.aba(model, data, y[:n], y[n:], tau)))

        arc = solve_ivp(rhs, (start, end), x, rtol=1e-10, atol=1e-12, dense_output=True)
        states = arc.sol(np.linspace(start, end, LIMIT_SAMPLES))
        q, v = states[:n].T, states[n:].T
        excess = max(
            excess,
            float(np.max(robot.position_lower - q)),
            float(np.max(q - robot.position_upper)),
            float(np.max(np.abs(v) - robot.velocity_limit)),
        )
        x = arc.y[:, -1]
    return float(np.max(np.abs(x - plan.goal))), excess


def tally(results: list[Plan | PlanFailure]) -> dict[str, Any]:
    """Certified / explicit failure / silent wrong, with the statuses, and the worst
    re-simulated errors of the certified plans and of every plan that reached its goal
    (a certificate: limit violations included)."""
    counts: collections.Counter[str] = collections.Counter()
    statuses = collections.Counter(str(result.status) for result in results)
    worst = {"certified_goal_error": 0.0, "certified_limit_excess": 0.0}
    worst["reached_goal_error"] = 0.0
    wrong = []
    for index, result in enumerate(results):
        certified = isinstance(result, Plan) and result.status == "certified"
        if not isinstance(result, Plan) or result.certificate is None:
            counts["explicit_failure"] += 1
            continue
        goal_error, excess = resimulate(result)
        worst["reached_goal_error"] = max(worst["reached_goal_error"], goal_error)
        if not certified:
            counts["explicit_failure"] += 1
            continue
        worst["certified_goal_error"] = max(worst["certified_goal_error"], goal_error)
        worst["certified_limit_excess"] = max(worst["certified_limit_excess"], excess)
        if goal_error <= GOAL_TOL and excess <= LIMIT_TOL:
            counts["certified"] += 1
        else:
            counts["silent_wrong"] += 1
            wrong.append({"index": index, "goal_error": goal_error, "limit_excess": excess})
    return {
        "certified": counts["certified"],
        "explicit_failure": counts["explicit_failure"],
        "silent_wrong": counts["silent_wrong"],
        "statuses": dict(sorted(statuses.items())),
        "resimulated_worst": worst,
        "silent_wrong_queries": wrong,
    }


def disagreements(first: list[Plan | PlanFailure], second: list[Plan | PlanFailure]) -> int:
    """Queries whose status or final time differ between two runs."""
    count = 0
    for a, b in zip(first, second, strict=True):
        same = str(a.status) == str(b.status)
        if same and isinstance(a, Plan) and isinstance(b, Plan):
            same = a.final_time == b.final_time
        count += not same
    return count


def run_robot(name: str, robot: Robot, starts: list, goals: list) -> dict[str, Any]:
    runs: dict[str, Any] = {}
    results: dict[int, list[Plan | PlanFailure]] = {}
    for workers in WORKER_COUNTS:
        print(f"{name}: {len(starts)} queries on {workers} worker(s) ...", flush=True)
        queries = [Query(i, start, goal) for i, (start, goal) in enumerate(zip(starts, goals))]
        found: list[Plan | PlanFailure | None] = [None] * len(queries)
        started = time.perf_counter()
        finished = []
        for index, result in plans_as_completed(
            robot, queries, workers=workers, max_time=MAX_TIME[name]
        ):
            found[index] = result
            finished.append(time.perf_counter() - started)
        results[workers] = [result for result in found if result is not None]
        wall = finished[-1]
        steady = (len(finished) - 1) / (finished[-1] - finished[0]) if len(finished) > 1 else None
        runs[str(workers)] = {
            "wall_s": wall,
            "plans_per_s": len(queries) / wall,
            "first_result_s": finished[0],
            "plans_per_s_after_first": steady,
        }
    first, last = WORKER_COUNTS[0], WORKER_COUNTS[-1]
    print(f"{name}: re-simulating the certified plans ...", flush=True)
    return {
        "queries": len(starts),
        "max_time_s": MAX_TIME[name],
        "runs": runs,
        "scaling": runs[str(last)]["plans_per_s"] / runs[str(first)]["plans_per_s"],
        "runs_disagree": disagreements(results[first], results[last]),
        "tally": tally(results[last]),
    }


def readme_block(results: dict[str, Any]) -> str:
    """The Markdown table of ``results``, and the machine it ran on."""
    lines = [
        "| robot | queries | max_time [s] | 1 worker [plans/s] | 2 workers [plans/s] | scaling "
        "| certified | explicit failure | silent wrong |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, row in results["robots"].items():
        runs, counts = row["runs"], row["tally"]
        lines.append(
            f"| {name} | {row['queries']} | {row['max_time_s']:g} | "
            f"{runs['1']['plans_per_s']:.3g} | {runs['2']['plans_per_s']:.3g} | "
            f"{row['scaling']:.2f} | {counts['certified']} | {counts['explicit_failure']} | "
            f"{counts['silent_wrong']} |"
        )
    machine = results["machine"]
    lines.append("")
    lines.append(
        f"({machine['cores']} cores shared with other work, 1-minute load "
        f"{machine['load_average_1min_at_start']:.2f} at the start; plans per second include "
        "the start of the worker processes.)"
    )
    return "\n".join(lines)


def write_readmes(results: dict[str, Any]) -> None:
    """Replace the block between :data:`BEGIN` and :data:`END` of every :data:`READMES`."""
    for readme in READMES:
        write_block(readme, BEGIN, END, readme_block(results))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--pendulum", type=int, default=PENDULUM_QUERIES, metavar="N")
    parser.add_argument("--ur5", type=int, default=UR5_QUERIES, metavar="N")
    parser.add_argument(
        "--report", action="store_true", help="only rewrite the READMEs' tables from the JSON"
    )
    args = parser.parse_args()
    if args.report:
        write_readmes(json.loads(RESULTS.read_text()))
        return
    load = os.getloadavg()[0]  # the machine is shared: how busy it was
    rng = np.random.default_rng(SEED)
    problems = {
        "double_pendulum": (Robot.from_urdf(PENDULUM_URDF), pendulum_queries(args.pendulum, rng)),
        "ur5": (Robot.from_example_robot_data("ur5"), ur5_queries(args.ur5, rng)),
    }
    robots = {
        name: run_robot(name, robot, *queries)
        for name, (robot, queries) in problems.items()
        if queries[0]
    }
    results = {
        "machine": {
            "platform": platform.platform(),
            "python": platform.python_version(),
            "cores": os.cpu_count(),
            "load_average_1min_at_start": load,
        },
        "seed": SEED,
        "goal_tol": GOAL_TOL,
        "limit_tol": LIMIT_TOL,
        "robots": robots,
    }
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    write_readmes(results)
    print(readme_block(results))
    print(f"wrote {RESULTS} and the tables of {', '.join(str(path) for path in READMES)}")


if __name__ == "__main__":
    main()
