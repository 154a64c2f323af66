"""Time to a certified minimum-time schedule, against a direct transcription (issue 4).

Measures, in one run:

1. :func:`lagbang.minimum_time` on every thesis example
   (``thesis.EXAMPLES + thesis.URDF_EXAMPLES``) from the thesis's guess, and
   from no guess once per distinct problem: median wall time
   (:func:`time.perf_counter`) and CPU time (:func:`time.process_time`) of
   :data:`REPEATS` runs, fewer for slow ones, more for fast ones (up to
   :data:`MAX_REPEATS`, within :data:`ROW_BUDGET`); a run
   that exceeds :data:`TIMEOUT` is stopped and reported as skipped.
2. Side by side, the same problems as a direct free-final-time transcription
   (``_casadi_models.py``: CasADi + IPOPT, multiple shooting, N = 200
   piecewise-constant controls, one RK4 step per interval). From the guess,
   IPOPT starts from the thesis guess's trajectory (states simulated under the
   guess schedule, its bang-bang controls, its t_f) -- the information lagbang
   gets; with no guess, from the straight line between the boundary states,
   zero controls and the guess's t_f. Times are IPOPT solve times only (the
   NLP is built once per model, not counted), each solve right after one of
   lagbang's timed runs, so that both see the same state of the machine.
   IPOPT's controls are replayed
   through lagbang's accurate integrator to report the terminal error they
   really reach. Three speed ratios per row: of the two medians, paired
   (:func:`paired_ratio`), and of the two fastest runs (timeit's best of N:
   each method's least disturbed run; lagbang's millisecond runs spread more
   than IPOPT's 20-600 ms solves on this machine: the JSON has every run).
3. UR5 rest-to-rest motions with gravity (:data:`UR5_MOTIONS`), from a
   double-integrator guess and from no guess, and one more run from no guess
   with its simulations and certificates counted and timed by kind
   (:func:`time_budget`).
4. Scaling: one ``simulate(..., sensitivities=True)`` on 2-, 6- and 7-joint
   robots, on the compiled arcs and on SciPy's DOP853 with the Python
   right-hand side (its calls and per-call cost), and on the double pendulum
   with 1..8 switches per control (arcs), plus ``minimum_time`` from those
   guesses.

Run ``python benchmarks/bench_minimum_time.py`` (needs ``pip install -e ".[bench]"``);
results go to ``benchmarks/results/minimum_time.json`` and a Markdown table is printed.
"""

from __future__ import annotations

import os

# One thread per solver, set before numpy and CasADi load their BLAS: lagbang runs
# single-threaded BLAS, and CasADi's own OpenBLAS otherwise leaves threads spinning
# after each IPOPT solve, which slowed the next lagbang run and showed as CPU time
# above wall time.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import importlib.metadata
import importlib.util
import json
import math
import multiprocessing
import platform
import statistics
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

if importlib.util.find_spec("casadi") is None:
    sys.exit(
        "bench_minimum_time.py compares lagbang with CasADi + IPOPT, which is not installed: "
        'install it by `pip install -e ".[bench]"`'
    )

import numpy as np
import pinocchio as pin
from _casadi_models import DirectTranscription, guess_trajectory, model_check, model_for

from lagbang import (
    ControlAffineSystem,
    Robot,
    Schedule,
    certify,
    minimum_time,
    simulate,
    thesis,
)
from lagbang.optimize._problem import SwitchingTimeProblem
from lagbang.thesis import ThesisExample

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "minimum_time.json"
ROBOTS_DIR = HERE.parent / "robots"

#: Runs per measurement: REPEATS while lagbang's runs fit in ROW_BUDGET [s], and more,
#: up to MAX_REPEATS, while a row's turns (both methods' runs) fit in it. Millisecond
#: rows then take ~100 turns over 5 s instead of 21 over ~0.5 s: their medians span
#: more of this machine's slow spells (2x, seconds to minutes) rather than falling
#: inside one (Ex. 2.1a: 1.2 and 2.3 ms medians, 21 runs each, in two committed runs).
REPEATS, MAX_REPEATS, ROW_BUDGET = 21, 101, 5.0
#: A single lagbang run longer than this [s] is stopped and reported as skipped.
TIMEOUT = 45.0
#: Limit [s] on the UR5 run from a guess (half of it from no guess).
UR5_TIMEOUT = 60.0
#: Limit [s] on the one Panda run: its rounds chatter, and it ends not certified
#: after ~2 min (every start's rounds stopped by minimum_time's chatter test).
PANDA_TIMEOUT = 240.0
#: Shooting intervals of the direct transcription.
INTERVALS = 200
#: Slack [s] in "lagbang's t_f <= CasADi's t_f".
TF_SLACK = 1e-6
#: Targets of issue 4.
TARGET_MEDIAN, TARGET_SPEEDUP, TARGET_UR5 = 0.1, 10.0, 1.0


