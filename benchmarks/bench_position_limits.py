"""How often a velocity-limited time-optimal motion leaves the position limits (issue 18).

Neither lagbang nor the peers bound joint positions: ``lagbang.plan`` checks them along
the trajectory and reports ``limit_violation``. Whether that happens often decides
whether position limits must become part of the optimum. This benchmark measures it
on seeded random rest-to-rest Panda motions (gravity, URDF torque and velocity limits):

- each start is uniform in the position box shrunk by :data:`MARGIN` of each joint's
  range, each goal the start plus a uniform displacement of at most
  :data:`DISPLACEMENT` per joint, clipped into the same box;
- TOPP-RA on the straight joint-space path (inside the box: the box is convex) gives
  the transcription's start and an upper bound of the free-path ``t_f``;
- the CasADi + IPOPT transcription of ``_velocity_peers/transcription.py`` (torque and
  velocity bounds, no position bound) is the velocity-limited optimum; its torques are
  replayed by ``pinocchio.aba`` + SciPy and the replay's excess over each joint's
  position limits recorded;
- ``lagbang.plan(..., velocity_limits="urdf", max_time=LAGBANG_MAX_TIME)``: its
  status and the position violations it reports itself.

``python benchmarks/bench_position_limits.py [--count N] [--seed S]`` (needs
``pip install -e ".[bench]"``) writes ``benchmarks/results/position_limits.json``.
Each motion takes up to :data:`IPOPT_MAX_CPU_TIME` of CPU plus :data:`LAGBANG_MAX_TIME`.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from _velocity_peers.toppra_ import solve_toppra
from _velocity_peers.transcription import (
    VelocityTranscription,
    initial_guesses,
    solve_transcription,
)
from bench_velocity_limits import _commit, first_run, plan_summary

import lagbang
from lagbang import Robot

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "position_limits.json"

#: Share of each joint's range kept clear at both ends for starts and goals.
MARGIN = 0.1
#: Largest displacement of a joint from start to goal [rad].
DISPLACEMENT = 1.5
#: A replay beyond a position limit by more than this [rad] counts as leaving it.
POSITION_TOL = 1e-6
#: lagbang's budget per plan [s].
LAGBANG_MAX_TIME = 30.0
#: Shooting intervals, IPOPT tolerance and CPU-time limit per solve [s] of the
#: transcription. Coarser than the velocity-limit benchmark's (N = 100, 1e-8): at that
#: size a random Panda motion's solve ran past 600 s on this machine. Whether the
#: optimum leaves the position box, and by how much, does not need t_f to 1e-4.
INTERVALS, IPOPT_TOL, IPOPT_MAX_CPU_TIME = 40, 1e-6, 240.0


def random_motions(robot: Robot, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (start, goal) pairs [rad], shape (nv,) each (module docstring)."""
    rng = np.random.default_rng(seed)
    lower, upper = robot.position_lower, robot.position_upper
    inset = MARGIN * (upper - lower)
    low, high = lower + inset, upper - inset
    motions = []
    for _ in range(count):
        start = rng.uniform(low, high)
        goal = np.clip(start + rng.uniform(-DISPLACEMENT, DISPLACEMENT, start.size), low, high)
        motions.append((start, goal))
    return motions


def run_motion(
    robot: Robot,
    transcription: VelocityTranscription,
    start: np.ndarray,
    goal: np.ndarray,
) -> dict[str, Any]:
    """TOPP-RA, the transcription (with its position excess) and lagbang on one motion."""
    tau_max, v_max = np.asarray(robot.upper, dtype=float), robot.velocity_limit
    limits = (robot.position_lower, robot.position_upper)
    row: dict[str, Any] = {"start": start.tolist(), "goal": goal.tolist()}
    toppra, trajectory = solve_toppra(robot.model, start, goal, tau_max, v_max)
    row["toppra"] = toppra.summary()
    if trajectory is None:
        row["direct_transcription"] = {"skipped": "TOPP-RA found no trajectory to start from"}
    else:
        guesses = initial_guesses(
            robot.model, trajectory, toppra.final_time, tau_max, transcription.intervals
        )
        direct, _ = solve_transcription(
            transcription, start, goal, tau_max, v_max, guesses, position_limits=limits
        )
        row["direct_transcription"] = direct.summary()
    made = first_run(
        lambda: lagbang.plan(
            robot, start, goal, velocity_limits="urdf", max_time=LAGBANG_MAX_TIME
        ),
        lambda plan: {
            **plan_summary(plan, robot, goal, tau_max, v_max),
            "position_violations": sorted(
                {v.joint for v in plan.limit_violations if v.kind.startswith("position")}
            ),
        },
    )
    row["lagbang"] = made
    return row


def _leaves(row: dict[str, Any]) -> bool | None:
    """Whether the transcription's replay leaves a position limit (None: no solve)."""
    direct = row["direct_transcription"]
    if not direct.get("success"):
        return None
    return max(direct["check"]["position_excess"]) > POSITION_TOL


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts over the motions: transcriptions solved and leaving the position limits,
    lagbang's statuses and plans that report a position violation."""
    leaves = [_leaves(row) for row in rows]
    statuses: dict[str, int] = {}
    for row in rows:
        status = str(row["lagbang"].get("status", "error"))
        statuses[status] = statuses.get(status, 0) + 1
    return {
        "motions": len(rows),
        "direct_solved": sum(leave is not None for leave in leaves),
        "direct_leaving_position_limits": sum(bool(leave) for leave in leaves),
        "lagbang_statuses": statuses,
        "lagbang_position_violations": sum(
            bool(row["lagbang"].get("position_violations")) for row in rows
        ),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=12, help="random motions (default 12)")
    parser.add_argument("--seed", type=int, default=18, help="random seed (default 18)")
    args = parser.parse_args(argv)
    robot = Robot.from_example_robot_data("panda")
    transcription = VelocityTranscription(
        robot.model, INTERVALS, tol=IPOPT_TOL, max_cpu_time=IPOPT_MAX_CPU_TIME
    )
    started = time.perf_counter()
    rows = []
    for k, (start, goal) in enumerate(random_motions(robot, args.count, args.seed)):
        row = {"motion": f"panda-{args.seed}-{k}", **run_motion(robot, transcription, start, goal)}
        rows.append(row)
        direct, lag = row["direct_transcription"], row["lagbang"]
        print(
            f"{row['motion']}: direct {direct.get('status')} t_f {direct.get('final_time')} "
            f"leaves {_leaves(row)}; lagbang {lag.get('status')} "
            f"position violations {lag.get('position_violations')}",
            flush=True,
        )
    results = {
        "commit": _commit(),
        "settings": {
            "robot": "panda",
            "count": args.count,
            "seed": args.seed,
            "margin": MARGIN,
            "displacement_rad": DISPLACEMENT,
            "position_tol_rad": POSITION_TOL,
            "lagbang_max_time_s": LAGBANG_MAX_TIME,
            "intervals": INTERVALS,
            "ipopt_tol": IPOPT_TOL,
            "ipopt_max_cpu_time_s": IPOPT_MAX_CPU_TIME,
        },
        "total_wall_s": time.perf_counter() - started,
        "summary": summary(rows),
        "motions": rows,
    }
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps(results["summary"], indent=2))
    return results


if __name__ == "__main__":
    main()
