"""Velocity-limited minimum time: lagbang beside TOPP-RA and a direct transcription (issue 18).

Runs, per motion of :data:`velocity_motions.VELOCITY_MOTIONS` (rest to rest,
gravity, URDF torque limits, the motion's velocity limits):

1. TOPP-RA on the straight joint-space path (``_velocity_peers/toppra_.py``,
   :data:`~_velocity_peers.toppra_.GRIDPOINTS` grid points), its trajectory
   sampled and checked with ``pinocchio.rnea``;
2. the CasADi + IPOPT direct transcription (``_velocity_peers/transcription.py``,
   N = :data:`~_velocity_peers.transcription.INTERVALS`, one RK4 step per
   interval) from TOPP-RA's trajectory, its torques replayed by ``pinocchio.aba`` +
   SciPy;
3. ``lagbang.plan(robot, start, goal, velocity_limits=...)`` when ``plan`` has that
   keyword (recorded as not available otherwise), its trajectory sampled against
   both limits.

Timing (this 2-core machine is shared and its speed drifts 2x within minutes):
:func:`time.perf_counter` wall and :func:`time.process_time` CPU times of each run.
TOPP-RA and lagbang take turns, :data:`REPEATS` timed runs each after one untimed
warm-up, so a slow spell falls on both; medians are reported, with every run in the
JSON; TOPP-RA's time is its solve (constraints, parametrisation, trajectory), not the
check. An IPOPT solve takes from a second to minutes here: solves repeat, up to
:data:`REPEATS`, only while they fit in :data:`DIRECT_BUDGET` (an arm's is solved and
timed once); the NLP build, once per robot, is reported apart. The 1-minute
load average before and after each motion is in the JSON: compare figures of one
run, not across runs.

``python benchmarks/bench_velocity_limits.py [--motions UR5-M1 ...] [--append]
[--max-wall-time S]`` (needs ``pip install -e ".[bench]"``) writes
``benchmarks/results/velocity_limits.json`` (``--append``: replaces only the rows of
the motions run, and lists each run under ``invocations``) and prints a Markdown table.
"""

from __future__ import annotations

import os

# One BLAS thread per solver, set before numpy and CasADi load (bench_minimum_time.py).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import importlib.metadata
import importlib.util
import inspect
import json
import math
import multiprocessing
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

if importlib.util.find_spec("toppra") is None or importlib.util.find_spec("casadi") is None:
    sys.exit(
        "bench_velocity_limits.py compares lagbang with TOPP-RA (toppra) and CasADi + IPOPT "
        '(casadi): install both by `pip install -e ".[bench]"`'
    )

import numpy as np
import pinocchio as pin
from _velocity_peers.toppra_ import GRIDPOINTS, solve_toppra
from _velocity_peers.transcription import (
    INTERVALS,
    IPOPT_MAX_WALL_TIME,
    VelocityTranscription,
    initial_guesses,
    solve_transcription,
)
from velocity_motions import VELOCITY_MOTIONS, VelocityMotion
from velocity_report import markdown_table

import lagbang
from lagbang import Robot

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "velocity_limits.json"

#: Timed runs of TOPP-RA and of lagbang per motion (after one untimed warm-up each).
REPEATS = 11
#: lagbang's first run is stopped after this [s] and the motion reported as skipped.
LAGBANG_TIMEOUT = 120.0
#: lagbang's timed runs stop early once they have taken this long [s].
ROW_BUDGET = 30.0
#: IPOPT solves repeat (up to REPEATS) while they fit in this [s]; an arm's takes longer.
DIRECT_BUDGET = 20.0
#: lagbang's own budget per plan [s] (``plan(max_time=...)``): an arm's search that
#: does not settle ends there with its status, instead of at LAGBANG_TIMEOUT.
LAGBANG_MAX_TIME = 30.0
#: Instants at which lagbang's trajectory is sampled against the limits.
LIMIT_SAMPLES = 4001


