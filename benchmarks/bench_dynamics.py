"""Throughput of :meth:`lagbang.Robot.dynamics_and_jacobian` and where propagation spends time.

Measures, in one run:

1. dynamics-plus-Jacobian evaluations per second for the thesis double
   pendulum (2 joints), UR5 (6) and Panda (7, fingers locked);
2. the cost of one UR5 ``Robot.dynamics_and_jacobian`` relative to one bare
   ``pinocchio.computeABADerivatives`` call on the same states (target <= 3x);
3. a UR5 ``propagate(..., transition=True)`` over 0.5 s (target >= 50 % of
   its time in compiled code): ``Robot.propagate`` runs the whole arc in
   ``lagbang._flow`` (its compiled share under cProfile is reported), and,
   for comparison, the same arc on SciPy's DOP853 with the Python right-hand
   side (``ControlAffineSystem.propagate``) under cProfile: the share inside
   Pinocchio, numpy and other compiled code versus Python-level code.
   cProfile inflates the cost of Python calls, so an unprofiled estimate is
   reported too: (rhs calls x bare Pinocchio time + rhs calls x the 12x12
   variational product) / unprofiled time.

Times are process CPU times (:func:`time.process_time`), best of several runs,
so that other work on a shared machine does not inflate them.

Run ``python benchmarks/bench_dynamics.py``; results go to
``benchmarks/results/dynamics.json``.
"""

from __future__ import annotations

import cProfile
import json
import platform
import pstats
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from lagbang import ControlAffineSystem, Robot

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "dynamics.json"
ROBOTS_DIR = HERE.parent / "robots"

#: Calls per timing sample and number of samples (the best sample is kept).
CALLS, REPEATS = 2000, 10
#: Duration [s] of the profiled UR5 propagation.
PROPAGATE_DURATION = 0.5


def best_times_per_call(*funcs: Callable[[int], object], calls: int = CALLS) -> list[float]:
    """Best-of-``REPEATS`` mean time [s] of ``func(i)`` over ``calls`` calls, for each func.

    The functions are timed in alternation, in process CPU time
    (:func:`time.process_time`) so that other load on the machine does not count.
    """
    best = [np.inf] * len(funcs)
    for _ in range(REPEATS):
        for k, func in enumerate(funcs):
            start = time.process_time()
            for i in range(calls):
                func(i)
            best[k] = min(best[k], (time.process_time() - start) / calls)
    return best