# -- timing -----------------------------------------------------------------
def summary(result: Any) -> dict[str, Any]:
    """The JSON-ready part of a :class:`lagbang.MinimumTimeResult`."""
    return {
        "status": result.status,
        "certified": bool(result.success),
        "final_time": float(result.final_time),
        "structure": result.structure,
        "iterations": int(result.iterations),
        "rounds": int(result.rounds),
        "terminal_error": float(np.linalg.norm(result.terminal_error)),
        "message": result.message,
    }


def _child(run: Callable[..., Any], queue: Any) -> None:
    wall, cpu = time.perf_counter(), time.process_time()
    out = summary(run(progress=lambda line: queue.put(("progress", line))))
    queue.put(("done", (out, time.perf_counter() - wall, time.process_time() - cpu)))


def timed_runs(
    run: Callable[..., Any],
    timeout: float = TIMEOUT,
    companion: Callable[[], object] | None = None,
    repeat: bool = True,
) -> dict[str, Any]:
    """Median wall and CPU time [s] of ``run(progress=...)`` (a ``minimum_time`` call).

    The first run happens in a forked process that is stopped after
    ``timeout`` [s] (its last progress line is kept); if it finishes, it is
    not timed (a warm-up, as IPOPT's NLP build is not timed: its wall time is
    kept as ``first_run_wall_s``), nor is one more run in this process (the
    first after a fork pays for copy-on-write page faults: ``after_fork_wall_s``
    in the JSON), and the timed runs follow while fewer than
    :data:`REPEATS` have run and the next one is expected to end within
    :data:`ROW_BUDGET`, and beyond that, up to :data:`MAX_REPEATS`, while the
    next turn (timed and untimed runs of both methods) is expected to end
    within :data:`ROW_BUDGET` of the first.

    ``companion`` (the direct transcription's solves, which time themselves)
    is called after every timed run: the two methods take turns, so a slow
    spell of the machine falls on both (this 2-core machine's speed drifted
    by 2x within minutes between runs of this script). Each turn starts with
    an untimed run (``warm_run_wall_s`` in the JSON): right after an IPOPT
    solve a lagbang run is slower than the next one (IPOPT's working set
    evicts lagbang's from the caches), so both are timed warm, as in
    back-to-back repeats.

    With ``repeat=False`` the forked run is the only one (for a run of
    minutes, timed once): its wall time is ``first_run_wall_s``.
    """
    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    process = context.Process(target=_child, args=(run, queue))
    process.start()
    process.join(timeout)
    alive = process.is_alive()
    if alive:
        process.terminate()
        process.join()
    progress, done = [], None
    while not queue.empty():
        kind, payload = queue.get()
        if kind == "progress":
            progress.append(payload)
        else:
            done = payload
    if done is None:
        why = f"stopped after {timeout:.0f} s" if alive else f"exit code {process.exitcode}"
        return {"skipped": why, "timeout_s": timeout, "progress": progress}
    out, first_wall, _ = done
    if not repeat:  # the one run in the forked process is the measurement
        return {**out, "runs": 1, "first_run_wall_s": first_wall, "progress": progress}
    after_fork = time.perf_counter()
    run()  # warm-up after the fork
    after_fork = time.perf_counter() - after_fork
    walls: list[float] = []
    cpus: list[float] = []
    warm: list[float] = []
    loop_start = time.perf_counter()
    while len(walls) < MAX_REPEATS and (
        not walls
        or (len(walls) < REPEATS and sum(walls) + statistics.median(walls) <= ROW_BUDGET)
        # elapsed + one more turn of the average length (both methods' runs)
        or (time.perf_counter() - loop_start) * (1.0 + 1.0 / len(walls)) <= ROW_BUDGET
    ):
        if companion is not None and walls:
            start_wall = time.perf_counter()
            run()  # warm again after the companion's turn
            warm.append(time.perf_counter() - start_wall)
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        run()
        walls.append(time.perf_counter() - start_wall)
        cpus.append(time.process_time() - start_cpu)
        if companion is not None:
            companion()
    return {
        **out,
        "runs": len(walls),
        "median_wall_s": statistics.median(walls),
        "median_cpu_s": statistics.median(cpus),
        "wall_s": walls,
        "first_run_wall_s": first_wall,
        "after_fork_wall_s": after_fork,
        "warm_run_wall_s": warm,
        "progress": progress,
    }


