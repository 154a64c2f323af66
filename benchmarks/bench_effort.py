"""Quick against thorough search effort on seeded random motions (issue 19).

For each of :data:`MOTIONS` seeded random rest-to-rest motions of the double
pendulum (``robots/double_pendulum.urdf``, gravity on, joint angles uniform in
[-2, 2] rad), :func:`lagbang.plan` with ``effort="quick"`` (the default) and
``effort="thorough"``, each within :data:`BUDGET` seconds: status, t_f, wall
time (:func:`time.perf_counter`), starts taken and every certified extremal
listed. The summary counts the motions with several certified extremals and
those where the quick default returns a slower one than the thorough search.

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
        for effort in ("quick", "thorough"):
            row[effort] = run(robot, start, goal, effort)
        quick = row["quick"]
        print(
            f"{np.round(start, 3)} -> {np.round(goal, 3)}: quick {quick['final_time']:.6g} s"
            f" ({quick['status']}, {quick['wall_s']:.2f} s), thorough "
            f"{row['thorough']['final_time']:.6g} s ({len(row['thorough']['extremals'])} "
            "extremals)",
            flush=True,
        )
        rows.append(row)
    both = [r for r in rows if r["quick"]["status"] == r["thorough"]["status"] == "certified"]
    slower = [
        r for r in both if r["quick"]["final_time"] > r["thorough"]["final_time"] * (1 + 1e-6)
    ]
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=HERE, capture_output=True, text=True
    ).stdout.strip()
    results = {
        "commit": commit,
        "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "settings": {"seed": SEED, "motions": MOTIONS, "budget_s": BUDGET},
        "summary": {
            "certified_both": len(both),
            "several_extremals": sum(len(r["thorough"]["extremals"]) > 1 for r in rows),
            "quick_slower_than_thorough": len(slower),
            "worst_quick_over_thorough": max(
                (r["quick"]["final_time"] / r["thorough"]["final_time"] for r in both),
                default=None,
            ),
            "median_wall_quick_s": statistics.median(r["quick"]["wall_s"] for r in rows),
            "median_wall_thorough_s": statistics.median(r["thorough"]["wall_s"] for r in rows),
        },
        "motions": rows,
    }
    RESULTS.write_text(json.dumps(results, indent=1) + "\n")
    print(json.dumps(results["summary"], indent=1))
    return results


DOC = HERE.parent / "docs" / "search-effort.md"
BEGIN, END = "<!-- effort-summary -->", "<!-- /effort-summary -->"


def summary_block(results: dict[str, Any]) -> str:
    """The Markdown that ``docs/search-effort.md`` quotes between :data:`BEGIN` and
    :data:`END`, from ``results`` (the JSON's contents), without the markers."""
    s, settings = results["summary"], results["settings"]
    worst = s["worst_quick_over_thorough"]
    return (
        f"{settings['motions']} motions (seed {settings['seed']}, budget "
        f"{settings['budget_s']:g} s each, commit {results['commit']}): both levels certified "
        f"{s['certified_both']}; several certified extremals on {s['several_extremals']}; "
        f"the quick default returned a slower extremal than the thorough search on "
        f"{s['quick_slower_than_thorough']} (worst by a factor {worst:.4g}). Median wall "
        f"time: quick {s['median_wall_quick_s']:.3g} s, thorough "
        f"{s['median_wall_thorough_s']:.3g} s (it takes its starts until the budget)."
    )


def write_doc(results: dict[str, Any]) -> None:
    """Replace the block of :data:`DOC` by :func:`summary_block`."""
    write_block(DOC, BEGIN, END, summary_block(results))


if __name__ == "__main__":
    write_doc(main())