def sample_states(robot: Robot, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Random states ``(count, 2 nv)`` within limits and controls ``(count, m)`` within bounds."""
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.position_lower, -np.pi)
    hi = np.minimum(robot.position_upper, np.pi)
    q = rng.uniform(lo, hi, (count, robot.n_joints))
    v = rng.uniform(-1.0, 1.0, (count, robot.n_joints))
    u = rng.uniform(robot.lower, robot.upper, (count, robot.n_controls))
    return np.hstack([q, v]), u


def throughput(robot: Robot) -> dict[str, float]:
    """Evaluations per second of ``dynamics_and_jacobian`` and of bare ABA derivatives."""
    states, controls = sample_states(robot, CALLS)
    n = robot.n_joints
    model = robot.model
    data = model.createData()
    q_pin = np.array([robot.configuration(x[:n]) for x in states])
    v = np.ascontiguousarray(states[:, n:])
    tau = np.zeros((CALLS, n))
    tau[:, [robot.joint_names.index(j) for j in robot.actuated_joint_names]] = controls

    lagbang_time, bare_time = best_times_per_call(
        lambda i: robot.dynamics_and_jacobian(states[i], controls[i]),
        lambda i: pin.computeABADerivatives(model, data, q_pin[i], v[i], tau[i]),
    )
    return {
        "joints": n,
        "evaluations_per_second": 1.0 / lagbang_time,
        "microseconds_per_evaluation": 1e6 * lagbang_time,
        "bare_computeABADerivatives_microseconds": 1e6 * bare_time,
        "ratio_to_bare_computeABADerivatives": lagbang_time / bare_time,
    }


def classify(key: tuple[str, int, str]) -> str:
    """Bucket of a cProfile function key: numpy, other_compiled or python."""
    filename, _, name = key
    if filename != "~":
        return "python"
    if "numpy" in name or "ndarray" in name:
        return "numpy"
    return "other_compiled"


def profile_propagate(robot: Robot, bare_pinocchio_time: float) -> dict[str, object]:
    """Where a UR5 ``propagate(transition=True)`` spends its time.

    cProfile cannot see Boost.Python functions (Pinocchio) nor operator slots
    (``@``, slicing), so their time lands in the calling Python function's self
    time. The Pinocchio part is put back in its own bucket as ``calls x
    bare_pinocchio_time`` (the bare ``computeABADerivatives`` time [s] measured
    in this run; its cost does not depend on the state). Operators stay in the
    ``python`` bucket, so the compiled share is a lower bound.
    """
    x0 = np.concatenate([np.array([0.0, -1.2, 1.0, -0.5, 0.8, 0.3]), np.zeros(6)])
    u = 0.3 * robot.upper
    n = robot.n_states
    python_path = types.MethodType(ControlAffineSystem.propagate, robot)

    def best_cpu(propagate: Callable[..., object]) -> float:
        cpu = np.inf
        for _ in range(3):
            start = time.process_time()
            propagate(x0, u, PROPAGATE_DURATION, transition=True)
            cpu = min(cpu, time.process_time() - start)
        return float(cpu)

    compiled_cpu, cpu = best_cpu(robot.propagate), best_cpu(python_path)
    profiler = cProfile.Profile(time.process_time)
    profiler.enable()
    robot.propagate(x0, u, PROPAGATE_DURATION, transition=True)
    profiler.disable()
    compiled_stats = pstats.Stats(profiler).stats  # type: ignore[attr-defined]
    in_flow = sum(v[2] for k, v in compiled_stats.items() if "lagbang._flow" in k[2])
    compiled_share = in_flow / sum(v[2] for v in compiled_stats.values())

    profiler = cProfile.Profile(time.process_time)
    profiler.enable()
    python_path(x0, u, PROPAGATE_DURATION, transition=True)
    profiler.disable()
    stats = pstats.Stats(profiler).stats  # type: ignore[attr-defined]
    buckets = dict.fromkeys(("pinocchio", "numpy", "other_compiled", "python"), 0.0)
    calls = 0
    for key, (_, ncalls, tottime, _, _) in stats.items():
        buckets[classify(key)] += tottime
        if key[2] == "dynamics_and_jacobian":
            calls = ncalls
    buckets["pinocchio"] = calls * bare_pinocchio_time
    buckets["python"] -= buckets["pinocchio"]
    total = sum(buckets.values())
    share = {name: value / total for name, value in buckets.items()}

    jac, phi = np.ones((n, n)), np.ones((n, n))
    (matmul_time,) = best_times_per_call(lambda i: jac @ phi)
    top = sorted(stats.items(), key=lambda item: -item[1][2])[:8]
    return {
        "duration_s": PROPAGATE_DURATION,
        "compiled_cpu_time_s": compiled_cpu,
        "compiled_profiled_share_in_flow": compiled_share,
        "python_over_compiled": cpu / compiled_cpu,
        "dynamics_and_jacobian_calls": calls,
        "cpu_time_unprofiled_s": cpu,
        "cpu_microseconds_per_rhs_unprofiled": 1e6 * cpu / max(calls, 1),
        "unprofiled_share_pinocchio": calls * bare_pinocchio_time / cpu,
        "unprofiled_share_variational_matmul": calls * matmul_time / cpu,
        "unprofiled_share_compiled_estimate": calls * (bare_pinocchio_time + matmul_time) / cpu,
        "cpu_time_profiled_s": total,
        "profiled_share": share,
        "profiled_share_compiled": 1.0 - share["python"],
        "top_functions_by_self_time": [
            {"function": f"{k[0]}:{k[2]}", "self_time_s": v[2], "calls": v[1]} for k, v in top
        ],
    }


def main() -> dict[str, object]:
    robots = {
        "double_pendulum": Robot.from_urdf(ROBOTS_DIR / "double_pendulum.urdf"),
        "ur5": Robot.from_example_robot_data("ur5"),
        "panda": Robot.from_example_robot_data("panda"),
    }
    rates = {name: throughput(robot) for name, robot in robots.items()}
    bare = 1e-6 * rates["ur5"]["bare_computeABADerivatives_microseconds"]
    results: dict[str, Any] = {
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "machine": platform.machine(),
        "throughput": rates,
        "propagate_ur5": profile_propagate(robots["ur5"], bare),
    }
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")

    print(f"{'robot':<16}{'joints':>7}{'evals/s':>12}{'us/eval':>10}{'bare us':>10}{'ratio':>8}")
    for name, row in results["throughput"].items():
        print(
            f"{name:<16}{row['joints']:>7}{row['evaluations_per_second']:>12.0f}"
            f"{row['microseconds_per_evaluation']:>10.2f}"
            f"{row['bare_computeABADerivatives_microseconds']:>10.2f}"
            f"{row['ratio_to_bare_computeABADerivatives']:>8.2f}"
        )
    prof = results["propagate_ur5"]
    print(
        f"\nUR5 Robot.propagate(transition=True) over {PROPAGATE_DURATION} s, compiled: "
        f"{prof['compiled_cpu_time_s'] * 1e3:.2f} ms, "
        f"{100 * prof['compiled_profiled_share_in_flow']:.1f} % inside lagbang._flow; "
        f"the Python right-hand side is {prof['python_over_compiled']:.1f}x slower:"
    )
    print(
        f"UR5 DOP853 + Python right-hand side over {PROPAGATE_DURATION} s: "
        f"{prof['cpu_time_unprofiled_s'] * 1e3:.1f} ms, "
        f"{prof['dynamics_and_jacobian_calls']} rhs calls, "
        f"{prof['cpu_microseconds_per_rhs_unprofiled']:.1f} us per rhs"
    )
    print(
        "  unprofiled: Pinocchio "
        f"{100 * prof['unprofiled_share_pinocchio']:.1f} %, "
        f"variational matmul {100 * prof['unprofiled_share_variational_matmul']:.1f} %, "
        f"together {100 * prof['unprofiled_share_compiled_estimate']:.1f} %"
    )
    print("  under cProfile (operators counted as Python, so compiled is a lower bound):")
    for bucket, value in prof["profiled_share"].items():
        print(f"    {bucket:<15}{100 * value:6.1f} %")
    print(f"    compiled total {100 * prof['profiled_share_compiled']:6.1f} %")
    print(f"results written to {RESULTS}")
    return results


if __name__ == "__main__":
    main()
