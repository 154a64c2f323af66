"""Ex. 5.2-5.4: the committed generated C++ against lagbang.symbolic at run time, same run.

Per thesis row, ``solve_switching_times`` from the thesis's guess on two builds of the
same equations, in alternating turns so a slow spell of a shared machine falls on
both: the committed generated C++ of ``lagbang.thesis`` (``src/thesis/``, printed by
``python -m lagbang.symbolic.generate``, compiled into the wheel) and
:mod:`lagbang.symbolic` generating and compiling C at run time
(``lagbang.symbolic.examples``; the double pendulum by ``LUsolve`` and
differentiation instead of eq. 4.12): medians, the paired ratio (median over turns of
run-time / committed; issue 20's target was <= 1.5x against the hand-written closed
forms, which this script raced until they were removed: the committed
``results/symbolic.json`` is that last run, columns ``hand_written``) and the ratio of
the fastest runs (each side's least disturbed one).
Then one arc with its transition matrix per system (the integrator's inner loop), the
time to build each symbolic system (SymPy algebra and C compilation, cold and cached
library), the same solves on plain NumPy callables without Jacobians
(``examples.plain_double_pendulum``, the Ex. 5.4 rows) and on the NumPy backend, and
``max_time=1`` on a long plain-Python solve (Ex. 5.4a-1): its status and overrun.
Results go to ``benchmarks/results/symbolic.json``.

Run from the repository root::

    python benchmarks/bench_symbolic.py [--turns 15]
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import statistics
import tempfile
import time
import timeit
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from lagbang import ControlAffineSystem, solve_switching_times, thesis
from lagbang._files import atomic_write
from lagbang.exceptions import PerformanceWarning
from lagbang.symbolic import examples

RESULTS = Path(__file__).parent / "results" / "symbolic.json"
ROWS = ["5.2", "5.3a", "5.3b", "5.4a-1", "5.4a-2", "5.4b"]
TARGET_RATIO = 1.5
#: Solves of each Ex. 5.4 row on plain callables (seconds each; the median is quoted).
PLAIN_RUNS = 3


def systems(key: str, backend: str) -> ControlAffineSystem:
    """The symbolic system of the thesis row ``key`` on ``backend``."""
    if key == "5.2":
        return examples.r_theta(backend=backend)  # type: ignore[arg-type]
    if key.startswith("5.3"):
        return examples.satellite(backend=backend)  # type: ignore[arg-type]
    gravity = 0.0 if key == "5.4b" else 9.81
    return examples.double_pendulum(gravity, backend=backend)  # type: ignore[arg-type]


def solve(system: ControlAffineSystem, example: thesis.ThesisExample, **options: Any) -> Any:
    return solve_switching_times(
        system, example.x0, example.target, example.guess, maxiter=200, **options
    )


def wall(call: Callable[[], Any]) -> tuple[float, Any]:
    """Seconds [s] of one call, and its value."""
    start = time.perf_counter()
    value = call()
    return time.perf_counter() - start, value


#: The versions of a thesis system raced, by their names in the JSON; the first is the
#: reference of the ratios.
VERSIONS = ("committed", "runtime")


def race(key: str, turns: int) -> dict[str, Any]:
    """Alternating timed solves of row ``key`` on each of :data:`VERSIONS`."""
    example = thesis.example(key)
    versions = dict(zip(VERSIONS, (example.system(), systems(key, "c"))))
    for system in versions.values():
        solve(system, example)  # warm caches
    times: dict[str, list[float]] = {name: [] for name in versions}
    results = {}
    for _ in range(turns):
        for name, system in versions.items():
            seconds, results[name] = wall(functools.partial(solve, system, example))
            times[name].append(seconds)
    reference = results[VERSIONS[0]]
    same = all(
        r.status == reference.status
        and np.allclose(r.schedule.to_vector(), reference.schedule.to_vector(), rtol=0, atol=1e-8)
        for r in results.values()
    )
    row: dict[str, Any] = {
        "example": key,
        "status": reference.status,
        "iterations": {name: r.iterations for name, r in results.items()},
        "same_schedule_1e-8": bool(same),
        "turns": turns,
    }
    for name in versions:
        row[f"{name}_median_s"] = statistics.median(times[name])
    for name in VERSIONS[1:]:
        paired = [g / c for g, c in zip(times[name], times[VERSIONS[0]])]
        row[f"{name}_paired_ratio"] = statistics.median(paired)
        row[f"{name}_ratio_of_best"] = min(times[name]) / min(times[VERSIONS[0]])
    return row


def arc(name: str, versions: dict[str, ControlAffineSystem]) -> dict[str, Any]:
    """One 0.3 s arc with its transition matrix on each version [us]: 15 alternating rounds
    of a timeit batch each; the best round of each and the paired ratios (median over
    rounds of run-time / committed, which a slow spell of the machine scales alike)."""
    reference = versions[VERSIONS[0]]
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.0, 1.0, reference.n_states)
    x[0] = abs(x[0]) + 0.5
    u = reference.upper.copy()
    timers = {
        label: timeit.Timer(functools.partial(system.propagate, x, u, 0.3, True))
        for label, system in versions.items()
    }
    count = timers[VERSIONS[0]].autorange()[0]
    rounds: dict[str, list[float]] = {label: [] for label in versions}
    for _ in range(15):
        for label, timer in timers.items():
            rounds[label].append(timer.timeit(count) / count * 1e6)
    row: dict[str, Any] = {"system": name}
    for label in versions:
        row[f"{label}_arc_us"] = min(rounds[label])
    for label in VERSIONS[1:]:
        paired = [g / c for g, c in zip(rounds[label], rounds[VERSIONS[0]])]
        row[f"{label}_paired_ratio"] = statistics.median(paired)
    return row


def builds() -> list[dict[str, Any]]:
    """Seconds [s] to build each symbolic system with an empty cache, then with it filled,
    and each committed system of ``lagbang.thesis`` (no SymPy, no compiler)."""
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        os.environ["LAGBANG_CACHE_DIR"] = cache
        for name, factory, committed in (
            ("r-theta (5.4)", examples.r_theta, thesis.r_theta),
            ("satellite (5.5)", examples.satellite, thesis.satellite),
            ("double pendulum (5.6)", examples.double_pendulum, thesis.double_pendulum),
        ):
            cold, _ = wall(factory)
            warm, _ = wall(factory)
            timer = timeit.Timer(committed)
            count = timer.autorange()[0]
            rows.append(
                {
                    "system": name,
                    "cold_cache_s": cold,
                    "cached_library_s": warm,
                    "committed_s": min(timer.repeat(5, count)) / count,
                }
            )
        del os.environ["LAGBANG_CACHE_DIR"]
    return rows


def python_paths() -> list[dict[str, Any]]:
    """One solve per row on the NumPy backend, and on plain callables (the 5.4 rows);
    the systems are built before the clock starts."""
    rows = []
    for key in ROWS:
        example = thesis.example(key)
        lambdified = systems(key, "numpy")
        seconds, result = wall(functools.partial(solve, lambdified, example))
        row: dict[str, Any] = {
            "example": key,
            "numpy_backend_s": seconds,
            "numpy_backend_status": result.status,
        }
        if key.startswith("5.4"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PerformanceWarning)
                plain = examples.plain_double_pendulum(0.0 if key == "5.4b" else 9.81)
            walls, cpus = [], []
            for _ in range(PLAIN_RUNS):
                cpu = time.process_time()
                seconds, result = wall(functools.partial(solve, plain, example))
                walls.append(seconds)
                cpus.append(time.process_time() - cpu)
            row |= {
                "plain_python_median_s": statistics.median(walls),
                "plain_python_median_cpu_s": statistics.median(cpus),
                "plain_python_runs": PLAIN_RUNS,
                "plain_python_status": result.status,
                "plain_python_iterations": result.iterations,
            }
        rows.append(row)
    return rows


def budget(repeat: int = 5) -> dict[str, Any]:
    """``max_time=1`` on Ex. 5.4a-1 as plain Python (about ten seconds unbounded)."""
    example = thesis.example("5.4a-1")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PerformanceWarning)
        plain = examples.plain_double_pendulum()
    runs = [wall(lambda: solve(plain, example, max_time=1.0)) for _ in range(repeat)]
    return {
        "example": "5.4a-1",
        "max_time_s": 1.0,
        "statuses": sorted({r.status for _, r in runs}),
        "wall_s": [seconds for seconds, _ in runs],
        "worst_overrun_percent": (max(seconds for seconds, _ in runs) - 1.0) * 100,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--turns", type=int, default=15, help="timed solves per system and row")
    args = parser.parse_args()
    print("| ex. | status | it. | committed [ms] | run-time [ms] | run-time paired |")
    print("|---|---|---|---|---|---|")
    races = []
    for key in ROWS:
        races.append(race(key, args.turns))
        r = races[-1]
        print(
            f"| {key} | {r['status']} | {r['iterations']['committed']} "
            f"| {r['committed_median_s'] * 1e3:.2f} | {r['runtime_median_s'] * 1e3:.2f} "
            f"| {r['runtime_paired_ratio']:.2f}x |",
            flush=True,
        )
    arcs = [
        arc(name, dict(zip(VERSIONS, (thesis.example(key).system(), runtime))))
        for name, key, runtime in (
            ("r-theta (5.4)", "5.2", examples.r_theta()),
            ("satellite (5.5)", "5.3a", examples.satellite()),
            ("double pendulum (5.6)", "5.4a-1", examples.double_pendulum()),
        )
    ]
    for a in arcs:
        print(
            f"arc {a['system']}: committed {a['committed_arc_us']:.1f} us, run-time "
            f"{a['runtime_arc_us']:.1f} us (paired {a['runtime_paired_ratio']:.2f}x)",
            flush=True,
        )
    build_rows = builds()
    for b in build_rows:
        print(
            f"build {b['system']}: {b['cold_cache_s']:.2f} s cold, "
            f"{b['cached_library_s']:.2f} s cached, committed {b['committed_s'] * 1e6:.1f} us",
            flush=True,
        )
    slow = python_paths()
    for s in slow:
        print(f"python {s}", flush=True)
    bounded = budget()
    print(f"max_time=1: {bounded}", flush=True)
    payload = {
        "machine": platform.platform(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
        "target_ratio": TARGET_RATIO,
        "within_target": all(
            min(r[f"{v}_paired_ratio"], r[f"{v}_ratio_of_best"]) <= TARGET_RATIO
            for r in races
            for v in VERSIONS[1:]
        ),
        "solves": races,
        "arcs": arcs,
        "builds": build_rows,
        "python_paths": slow,
        "budget": bounded,
    }
    RESULTS.parent.mkdir(exist_ok=True)
    with atomic_write(RESULTS) as stream:
        stream.write(json.dumps(payload, indent=2) + "\n")


if __name__ == "__main__":
    main()
