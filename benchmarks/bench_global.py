"""The fastest plan, not just a certified one: the global benchmark of issue 19.

Seeded random rest-to-rest motions (:data:`ROBOTS`: how many per robot; start and
goal each uniform in the robot's :func:`box`, inside its position limits) of the
double pendulum, the r-theta arm, the three-link arm with gravity and without
(``gravity=0``), UR5 and Panda (example-robot-data, gravity on), torque limits only:
every :func:`lagbang.plan` call passes ``velocity_limits=None``, so the motions
are the torque-only optima (the URDF velocity and position limits are only checked,
and a plan that leaves them says ``limit_violation``; "certified" below is the
solver's certificate). Per motion:

- the default :func:`lagbang.plan` (``effort="global"``, its 60 s budget): status,
  t_f, wall time (:func:`time.perf_counter`), starts and certified extremals;
- the exhaustive lagbang run: ``effort="thorough"`` with :data:`THOROUGH_BUDGET`;
- the direct transcription (:mod:`global_transcription`, N = :data:`INTERVALS`)
  from each of its five starts, IPOPT stopped after :data:`BUDGETS`' ``ipopt``
  seconds, each solve's bang pattern (a stopped solve's too) refined by
  :func:`lagbang.minimum_time`.

The reference is the lowest t_f certified by any of them (the default plan's
extremals included). The summary per robot: the share of motions whose default plan
is certified and within :data:`RTOL` relative of the reference, the share certified,
and the default plan's median wall time.

Run ``python benchmarks/bench_global.py [--robots ...] [--count N]``; results go to
``benchmarks/results/global.json`` (rewritten after each motion, ``"partial": true``
until the last, or for a subset) and the summary into ``docs/search-effort.md``
(:mod:`global_report`; ``--report`` rewrites it from the JSON).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one BLAS thread per solver
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from _velocity_peers.transcription import VelocityTranscription
from global_report import RESULTS, write_doc
from global_transcription import GUESSES, Budgets, solve_and_refine

import lagbang
from lagbang import Robot
from lagbang._files import atomic_write

HERE = Path(__file__).resolve().parent
URDFS = HERE.parent / "robots"
SEED = 19
#: Shooting intervals of the transcription (issue 19: at least 100).
INTERVALS = 100
#: Relative gap to the reference within which a plan counts as the fastest.
RTOL = 1e-6
#: Relative margin under the reference from which a raw IPOPT t_f flags a faster basin.
IPOPT_BELOW = 1e-3
#: Robots: (builder, motions, joint-angle half-width [rad] of the sampling box).
ROBOTS: dict[str, tuple[Callable[[], Robot], int, float]] = {
    "double_pendulum": (lambda: Robot.from_urdf(URDFS / "double_pendulum.urdf"), 9, 2.0),
    "r_theta": (lambda: Robot.from_urdf(URDFS / "r_theta.urdf"), 9, 2.0),
    "three_link": (lambda: Robot.from_urdf(URDFS / "three_link.urdf"), 8, 2.0),
    "three_link_no_gravity": (
        lambda: Robot.from_urdf(URDFS / "three_link.urdf", gravity=0.0),
        8,
        2.0,
    ),
    "ur5": (lambda: Robot.from_example_robot_data("ur5"), 3, 1.5),
    "panda": (lambda: Robot.from_example_robot_data("panda"), 3, 1.5),
}
#: Budget [s] of the thorough lagbang run, by number of joints (up to 3, more).
THOROUGH_BUDGET = {"small": 15.0, "arm": 45.0}
#: IPOPT and refinement budgets [s], by number of joints.
BUDGETS = {"small": Budgets(ipopt=30.0, refine=10.0), "arm": Budgets(ipopt=50.0, refine=15.0)}


def size(robot: Robot) -> str:
    """``"small"`` (up to 3 joints) or ``"arm"``."""
    return "small" if robot.n_joints <= 3 else "arm"


def box(robot: Robot, half_width: float) -> tuple[np.ndarray, np.ndarray]:
    """The sampling box [rad or m]: the position limits cut to ``±half_width`` and
    shrunk by 10 % of their width on each side."""
    lo = np.maximum(robot.position_lower, -half_width)
    hi = np.minimum(robot.position_upper, half_width)
    margin = 0.1 * (hi - lo)
    return lo + margin, hi - margin


def motions(robot: Robot, name: str, count: int) -> list[tuple[list[float], list[float]]]:
    """The first ``count`` seeded motions of ``name`` (independent of the other robots)."""
    rng = np.random.default_rng([SEED, list(ROBOTS).index(name)])
    lo, hi = box(robot, ROBOTS[name][2])
    return [(rng.uniform(lo, hi).tolist(), rng.uniform(lo, hi).tolist()) for _ in range(count)]


def run_plan(
    robot: Robot, start: list[float], goal: list[float], **options: Any
) -> dict[str, Any]:
    """One torque-only :func:`lagbang.plan` and what it reports."""
    began = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        made = lagbang.plan(robot, start, goal, velocity_limits=None, **options)
    return {
        "status": made.status,
        "solver_status": made.solver.status,
        "final_time": made.final_time,
        "wall_s": time.perf_counter() - began,
        "starts": made.starts,
        "limit_violations": len(made.limit_violations),
        "singular_arc_named": "singular arc" in made.message,
        "extremals": [
            {"final_time": e.final_time, "structure": e.structure} for e in made.extremals
        ],
    }


def reference(row: dict[str, Any]) -> tuple[float | None, list[str]]:
    """The lowest certified t_f [s] of a motion's runs, and the runs that certified a t_f
    within :data:`RTOL` of it."""
    found = [(e["final_time"], key) for key in ("plan", "thorough") for e in row[key]["extremals"]]
    found += [
        (s["refined"]["final_time"], f"transcription {s['start']}")
        for s in row["transcription"]
        if s["refined"]["status"] == "certified"
    ]
    if not found:
        return None, []
    best = min(t for t, _ in found)
    return best, sorted({key for t, key in found if t <= best * (1 + RTOL)})


def motion_row(
    robot: Robot, transcription: VelocityTranscription, start: list[float], goal: list[float]
) -> dict[str, Any]:
    """Every run of one motion, the reference, and the default plan against it."""
    kind = size(robot)
    row: dict[str, Any] = {"start": start, "goal": goal}
    row["plan"] = run_plan(robot, start, goal)
    row["thorough"] = run_plan(
        robot, start, goal, effort="thorough", max_time=THOROUGH_BUDGET[kind]
    )
    row["transcription"] = solve_and_refine(
        transcription, robot, np.array(start), np.array(goal), BUDGETS[kind]
    )
    row["reference"], row["reference_from"] = reference(row)
    certified = row["plan"]["solver_status"] == "certified"
    row["gap"] = (
        None if row["reference"] is None else row["plan"]["final_time"] / row["reference"] - 1
    )
    row["within"] = certified and row["gap"] is not None and row["gap"] <= RTOL
    solved = [s["final_time"] for s in row["transcription"] if s["success"]]
    row["ipopt_best"] = min(solved, default=None)
    return row


def _below_reference(row: dict[str, Any]) -> bool:
    """Whether IPOPT's piecewise-constant torques reached the goal faster than
    :data:`IPOPT_BELOW` relative under the reference, or at all when no run certified
    one: a faster basin
    that no refinement certified (N = 100 piecewise-constant torques are otherwise
    slower than the exact switches)."""
    best, reference = row["ipopt_best"], row["reference"]
    return best is not None and (reference is None or best < reference * (1 - IPOPT_BELOW))


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-robot figures of ``rows`` (one robot's motions)."""
    n = len(rows)
    ipopt = [s for r in rows for s in r["transcription"]]
    return {
        "motions": n,
        "within_share": sum(r["within"] for r in rows) / n,
        "certified_share": sum(r["plan"]["solver_status"] == "certified" for r in rows) / n,
        "median_wall_s": statistics.median(r["plan"]["wall_s"] for r in rows),
        "no_reference": sum(r["reference"] is None for r in rows),
        "uncertified_naming_a_singular_arc": sum(
            r["plan"]["solver_status"] != "certified" and r["plan"]["singular_arc_named"]
            for r in rows
        ),
        "ipopt_succeeded": sum(s["success"] for s in ipopt),
        "ipopt_solves": len(ipopt),
        "refined_certified": sum(s["refined"]["status"] == "certified" for s in ipopt),
        "reference_found_by": {
            method: sum(any(k.startswith(method) for k in r["reference_from"]) for r in rows)
            for method in ("plan", "thorough", "transcription")
        },
        "ipopt_below_reference": [i for i, r in enumerate(rows) if _below_reference(r)],
        "misses": [
            {
                "motion": i,
                "plan_status": r["plan"]["solver_status"],
                "gap": r["gap"],
                "reference_from": r["reference_from"],
            }
            for i, r in enumerate(rows)
            if not r["within"]
        ],
    }