def median_time(func: Callable[[], object], repeats: int = REPEATS) -> tuple[float, float]:
    """Median wall and CPU time [s] of ``func()`` over ``repeats`` runs."""
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        func()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)


# -- the direct transcription --------------------------------------------------
def replay_error(system: Any, x0: np.ndarray, target: np.ndarray, result: Any) -> float:
    """Terminal error norm of IPOPT's piecewise-constant controls, integrated accurately."""
    x, h = np.array(x0, dtype=float), result.final_time / INTERVALS
    try:
        for u in result.controls:
            x, _ = system.propagate(x, u, h)
    except FloatingPointError:
        return float("inf")
    return float(np.linalg.norm(x - target))


def paired_runs(
    run: Callable[..., Any],
    transcription: DirectTranscription,
    system: Any,
    ex: ThesisExample,
    states: np.ndarray | None = None,
    controls: np.ndarray | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """:func:`timed_runs` of lagbang's ``run`` taking turns with the transcription's
    IPOPT solves (alone when lagbang's run is skipped): median IPOPT solve time,
    t_f and status. Each turn is an untimed solve, then a timed one."""
    tf = ex.guess.final_time
    first = transcription.solve(ex.x0, ex.target, tf, states, controls)
    timed: list[Any] = []
    warm: list[float] = []

    def turn() -> None:
        # warm after lagbang's turn
        warm.append(transcription.solve(ex.x0, ex.target, tf, states, controls).wall_time)
        timed.append(transcription.solve(ex.x0, ex.target, tf, states, controls))

    lag = timed_runs(run, companion=turn)
    while not timed or (  # lagbang skipped: IPOPT's timed solves alone
        "skipped" in lag and len(timed) < REPEATS and sum(r.wall_time for r in timed) <= ROW_BUDGET
    ):
        timed.append(transcription.solve(ex.x0, ex.target, tf, states, controls))
    direct = {
        "final_time": first.final_time,
        "status": first.status,
        "success": first.success,
        "iterations": first.iterations,
        "replay_terminal_error": replay_error(system, ex.x0, ex.target, first),
        "runs": len(timed),
        "wall_s": [r.wall_time for r in timed],
        "warm_run_wall_s": warm,
        "median_wall_s": statistics.median(r.wall_time for r in timed),
        "median_cpu_s": statistics.median(r.cpu_time for r in timed),
        "build_s": transcription.build_time,
    }
    return lag, direct


# -- sections ---------------------------------------------------------------
def thesis_rows() -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """lagbang and CasADi on every example from the guess, and once per problem from none."""
    transcriptions: dict[str, DirectTranscription] = {}
    with_guess, without_guess, seen = [], [], set()
    for ex in thesis.EXAMPLES + thesis.URDF_EXAMPLES:
        system = ex.system()
        model = model_for(ex.key)
        kind = model.dynamics.name() + ("-urdf" if ex.key.endswith("-urdf") else "")
        if kind not in transcriptions:
            transcriptions[kind] = DirectTranscription(model, INTERVALS)
        transcription = transcriptions[kind]
        mismatch = model_check(model, system, ex.x0)
        print(f"{ex.key}: from the guess ...", flush=True)
        states, controls = guess_trajectory(system, ex, INTERVALS)
        lag, direct = paired_runs(
            lambda s=system, e=ex, **kw: minimum_time(s, e.x0, e.target, e.guess, **kw),
            transcription,
            system,
            ex,
            states,
            controls,
        )
        with_guess.append(row(ex, lag, direct, mismatch))

        problem = (kind, ex.x0.tobytes(), ex.target.tobytes())
        if problem in seen:
            continue
        seen.add(problem)
        print(f"{ex.key}: from no guess ...", flush=True)
        lag, direct = paired_runs(
            lambda s=system, e=ex, **kw: minimum_time(s, e.x0, e.target, **kw),
            transcription,
            system,
            ex,
        )
        without_guess.append(row(ex, lag, direct, mismatch))
    return with_guess, without_guess


def row(ex: ThesisExample, lag: dict[str, Any], direct: dict[str, Any], mismatch: float) -> dict:
    out: dict[str, Any] = {
        "key": ex.key,
        "title": ex.title,
        "lagbang": lag,
        "casadi": direct,
        "casadi_model_max_abs_difference": mismatch,
    }
    if "median_wall_s" in lag:
        out["ratio_casadi_over_lagbang"] = direct["median_wall_s"] / lag["median_wall_s"]
        out["paired_ratio_casadi_over_lagbang"] = paired_ratio(lag["wall_s"], direct["wall_s"])
        out["best_ratio_casadi_over_lagbang"] = min(direct["wall_s"]) / min(lag["wall_s"])
        out["lagbang_tf_not_larger"] = lag["final_time"] <= direct["final_time"] + TF_SLACK
    return out


def paired_ratio(lagbang_walls: list[float], ipopt_walls: list[float]) -> float:
    """Median over the turns of (IPOPT solve time / the lagbang run just after it).

    In :func:`paired_runs` the timed IPOPT solve ``i`` follows lagbang's timed
    run ``i`` and precedes its timed run ``i + 1``, with only lagbang's untimed
    warm run between them: the two are milliseconds apart, so a slow spell of
    the machine (they last from tens of milliseconds to minutes here) scales
    both, and their ratio cancels it, where the ratio of the two medians keeps
    whichever spell fell on one method's runs more than on the other's.
    """
    pairs = [ipopt / lag for ipopt, lag in zip(ipopt_walls, lagbang_walls[1:])]
    return statistics.median(pairs) if pairs else math.nan


UR5_Q0 = np.array([0.0, -1.2, 1.0, -0.5, 0.8, 0.3])
UR5_MOTION = np.array([0.5, -0.4, 0.6, 0.3, -0.5, 0.7])
#: UR5 rest-to-rest motions (start q [rad], displacement [rad]): the shoulder only
#: (the wrist must still be held against gravity and coupling), and every joint.
UR5_MOTIONS = {
    "shoulder 30 deg, lift -20 deg from zero": (
        np.zeros(6),
        np.deg2rad([30.0, -20.0, 0.0, 0.0, 0.0, 0.0]),
    ),
    "every joint 0.3-0.7 rad": (UR5_Q0, UR5_MOTION),
}


def rest_to_rest(
    robot: Robot, q0: np.ndarray, dq: np.ndarray
) -> tuple[np.ndarray, np.ndarray, Schedule]:
    """Boundary states and a guess: per joint sign of ``dq``, one switch, t_f from
    double integrators with acceleration ``upper / M_jj`` at ``q0``."""
    n = robot.n_joints
    x0 = np.concatenate([q0, np.zeros(n)])
    target = np.concatenate([q0 + dq, np.zeros(n)])
    model = robot.model
    M = pin.crba(model, model.createData(), robot.configuration(q0))
    tf = float(np.max(2.0 * np.sqrt(np.abs(dq) * np.diag(M) / robot.upper)))
    guess = Schedule(np.where(dq >= 0, 1, -1), [[0.5 * tf]] * n, tf)
    return x0, target, guess


def ur5_section() -> list[dict[str, Any]]:
    robot = Robot.from_example_robot_data("ur5")
    runs = []
    for name, (q0, dq) in UR5_MOTIONS.items():
        x0, target, guess = rest_to_rest(robot, q0, dq)
        print(f"UR5 {name}: from a double-integrator guess ...", flush=True)
        with_guess = timed_runs(
            lambda x0=x0, target=target, guess=guess, **kw: minimum_time(
                robot, x0, target, guess, **kw
            ),
            UR5_TIMEOUT,
        )
        print(f"UR5 {name}: from no guess ...", flush=True)
        without_guess = timed_runs(
            lambda x0=x0, target=target, **kw: minimum_time(robot, x0, target, **kw), UR5_TIMEOUT
        )
        runs.append(
            {
                "motion": name,
                "q0_rad": q0.tolist(),
                "dq_rad": dq.tolist(),
                "gravity": True,
                "guess": guess.to_dict(),
                "from_guess": with_guess,
                "from_no_guess": without_guess,
                "where_the_time_goes": time_budget(robot, x0, target),
            }
        )
    return runs


def time_budget(robot: Robot, x0: np.ndarray, target: np.ndarray) -> dict[str, Any]:
    """One ``minimum_time`` from no guess with its simulations and certificates counted
    and timed by kind, and its result's switching functions at the old singular
    threshold (1e-3): for each flagged interval, the peak of |sigma|/scale between
    consecutive switches of that control inside it (its sign is checked there)."""
    counts: dict[str, list[float]] = {}
    originals = {
        "residual_and_jacobian": SwitchingTimeProblem.residual_and_jacobian,
        "residual": SwitchingTimeProblem.residual,
    }

    def counted(kind: str, method: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                entry = counts.setdefault(kind, [0, 0.0])
                entry[0] += 1
                entry[1] += time.perf_counter() - start

        return wrapper

    # The module whose rounds certify (lagbang.search.rounds).
    minimum_time_module: Any = sys.modules["lagbang.search.rounds"]
    certify_original = minimum_time_module.certify
    for kind, method in originals.items():
        setattr(SwitchingTimeProblem, kind, counted(kind, method))
    minimum_time_module.certify = counted("certify", certify_original)
    try:
        wall = time.perf_counter()
        result = minimum_time(robot, x0, target)
        wall = time.perf_counter() - wall
    finally:
        for kind, method in originals.items():
            setattr(SwitchingTimeProblem, kind, method)
        minimum_time_module.certify = certify_original
    loose = certify(robot, x0, result.schedule, target=target, singular_tol=1e-3)
    flagged = []
    for check, sigma in zip(loose.control_checks, loose.switching_functions.T):
        for a, b in check.singular_intervals:
            cuts = np.concatenate(
                [[a], check.switch_times[(check.switch_times > a) & (check.switch_times < b)], [b]]
            )
            peaks = [
                float(
                    np.max(np.abs(sigma[(loose.times >= lo) & (loose.times <= hi)])) / check.scale
                )
                for lo, hi in zip(cuts[:-1], cuts[1:])
            ]
            flagged.append(
                {
                    "control": check.name,
                    "interval_s": [a, b],
                    "switches_inside_s": cuts[1:-1].tolist(),
                    "peak_abs_sigma_over_scale_between_switches": peaks,
                }
            )
    return {
        "wall_s": wall,
        "status": result.status,
        "calls": {
            "simulations_with_sensitivities": counts.get("residual_and_jacobian", [0, 0.0]),
            "simulations_state_only": counts.get("residual", [0, 0.0]),
            "certificates": counts.get("certify", [0, 0.0]),
        },
        "singular_at_old_threshold_1e-3": flagged,
    }


def staggered(m: int, switches: int, tf: float) -> list[np.ndarray]:
    """``switches`` evenly spaced times per control, control j shifted by j/(m+1) of a gap."""
    gap = tf / (switches + 1)
    return [gap * (np.arange(1, switches + 1) + (j - 0.5 * (m - 1)) / (m + 1)) for j in range(m)]


def rhs_cost(robot: Robot, schedule: Schedule, x0: np.ndarray) -> dict[str, Any]:
    """One simulate with sensitivities on the compiled arcs (``Robot.propagate_arcs``), and
    the same on SciPy's DOP853 with the Python right-hand side (calls, per-call costs)."""
    wall, cpu = median_time(lambda: simulate(robot, x0, schedule, sensitivities=True))
    calls = [0]
    counted = robot.dynamics_and_jacobian

    def counting(x: np.ndarray, u: np.ndarray) -> Any:
        calls[0] += 1
        return counted(x, u)

    # The base class's arcs: one SciPy DOP853 integration per arc, Python right-hand side.
    robot.propagate = types.MethodType(ControlAffineSystem.propagate, robot)  # type: ignore[method-assign]
    robot.propagate_arcs = types.MethodType(ControlAffineSystem.propagate_arcs, robot)  # type: ignore[method-assign]
    robot.dynamics_and_jacobian = counting  # type: ignore[method-assign]
    simulate(robot, x0, schedule, sensitivities=True)
    del robot.dynamics_and_jacobian
    python_wall, python_cpu = median_time(
        lambda: simulate(robot, x0, schedule, sensitivities=True)
    )
    del robot.propagate, robot.propagate_arcs
    u = robot.control(schedule.initial)
    bare = median_time(lambda: [robot.dynamics_and_jacobian(x0, u) for _ in range(200)])[1] / 200
    n = robot.n_states
    jac, phi = np.ones((n, n)), np.ones((n, n))
    matmul = median_time(lambda: [jac @ phi for _ in range(2000)])[1] / 2000
    return {
        "joints": robot.n_joints,
        "states": n,
        "arcs": int(len(schedule.to_vector())),
        "median_wall_s": wall,
        "median_cpu_s": cpu,
        "python_median_wall_s": python_wall,
        "python_median_cpu_s": python_cpu,
        "python_over_compiled_cpu": python_cpu / cpu,
        "rhs_calls": calls[0],
        "cpu_us_per_rhs": 1e6 * python_cpu / calls[0],
        "cpu_us_dynamics_and_jacobian": 1e6 * bare,
        "cpu_us_variational_matmul": 1e6 * matmul,
    }


def scaling_section() -> dict[str, Any]:
    robots = {
        "double_pendulum": Robot.from_urdf(ROBOTS_DIR / "double_pendulum.urdf"),
        "ur5": Robot.from_example_robot_data("ur5"),
        "panda": Robot.from_example_robot_data("panda"),
    }
    starts = {
        "double_pendulum": (np.zeros(2), np.array([-np.pi / 3, 2 * np.pi / 3])),
        "ur5": (UR5_Q0, UR5_MOTION),
        "panda": (
            np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]),
            np.array([0.5, 0.4, -0.5, 0.6, 0.5, -0.4, 0.7]),
        ),
    }
    print("scaling with joints ...", flush=True)
    joints = {}
    for name, robot in robots.items():
        x0, target, guess = rest_to_rest(robot, *starts[name])
        schedule = Schedule(guess.initial, staggered(robot.n_controls, 2, 0.3), 0.3)
        joints[name] = rhs_cost(robot, schedule, x0)
    joints["double_pendulum"]["minimum_time"] = "see thesis row 5.4a-1-urdf"
    joints["ur5"]["minimum_time"] = "see the ur5 section"
    x0, target, guess = rest_to_rest(robots["panda"], *starts["panda"])
    print("Panda: minimum_time from a double-integrator guess ...", flush=True)
    joints["panda"]["minimum_time"] = timed_runs(
        lambda **kw: minimum_time(robots["panda"], x0, target, guess, **kw),
        PANDA_TIMEOUT,
        repeat=False,
    )
    states = np.array([joints[k]["states"] for k in joints], dtype=float)
    per_rhs = np.array([joints[k]["cpu_us_per_rhs"] for k in joints])
    exponent = float(np.polyfit(np.log(states), np.log(per_rhs), 1)[0])
    compiled = np.array([joints[k]["median_cpu_s"] for k in joints])
    compiled_exponent = float(np.polyfit(np.log(states), np.log(compiled), 1)[0])

    print("scaling with switches ...", flush=True)
    robot, ex = robots["double_pendulum"], thesis.example("5.4a-1-urdf")
    switches = []
    for k in range(1, 9):
        schedule = Schedule(ex.guess.initial, staggered(2, k, ex.guess.final_time), 0.46)
        cost = rhs_cost(robot, schedule, ex.x0)
        cost["switches_per_control"] = k
        cost["arcs"] = 2 * k + 1
        cost["minimum_time"] = timed_runs(
            lambda schedule=schedule, **kw: minimum_time(robot, ex.x0, ex.target, schedule, **kw),
            15.0,
        )
        switches.append(cost)
    arcs = np.array([s["arcs"] for s in switches], dtype=float)
    cpu = np.array([s["median_cpu_s"] for s in switches])
    slope, intercept = np.polyfit(arcs, cpu, 1)
    fitted = slope * arcs + intercept
    r2 = 1.0 - float(np.sum((cpu - fitted) ** 2) / np.sum((cpu - cpu.mean()) ** 2))
    return {
        "joints": joints,
        "per_rhs_cost_exponent_in_states": exponent,
        "compiled_simulate_exponent_in_states": compiled_exponent,
        "switches": switches,
        "simulate_cpu_fit_vs_arcs": {
            "seconds_per_arc": float(slope),
            "intercept_s": float(intercept),
            "r2": r2,
        },
    }