# -- lagbang ------------------------------------------------------------------
def lagbang_velocity_keyword() -> str | None:
    """Why ``lagbang.plan`` cannot take velocity limits, or None if it can."""
    if "velocity_limits" in inspect.signature(lagbang.plan).parameters:
        return None
    return "lagbang.plan has no velocity_limits keyword on this commit"


def plan_summary(
    plan: Any, robot: Robot, goal: np.ndarray, tau_max: np.ndarray, v_max: np.ndarray
) -> dict:
    """A :class:`lagbang.Plan`'s verdict and its trajectory against both limits
    (``goal``, shape (nv,) [rad or m]; limits [N·m or N], [rad/s or m/s]); a plan
    stopped by its budget (:class:`lagbang.OutOfTime`) is a ``time_limit`` verdict."""
    if isinstance(plan, lagbang.OutOfTime):
        return {"success": False, "status": "time_limit", "message": str(plan)}
    n = robot.n_joints
    times = np.linspace(0.0, plan.final_time, LIMIT_SAMPLES)
    states = plan.state(times)  # one integration of the whole trajectory, not one per sample
    torques = plan.torque(times)
    return {
        "success": bool(plan.success),
        "status": str(plan.status),
        "message": str(plan.message),
        "final_time": float(plan.final_time),
        "goal_error": float(
            max(np.max(np.abs(states[-1, :n] - goal)), np.max(np.abs(states[-1, n:])))
        ),
        "max_velocity_ratio": float(np.max(np.abs(states[:, n:]) / v_max)),
        "max_torque_ratio": float(np.max(np.abs(torques) / tau_max)),
        "check_samples": LIMIT_SAMPLES,
    }


def _first_plan(run: Callable[[], Any], summarise: Callable[[Any], dict], queue: Any) -> None:
    wall = time.perf_counter()
    try:
        plan = run()
    except Exception as exc:  # a lagbang error is a row of the table, not the end of the run
        queue.put(({"error": f"{type(exc).__name__}: {exc}"}, time.perf_counter() - wall))
        return
    wall = time.perf_counter() - wall
    queue.put((summarise(plan), wall))


def first_run(run: Callable[[], Any], summarise: Callable[[Any], dict]) -> dict:
    """``summarise(run())`` in a forked process stopped after :data:`LAGBANG_TIMEOUT`:
    with ``first_run_wall_s`` if it ran, else ``error`` or ``skipped``."""
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    process = context.Process(target=_first_plan, args=(run, summarise, queue))
    process.start()
    process.join(LAGBANG_TIMEOUT)
    if process.is_alive():
        process.terminate()
        process.join()
    if queue.empty():
        if process.exitcode not in (0, None) and process.exitcode != -15:
            return {"error": f"the first run's process ended with exit code {process.exitcode}"}
        return {"skipped": f"first run stopped after {LAGBANG_TIMEOUT:.0f} s"}
    out, wall = queue.get()
    return out if "error" in out else {**out, "first_run_wall_s": wall}


# -- one motion -----------------------------------------------------------------
def timed(func: Callable[[], object]) -> tuple[float, float]:
    wall, cpu = time.perf_counter(), time.process_time()
    func()
    return time.perf_counter() - wall, time.process_time() - cpu


def medians(walls: list[float], cpus: list[float]) -> dict[str, Any]:
    return {
        "runs": len(walls),
        "median_wall_s": statistics.median(walls) if walls else math.nan,
        "median_cpu_s": statistics.median(cpus) if cpus else math.nan,
        "wall_s": walls,
        "cpu_s": cpus,
    }


