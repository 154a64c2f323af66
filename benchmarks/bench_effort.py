"""The search effort levels against each other on seeded random motions (issue 19).

For each of :data:`MOTIONS` seeded random rest-to-rest motions of the double
pendulum (``robots/double_pendulum.urdf``, gravity on, joint angles uniform in
[-2, 2] rad), :func:`lagbang.plan` at each of :data:`LEVELS` (``"global"`` is
``plan``'s default), each within :data:`BUDGET` seconds: status, t_f, wall
time (:func:`time.perf_counter`), starts taken and every certified extremal
listed. The summary counts the motions with several certified extremals and,
per level, those where it returns a slower one than the thorough search.

Run ``python benchmarks/bench_effort.py``; results go to
``benchmarks/results/effort.json``.
"""

from __future__ import annotations

import json
import platform
import statistics
import subprocess
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from _quotes import write_block

import lagbang

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "effort.json"
URDF = HERE.parent / "robots" / "double_pendulum.urdf"
#: Seed and number of the random motions.
SEED, MOTIONS = 1, 12
#: Wall-time budget [s] of each plan.
BUDGET = 10.0
#: The effort levels run on every motion.
LEVELS = ["quick", "global", "thorough"]


def motions() -> list[tuple[list[float], list[float]]]:
    """The seeded start and goal joint angles [rad]."""
    rng = np.random.default_rng(SEED)
    return [
        (rng.uniform(-2.0, 2.0, 2).tolist(), rng.uniform(-2.0, 2.0, 2).tolist())
        for _ in range(MOTIONS)
    ]


def run(
    robot: lagbang.Robot, start: list[float], goal: list[float], effort: str
) -> dict[str, Any]:
    began = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        made = lagbang.plan(robot, start, goal, effort=effort, max_time=BUDGET)
    return {
        "status": made.status,
        "final_time": made.final_time,
        "wall_s": time.perf_counter() - began,
        "starts": made.starts,
        "extremals": [
            {"final_time": e.final_time, "structure": e.structure} for e in made.extremals
        ],
    }


def main() -> dict[str, Any]:
    robot = lagbang.Robot.from_urdf(URDF)
    rows = []
    for start, goal in motions():
        row: dict[str, Any] = {"start": start, "goal": goal}
        for effort in LEVELS:
            row[effort] = run(robot, start, goal, effort)
        print(
            f"{np.round(start, 3)} -> {np.round(goal, 3)}: "
            + ", ".join(
                f"{e} {row[e]['final_time']:.6g} s ({row[e]['status']}, {row[e]['wall_s']:.2f} s)"
                for e in LEVELS
            ),
            flush=True,
        )
        rows.append(row)
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True
    ).stdout.strip()
    results = {
        "commit": commit,
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "settings": {"seed": SEED, "motions": MOTIONS, "budget_s": BUDGET, "levels": LEVELS},
        "summary": {
            "several_extremals": sum(len(r["thorough"]["extremals"]) > 1 for r in rows),
            **{effort: level_summary(rows, effort) for effort in LEVELS},
        },
        "motions": rows,
    }
    RESULTS.write_text(json.dumps(results, indent=1) + "\n")
    print(json.dumps(results["summary"], indent=1))
    return results


def level_summary(rows: list[dict[str, Any]], effort: str) -> dict[str, Any]:
    """Certified motions, median wall time and, on the motions both certify, how often
    and by how much ``effort`` returned a slower extremal than the thorough search."""
    both = [r for r in rows if r[effort]["status"] == r["thorough"]["status"] == "certified"]
    ratios = [r[effort]["final_time"] / r["thorough"]["final_time"] for r in both]
    return {
        "certified": sum(r[effort]["status"] == "certified" for r in rows),
        "median_wall_s": statistics.median(r[effort]["wall_s"] for r in rows),
        "certified_with_thorough": len(both),
        "slower_than_thorough": sum(q > 1 + 1e-6 for q in ratios),
        "worst_over_thorough": max(ratios, default=None),
    }


DOC = HERE.parent / "docs" / "search-effort.md"
BEGIN, END = "<!-- effort-summary -->", "<!-- /effort-summary -->"


def summary_block(results: dict[str, Any]) -> str:
    """The Markdown that ``docs/search-effort.md`` quotes between :data:`BEGIN` and
    :data:`END`, from ``results`` (the JSON's contents), without the markers."""
    s, settings = results["summary"], results["settings"]
    rows = [
        f"{settings['motions']} motions (seed {settings['seed']}, budget "
        f"{settings['budget_s']:g} s each, commit {results['commit']}); several certified "
        f"extremals on {s['several_extremals']}.",
        "",
        "| effort | certified | slower than thorough (of both certified) | worst t_f / "
        "thorough's | median wall [s] |",
        "|---|---:|---:|---:|---:|",
    ]
    for effort in settings["levels"]:
        level = s[effort]
        worst = level["worst_over_thorough"]
        rows.append(
            f"| {effort} | {level['certified']} | {level['slower_than_thorough']} of "
            f"{level['certified_with_thorough']} | "
            f"{'-' if worst is None else f'{worst:.4g}'} | {level['median_wall_s']:.3g} |"
        )
    return "\n".join(rows)


def write_doc(results: dict[str, Any]) -> None:
    """Replace the block of :data:`DOC` by :func:`summary_block`."""
    write_block(DOC, BEGIN, END, summary_block(results))


if __name__ == "__main__":
    write_doc(main())
