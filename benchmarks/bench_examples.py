"""Time every thesis example from the thesis's guess with both methods.

Target (a figure, not a test): the default method converges from the thesis's
guess in under 50 ms (median) on a 2-core machine. The thesis's own method is
timed too, as the ratio to beat. Results go to ``benchmarks/results/examples.json``.

Run from the repository root::

    python benchmarks/bench_examples.py [--repeat 7] [KEY ...]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path
from typing import Any

from lagbang import solve_switching_times, thesis

RESULTS = Path(__file__).parent / "results" / "examples.json"


def timed(example: thesis.ThesisExample, method: str, repeat: int) -> dict[str, Any]:
    """Median wall and CPU time of ``repeat`` solves of ``example`` with ``method``."""
    system = example.system()
    walls, cpus = [], []
    result = None
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        result = solve_switching_times(
            system, example.x0, example.target, example.guess, method=method, maxiter=200
        )
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    assert result is not None
    return {
        "method": method,
        "success": result.success,
        "status": result.status,
        "iterations": result.iterations,
        "simulations": result.simulations,
        "median_wall_s": statistics.median(walls),
        "median_cpu_s": statistics.median(cpus),
        "runs": repeat,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("keys", nargs="*", help="example keys (default: all)")
    parser.add_argument("--repeat", type=int, default=7, help="runs of the default method")
    parser.add_argument("--seed-repeat", type=int, default=1, help="runs of the thesis method")
    args = parser.parse_args()
    rows = []
    for example in thesis.EXAMPLES + thesis.URDF_EXAMPLES:
        if args.keys and example.key not in args.keys:
            continue
        default = timed(example, "gauss-newton", args.repeat)
        seed = timed(example, example.method, args.seed_repeat)
        rows.append(
            {
                "example": example.key,
                "default": default,
                "thesis_method": seed,
                "thesis_iterations": example.thesis_iterations,
                "speedup": seed["median_wall_s"] / default["median_wall_s"],
            }
        )
        print(
            f"| {example.key} | {default['iterations']} | {default['median_wall_s'] * 1e3:.1f} "
            f"| {'yes' if default['median_wall_s'] < 0.05 else 'no'} | {seed['iterations']} "
            f"| {seed['median_wall_s'] * 1e3:.0f} | {rows[-1]['speedup']:.0f}x |",
            flush=True,
        )
    RESULTS.parent.mkdir(exist_ok=True)
    payload = {
        "machine": platform.platform(),
        "processor": platform.processor(),
        "target_default_median_s": 0.05,
        "rows": rows,
    }
    tmp = RESULTS.with_suffix(".tmp")
    tmp.write_text(json.dumps(payload, indent=2))
    tmp.replace(RESULTS)


if __name__ == "__main__":
    print(
        "| ex. | default it. | default median [ms] | < 50 ms | thesis-method it. "
        "| thesis-method [ms] | speed-up |"
    )
    print("|---|---|---|---|---|---|---|")
    main()