def run_motion(
    motion: VelocityMotion,
    transcriptions: dict[str, VelocityTranscription],
    max_wall_time: float = IPOPT_MAX_WALL_TIME,
    previous: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """One motion's row; with ``previous`` (its row of an earlier run) only lagbang is
    run, and the peers' figures are kept from that row."""
    robot = motion.load_robot()
    model = robot.model
    start, goal = motion.start_array, motion.goal_array
    tau_max, v_max = np.asarray(robot.upper, dtype=float), motion.velocity_limit(robot)
    row: dict[str, Any] = {
        "motion": motion.name,
        "robot": motion.robot,
        "start": list(motion.start),
        "goal": list(motion.goal),
        "torque_limits": tau_max.tolist(),
        "velocity_limits": v_max.tolist(),
        "load_before": os.getloadavg()[0],
    }

    # TOPP-RA and lagbang, taking turns
    def toppra_run() -> Any:
        return solve_toppra(model, start, goal, tau_max, v_max)

    toppra, trajectory = toppra_run() if previous is None else (None, None)  # warm-up
    reason = lagbang_velocity_keyword()

    def lagbang_run() -> Any:
        try:
            return lagbang.plan(
                robot, start, goal, velocity_limits=v_max, max_time=LAGBANG_MAX_TIME
            )
        except lagbang.OutOfTime as error:  # the budget ran out while checking the limits
            return error

    lag: dict[str, Any] = {"available": reason is None}
    if reason is not None:
        lag["reason"] = reason
    else:
        first = first_run(
            lagbang_run, lambda plan: plan_summary(plan, robot, goal, tau_max, v_max)
        )
        lag.update(first)
        if "first_run_wall_s" in lag:
            lagbang_run()  # warm-up after the fork
    t_walls, t_cpus, l_walls, l_cpus = [], [], [], []
    loop = time.perf_counter()
    for _ in range(REPEATS):
        if previous is None:
            again, _ = toppra_run()  # its own times: the solve, not the check
            t_walls.append(again.wall_time)
            t_cpus.append(again.cpu_time)
        if "first_run_wall_s" in lag and time.perf_counter() - loop <= ROW_BUDGET:
            wall, cpu = timed(lagbang_run)
            l_walls.append(wall)
            l_cpus.append(cpu)
    if l_walls:
        lag.update(medians(l_walls, l_cpus))
    if previous is not None:  # lagbang only: the peers' figures of an earlier run
        lag["commit"] = _commit()
        row = {**previous, "lagbang": lag, "load_before": row["load_before"]}
        row["ratios"] = ratios(row)
        row["load_after"] = os.getloadavg()[0]
        return row
    assert toppra is not None
    row["toppra"] = {**toppra.summary(), **medians(t_walls, t_cpus)}
    row["lagbang"] = lag

    # the direct transcription, from TOPP-RA's trajectory
    if motion.robot not in transcriptions:
        transcriptions[motion.robot] = VelocityTranscription(model, max_wall_time=max_wall_time)
    transcription = transcriptions[motion.robot]
    if trajectory is None:
        row["direct_transcription"] = {"skipped": "TOPP-RA found no trajectory to start from"}
    else:
        guesses = initial_guesses(model, trajectory, toppra.final_time, tau_max)
        walls: list[float] = []
        cpus: list[float] = []
        while not walls or (len(walls) < REPEATS and sum(walls) + walls[-1] <= DIRECT_BUDGET):
            direct, _ = solve_transcription(transcription, start, goal, tau_max, v_max, guesses)
            walls.append(direct.wall_time)
            cpus.append(direct.cpu_time)
        row["direct_transcription"] = {
            **direct.summary(),
            **medians(walls, cpus),
            "max_wall_time_s": max_wall_time,
        }
    row["ratios"] = ratios(row)
    row["load_after"] = os.getloadavg()[0]
    return row


def ratios(row: dict[str, Any]) -> dict[str, float | None]:
    """t_f and median-wall-time ratios between the three methods (None where one is
    missing or failed: IPOPT stopped by its time limit, say)."""

    def get(method: str, key: str) -> float:
        """The figure, NaN when missing or when the method failed (a t_f that is no minimum)."""
        value = row[method].get(key, math.nan)
        if value is None or not row[method].get("success", False):
            return math.nan
        return float(value)

    tf = {m: get(m, "final_time") for m in ("lagbang", "toppra", "direct_transcription")}
    wall = {m: get(m, "median_wall_s") for m in tf}
    pairs = {
        "tf_lagbang_over_toppra": (tf["lagbang"], tf["toppra"]),
        "tf_lagbang_over_direct": (tf["lagbang"], tf["direct_transcription"]),
        "tf_direct_over_toppra": (tf["direct_transcription"], tf["toppra"]),
        "wall_toppra_over_lagbang": (wall["toppra"], wall["lagbang"]),
        "wall_direct_over_lagbang": (wall["direct_transcription"], wall["lagbang"]),
    }
    out: dict[str, float | None] = {}
    for key, (num, den) in pairs.items():
        out[key] = num / den if math.isfinite(num / den) else None
    return out


def _commit() -> str:
    out = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True
    )
    return out.stdout.strip()


