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
``pip install -e ".[bench]"``) writes ``benchmarks/results/position_limits.json`` and
its quote in ``docs/velocity-limits.md``; ``--report`` only rewrites the quote from the
committed JSON.
Each motion takes up to :data:`IPOPT_MAX_CPU_TIME` of CPU plus :data:`LAGBANG_MAX_TIME`.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from _quotes import fmt, markers, write_block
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
DOC = HERE.parent / "docs" / "velocity-limits.md"
BEGIN, END = markers("position_limits.json", "python benchmarks/bench_position_limits.py --report")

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


def _within_speeds(lag: dict[str, Any]) -> bool:
    """Whether lagbang's trajectory stays within the speed limits (to 1e-6 relative)."""
    return float(lag.get("max_velocity_ratio", math.inf)) <= 1.0 + 1e-6


def summary_block(results: dict[str, Any]) -> str:
    """The Markdown that :data:`DOC` quotes between :data:`BEGIN` and :data:`END`."""
    settings, counts, rows = results["settings"], results["summary"], results["motions"]
    unsolved = counts["motions"] - counts["direct_solved"]
    statuses = ", ".join(f"{n} `{s}`" for s, n in sorted(counts["lagbang_statuses"].items()))
    inside = [row for row in rows if _within_speeds(row["lagbang"])]
    lines = [
        f"On {counts['motions']} seeded random rest-to-rest Panda motions (seed "
        f"{settings['seed']}; starts in the position box inset by {settings['margin']:.0%} of "
        f"each range, goals within {settings['displacement_rad']:g} rad per joint; commit "
        f"{results['commit']}) the velocity-limited optimum, the transcription with "
        f"N = {settings['intervals']} and no position bound replayed by `pinocchio.aba` + "
        f"SciPy, leaves the position limits on **{counts['direct_leaving_position_limits']} of "
        f"the {counts['direct_solved']}** motions it solved"
        + (f" ({unsolved} stopped at IPOPT's CPU-time limit)" if unsolved else "")
        + f". lagbang's velocity-limited plans ({settings['lagbang_max_time_s']:g} s budget): "
        f"{statuses}; {len(inside)} stay within the speed limits, and "
        f"{counts['lagbang_position_violations']} report a position violation, "
        f"{sum(bool(row['lagbang'].get('position_violations')) for row in inside)} of them "
        "within the speed limits; "
        f"{sum(row['lagbang']['final_time'] > row['toppra']['final_time'] for row in inside)} "
        f"of the {len(inside)} within them are slower than TOPP-RA's straight path.",
        "",
        "| motion | TOPP-RA t_f | transcription t_f | IPOPT | position excess [rad] "
        "| lagbang | t_f | max speed / limit | position violations |",
        "|---|---:|---:|---|---:|---|---:|---:|---|",
    ]
    for row in rows:
        direct, lag = row["direct_transcription"], row["lagbang"]
        check = direct.get("check") or {}
        excess = max(check["position_excess"]) if check.get("position_excess") else None
        lines.append(
            f"| {row['motion']} | {fmt(row['toppra'].get('final_time'), '.4f')} "
            f"| {fmt(direct.get('final_time'), '.4f')} | {direct.get('status', '–')} "
            f"| {fmt(excess, '.3g')} | {lag.get('status', lag.get('skipped', '–'))} "
            f"| {fmt(lag.get('final_time'), '.4f')} | {fmt(lag.get('max_velocity_ratio'), '.3g')} "
            f"| {', '.join(lag.get('position_violations', [])) or '–'} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=12, help="random motions (default 12)")
    parser.add_argument("--seed", type=int, default=18, help="random seed (default 18)")
    parser.add_argument(
        "--report", action="store_true", help="only rewrite the doc's quote from the JSON"
    )
    args = parser.parse_args(argv)
    if args.report:
        committed = json.loads(RESULTS.read_text())
        write_block(DOC, BEGIN, END, summary_block(committed))
        return committed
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
    write_block(DOC, BEGIN, END, summary_block(results))
    print(json.dumps(results["summary"], indent=2))
    return results


if __name__ == "__main__":
    main()