def _commit() -> str:
    return subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True
    ).stdout.strip()


def main(names: list[str], count: int | None) -> dict[str, Any]:
    """Run the motions of ``names`` (the first ``count`` of each, default all)."""
    results: dict[str, Any] = {
        "commit": _commit(),
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "load_average_start": os.getloadavg()[0],
        "partial": True,
        "settings": {
            "seed": SEED,
            "intervals": INTERVALS,
            "rtol": RTOL,
            "guesses": list(GUESSES),
            "thorough_budget_s": THOROUGH_BUDGET,
            "budgets_s": {k: vars(b) for k, b in BUDGETS.items()},
            "velocity_limits": None,
        },
        "robots": {},
    }
    began = time.perf_counter()
    for name in names:
        build, total, _ = ROBOTS[name]
        robot = build()
        kind = size(robot)
        transcription = VelocityTranscription(
            robot.model, INTERVALS, max_wall_time=BUDGETS[kind].ipopt
        )
        entry: dict[str, Any] = {"joints": robot.n_joints, "motions": []}
        results["robots"][name] = entry
        for start, goal in motions(robot, name, total if count is None else count):
            row = motion_row(robot, transcription, start, goal)
            entry["motions"].append(row)
            entry["summary"] = summary(entry["motions"])
            print(
                f"{name} {np.round(start, 2)} -> {np.round(goal, 2)}: plan "
                f"{row['plan']['final_time']:.6g} s ({row['plan']['solver_status']}, "
                f"{row['plan']['wall_s']:.2f} s), reference {row['reference']} "
                f"({row['reference_from']}), within {row['within']}",
                flush=True,
            )
            results["wall_s"] = time.perf_counter() - began
            _write(results)
    results["partial"] = count is not None or names != list(ROBOTS)
    results["load_average_end"] = os.getloadavg()[0]
    _write(results)
    return results


def _write(results: dict[str, Any]) -> None:
    with atomic_write(RESULTS) as stream:
        json.dump(results, stream, indent=1)
        stream.write("\n")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", nargs="+", choices=list(ROBOTS), default=list(ROBOTS))
    parser.add_argument("--count", type=int, help="motions per robot (default: all)")
    parser.add_argument("--report", action="store_true", help="rewrite the doc from the JSON")
    args = parser.parse_args()
    if args.report:
        write_doc(json.loads(RESULTS.read_text()))
        sys.exit()
    write_doc(main(args.robots, args.count))