def _invocation(results: dict[str, Any]) -> dict[str, Any]:
    keys = ("commit", "started", "settings", "total_wall_s")
    return {
        **{k: results.get(k) for k in keys},
        "motions": [r["motion"] for r in results["motions"]],
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--motions", nargs="*", help="names of the motions to run (default all)")
    parser.add_argument(
        "--max-wall-time",
        type=float,
        default=IPOPT_MAX_WALL_TIME,
        help=f"IPOPT's max_wall_time per solve [s] (default {IPOPT_MAX_WALL_TIME:g})",
    )
    parser.add_argument(
        "--lagbang-only",
        action="store_true",
        help="with --append: rerun only lagbang on these motions, keeping the peers' "
        "figures of the earlier run (lagbang's entry then names its own commit)",
    )
    parser.add_argument(
        "--append",
        action="store_true",
        help="replace only these motions' rows of the existing JSON (each run is listed "
        "under 'invocations')",
    )
    args = parser.parse_args(argv)
    motions = [m for m in VELOCITY_MOTIONS if not args.motions or m.name in args.motions]
    unknown = set(args.motions or ()) - {m.name for m in VELOCITY_MOTIONS}
    if unknown:
        names = [m.name for m in VELOCITY_MOTIONS]
        parser.error(f"unknown motions {sorted(unknown)}; choose from {names}")
    kept: list[dict[str, Any]] = []
    invocations: list[dict[str, Any]] = []
    earlier: dict[str, dict[str, Any]] = {}
    if args.lagbang_only and not (args.append and RESULTS.is_file()):
        parser.error("--lagbang-only needs --append and an existing results file")
    if args.append and RESULTS.is_file():
        previous = json.loads(RESULTS.read_text())
        invocations = previous.get("invocations") or [_invocation(previous)]
        kept = [r for r in previous["motions"] if r["motion"] not in {m.name for m in motions}]
        if args.lagbang_only:
            earlier = {r["motion"]: r for r in previous["motions"]}
    start = time.perf_counter()
    transcriptions: dict[str, VelocityTranscription] = {}
    rows: list[dict[str, Any]] = []
    results: dict[str, Any] = {
        "commit": _commit(),
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "toppra": importlib.metadata.version("toppra"),
        "casadi": importlib.metadata.version("casadi"),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "settings": {
            "repeats": REPEATS,
            "row_budget_s": ROW_BUDGET,
            "direct_budget_s": DIRECT_BUDGET,
            "lagbang_timeout_s": LAGBANG_TIMEOUT,
            "toppra_gridpoints": GRIDPOINTS,
            "intervals": INTERVALS,
            "ipopt_max_wall_time_s": args.max_wall_time,
            "limit_samples": LIMIT_SAMPLES,
        },
    }
    order = {m.name: k for k, m in enumerate(VELOCITY_MOTIONS)}
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    for motion in motions:  # the JSON is rewritten after each motion
        print(f"{motion.name} ...", flush=True)
        rows.append(
            run_motion(motion, transcriptions, args.max_wall_time, earlier.get(motion.name))
        )
        results["build_s"] = {name: t.build_time for name, t in transcriptions.items()}
        results["total_wall_s"] = time.perf_counter() - start
        results["motions"] = rows
        this = _invocation(results)
        results["invocations"] = [*invocations, this] if invocations else [this]
        results["motions"] = sorted(kept + rows, key=lambda r: order[r["motion"]])
        RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(markdown_table(results))
    print(f"results written to {RESULTS}; `python benchmarks/velocity_report.py` quotes them")
    return results


if __name__ == "__main__":
    main()