# -- report -----------------------------------------------------------------
def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:.1f}" if seconds < 10 else f"{seconds:.1f} s"


def table(rows: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| example | lagbang t_f [s] | certified | lagbang median wall [ms] | CasADi t_f [s] "
        "| IPOPT status | CasADi median wall [ms] | ratio (wall) | paired ratio | best ratio "
        "| t_f <= CasADi |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lag, direct = r["lagbang"], r["casadi"]
        casadi_part = (
            f"{direct['final_time']:.6f} | {direct['status']} | {_ms(direct['median_wall_s'])} "
            f"(cpu {_ms(direct['median_cpu_s'])})"
        )
        if "skipped" in lag:
            skipped = f"| {r['key']} | skipped ({lag['skipped']}) | | | {casadi_part}"
            lines.append(skipped + " | | | | |")
            continue
        compared = "yes" if r["lagbang_tf_not_larger"] else "no"
        if not direct["success"]:
            compared = "n/a (IPOPT failed)"
        lines.append(
            f"| {r['key']} | {lag['final_time']:.6f} | {'yes' if lag['certified'] else 'no'} "
            f"| {_ms(lag['median_wall_s'])} (cpu {_ms(lag['median_cpu_s'])}, {lag['runs']} runs) "
            f"| {casadi_part} "
            f"| {r['ratio_casadi_over_lagbang']:.2f} "
            f"| {r['paired_ratio_casadi_over_lagbang']:.2f} "
            f"| {r['best_ratio_casadi_over_lagbang']:.2f} "
            f"| {compared} |"
        )
    return lines


def targets(results: dict[str, Any]) -> dict[str, Any]:
    rows = results["thesis_from_guess"]
    timed = [r for r in rows if "median_wall_s" in r["lagbang"]]
    ur5 = [m[label] for m in results["ur5"] for label in ("from_guess", "from_no_guess")]
    return {
        "all_certified": all(r["lagbang"].get("certified", False) for r in rows),
        "rows_timed": len(timed),
        "rows_under_0.1_s_wall": sum(r["lagbang"]["median_wall_s"] < TARGET_MEDIAN for r in timed),
        "rows_under_0.1_s_cpu": sum(r["lagbang"]["median_cpu_s"] < TARGET_MEDIAN for r in timed),
        "rows_10x_faster_wall": sum(
            r["ratio_casadi_over_lagbang"] >= TARGET_SPEEDUP for r in timed
        ),
        "rows_10x_faster_paired": sum(
            r["paired_ratio_casadi_over_lagbang"] >= TARGET_SPEEDUP for r in timed
        ),
        "rows_10x_faster_best": sum(
            r["best_ratio_casadi_over_lagbang"] >= TARGET_SPEEDUP for r in timed
        ),
        "rows_10x_faster_cpu": sum(
            r["casadi"]["median_cpu_s"] >= TARGET_SPEEDUP * r["lagbang"]["median_cpu_s"]
            for r in timed
        ),
        "rows_casadi_succeeded": sum(r["casadi"]["success"] for r in rows),
        "rows_tf_not_larger_where_ipopt_succeeded": sum(
            r["lagbang_tf_not_larger"] for r in timed if r["casadi"]["success"]
        ),
        "rows": len(rows),
        "ur5_certified": any(run.get("certified") for run in ur5),
        "ur5_certified_under_1_s": any(
            run.get("certified") and run["median_wall_s"] < TARGET_UR5 for run in ur5
        ),
    }


def main() -> dict[str, Any]:
    start = time.perf_counter()
    with_guess, without_guess = thesis_rows()
    ur5 = ur5_section()
    results: dict[str, Any] = {
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "casadi": importlib.metadata.version("casadi"),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "settings": {
            "repeats": REPEATS,
            "max_repeats": MAX_REPEATS,
            "row_budget_s": ROW_BUDGET,
            "timeout_s": TIMEOUT,
            "intervals": INTERVALS,
            "tf_slack_s": TF_SLACK,
        },
        "thesis_from_guess": with_guess,
        "thesis_from_no_guess": without_guess,
        "ur5": ur5,
        "scaling": scaling_section(),
    }
    results["targets"] = targets(results)
    results["total_wall_s"] = time.perf_counter() - start
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print_report(results)
    print(f"results written to {RESULTS}")
    return results


def print_report(results: dict[str, Any]) -> None:
    print("\n### From the thesis's guess (runs in parentheses)\n")
    print("\n".join(table(results["thesis_from_guess"])))
    print(
        "\nratio: of the medians; paired: median of IPOPT solve / lagbang's next run; "
        "best: fastest solve / fastest run (timeit's best of N)"
    )
    print("\n### From no guess (CasADi: straight-line states, zero controls)\n")
    print("\n".join(table(results["thesis_from_no_guess"])))
    print("\n### UR5 rest-to-rest, gravity\n")
    for motion in results["ur5"]:
        for label in ("from_guess", "from_no_guess"):
            run = motion[label]
            where = f"{motion['motion']}, {label.replace('_', ' ')}"
            if "skipped" in run:
                last = run["progress"][-1] if run.get("progress") else "no round finished"
                print(f"- {where}: skipped ({run['skipped']}; last: {last})")
            else:
                print(
                    f"- {where}: {run['status']}, t_f = {run['final_time']:.6f} s, "
                    f"wall {run['median_wall_s']:.2f} s, {run['structure']}: {run['message']}"
                )
        budget = motion["where_the_time_goes"]
        parts = ", ".join(
            f"{kind.replace('_', ' ')}: {count} in {seconds:.2f} s"
            for kind, (count, seconds) in budget["calls"].items()
        )
        print(f"  (one run from no guess, {budget['wall_s']:.2f} s: {parts})")
        for flag in budget["singular_at_old_threshold_1e-3"]:
            print(f"  at singular_tol 1e-3: {flag}")
    scaling = results["scaling"]
    print("\n### Scaling\n")
    print(
        "| robot | states | simulate, compiled [ms] | simulate, Python RHS [ms] | ratio "
        "| Python RHS calls | us/rhs | us dyn+jac | us J@Phi |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, s in scaling["joints"].items():
        print(
            f"| {name} | {s['states']} | {_ms(s['median_wall_s'])} "
            f"| {_ms(s['python_median_wall_s'])} | {s['python_over_compiled_cpu']:.1f} "
            f"| {s['rhs_calls']} | {s['cpu_us_per_rhs']:.1f} "
            f"| {s['cpu_us_dynamics_and_jacobian']:.1f} | {s['cpu_us_variational_matmul']:.2f} |"
        )
    print(
        f"\nPython right-hand side cost ~ n^{scaling['per_rhs_cost_exponent_in_states']:.2f}; "
        f"compiled simulate ~ n^{scaling['compiled_simulate_exponent_in_states']:.2f}\n"
    )
    print("| switches/control | arcs | simulate [ms] | minimum_time [ms] | result |")
    print("|---|---|---|---|---|")
    for s in scaling["switches"]:
        mt = s["minimum_time"]
        outcome = mt.get("skipped") or f"{mt['status']}, t_f = {mt['final_time']:.6f}"
        mt_time = _ms(mt["median_wall_s"]) if "median_wall_s" in mt else "-"
        print(
            f"| {s['switches_per_control']} | {s['arcs']} | {_ms(s['median_wall_s'])} "
            f"| {mt_time} | {outcome} |"
        )
    fit = scaling["simulate_cpu_fit_vs_arcs"]
    print(
        f"\nsimulate ~ {1e3 * fit['intercept_s']:.1f} ms + {1e3 * fit['seconds_per_arc']:.2f} "
        f"ms/arc (R^2 = {fit['r2']:.3f})"
    )
    print(f"\ntargets: {json.dumps(results['targets'])}")
    print(f"total wall time {results['total_wall_s']:.0f} s")


if __name__ == "__main__":
    main()
