"""The structure search from no guess on robot motions: horizons from the robot's time scale
against the absolute ones.

``minimum_time`` with no guess sweeps generated horizons. A :class:`lagbang.Robot` scales
them by its ``time_scale`` (a per-joint double-integrator estimate); a system without one
uses the absolute :data:`lagbang.search.starts.HORIZONS` (0.25-32 s). Each motion of
:data:`MOTIONS` runs both ways (the absolute one by a ``time_scale`` that returns None),
rest to rest, with a :data:`BUDGET` second budget: status, t_f and wall time.
Results go to ``benchmarks/results/structure_search.json``.

Run from the repository root::

    python benchmarks/bench_structure_search.py
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from lagbang import Robot, minimum_time

RESULTS = Path(__file__).parent / "results" / "structure_search.json"
ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
#: Wall-time budget of one minimum_time call [s].
BUDGET = 30.0
#: (robot, start q [rad or m], move dq) per motion.
MOTIONS: list[tuple[str, list[float], list[float]]] = [
    ("double_pendulum", [0.0, 0.0], [-1.0, 2.0]),
    ("double_pendulum", [0.3, -0.2], [0.5, 0.5]),
    ("double_pendulum", [0.0, 0.0], [0.2, -0.1]),
    ("r_theta", [0.0, 1.0], [1.0, 0.5]),
    ("r_theta", [0.3, 0.8], [-0.6, 0.3]),
    ("ur5", [0.0] * 6, [0.2, 0.2, -0.2, 0.0, 0.0, 0.0]),
    ("ur5", [0.0, -1.2, 1.0, -0.5, 0.8, 0.3], [0.8, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ("ur5", [0.0, -1.2, 1.0, -0.5, 0.8, 0.3], [0.0, 0.0, 0.0, 0.5, 0.5, 0.5]),
    ("double_pendulum_continuous (5 N m)", [0.0, 0.0], [0.5, -0.5]),
    ("double_pendulum_continuous (5 N m)", [0.0, 0.0], [2.0, 0.0]),
    ("panda", [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8], [0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
]


def robots() -> dict[str, Robot]:
    return {
        "double_pendulum": Robot.from_urdf(ROBOTS_DIR / "double_pendulum.urdf"),
        "r_theta": Robot.from_urdf(ROBOTS_DIR / "r_theta.urdf"),
        "ur5": Robot.from_example_robot_data("ur5"),
        "double_pendulum_continuous (5 N m)": Robot.from_example_robot_data(
            "double_pendulum_continuous", torque_limits=5.0
        ),
        "panda": Robot.from_example_robot_data("panda"),
    }


def search(robot: Robot, x0: np.ndarray, target: np.ndarray) -> dict[str, Any]:
    start = time.perf_counter()
    result = minimum_time(robot, x0, target, max_time=BUDGET)
    return {
        "status": result.status,
        "final_time": float(result.final_time),
        "wall_s": time.perf_counter() - start,
        "structure": result.structure,
    }


def main() -> dict[str, Any]:
    models = robots()
    rows: list[dict[str, Any]] = []
    for name, q0, dq in MOTIONS:
        robot = models[name]
        n = robot.n_joints
        x0 = np.concatenate([q0, np.zeros(n)])
        target = np.concatenate([np.add(q0, dq), np.zeros(n)])
        scale = robot.time_scale(x0, target)
        scaled = search(robot, x0, target)
        robot.time_scale = lambda x0, target: None  # type: ignore[method-assign]
        absolute = search(robot, x0, target)
        del robot.time_scale
        rows.append(
            {
                "robot": name,
                "q0": q0,
                "dq": dq,
                "time_scale_s": scale,
                "scaled": scaled,
                "absolute": absolute,
            }
        )
        print(
            f"| {name} | {dq} | {scale:.4f} | {scaled['status']} {scaled['final_time']:.6f} "
            f"({scaled['wall_s']:.2f} s) | {absolute['status']} {absolute['final_time']:.6f} "
            f"({absolute['wall_s']:.2f} s) |",
            flush=True,
        )
    results = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "budget_s": BUDGET,
        "motions": rows,
        "certified": {
            way: sum(row[way]["status"] == "certified" for row in rows)
            for way in ("scaled", "absolute")
        },
    }
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(f"certified: {results['certified']} of {len(rows)}; written to {RESULTS}")
    return results


if __name__ == "__main__":
    main()
