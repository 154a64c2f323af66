"""The figures of ``results/minimum_time.json`` for ``docs/benchmarks.md`` (``report.py``).

lagbang's ``minimum_time`` against CasADi + IPOPT on every thesis row, the targets,
the UR5 motions and how the cost grows, all rendered from the JSON.
"""

from __future__ import annotations

import math
import statistics
from operator import itemgetter
from typing import Any

from _quotes import fmt, listing, met, span

#: The issue's targets (``bench_minimum_time.py``'s ``TARGET_*``, which its JSON counts in
#: ``targets`` but does not hold): median wall time [s] of a thesis row, speed-up over
#: IPOPT, and the median wall time [s] of a certified UR5 motion.
ROW_TARGET_S = 0.1
SPEEDUP_TARGET = 10.0
UR5_TARGET_S = 1.0
#: IPOPT's return statuses, as the table names them.
IPOPT = {"Solve_Succeeded": "ok", "Infeasible_Problem_Detected": "infeasible"}
#: The three speed-up ratios of a row (IPOPT / lagbang), their names, and the JSON's count of
#: the rows where each reaches the target.
RATIOS = {
    "ratio_casadi_over_lagbang": ("ratio of medians", "rows_10x_faster_wall"),
    "paired_ratio_casadi_over_lagbang": ("paired ratio", "rows_10x_faster_paired"),
    "best_ratio_casadi_over_lagbang": ("best ratio", "rows_10x_faster_best"),
}


def _table(rows: list[dict[str, Any]]) -> list[str]:
    lines = [
        "| ex. | lagbang t_f [s] | certified | lagbang [ms] | CasADi t_f [s] | IPOPT "
        "| CasADi [ms] | " + " | ".join(name for name, _ in RATIOS.values()) + " |",
        "|---|---:|---|---:|---:|---|---:|---:|---:|---:|",
    ]
    for row in rows:
        lag, cas = row["lagbang"], row["casadi"]
        lines.append(
            f"| {row['key']} | {lag['final_time']:.6f} | {'yes' if lag['certified'] else 'no'} "
            f"| {lag['median_wall_s'] * 1e3:.1f} "
            f"| {fmt(cas['final_time'] if cas['success'] else None, '.6f')} "
            f"| {IPOPT.get(cas['status'], cas['status'])} | {cas['median_wall_s'] * 1e3:.3g} "
            + "".join(f"| {row[key]:.1f} " for key in RATIOS)
            + "|"
        )
    return lines


def _smallest_ratio(row: dict[str, Any]) -> float:
    return min(float(row[key]) for key in RATIOS)


def _speedup(results: dict[str, Any]) -> str:
    """The bullet on the speed-up over IPOPT, by each ratio, from a guess and from none."""
    guess, none = results["thesis_from_guess"], results["thesis_from_no_guess"]
    by = {name: results["targets"][count] for name, count in RATIOS.values()}
    smallest = [(min(guess, key=itemgetter(key)), key, name) for key, (name, _) in RATIOS.items()]
    geometric = [
        (math.exp(statistics.fmean(math.log(row[key]) for row in guess)), name)
        for key, (name, _) in RATIOS.items()
    ]
    failed = [row for row in guess if not row["casadi"]["success"]]
    slow_none = [row for row in none if _smallest_ratio(row) < SPEEDUP_TARGET]
    fast_none = [row for row in none if row not in slow_none]
    text = (
        f"* **{SPEEDUP_TARGET:g}x faster than the direct transcription: "
        f"{met(all(n == results['targets']['rows'] for n in by.values()))}**: of "
        f"{len(guess)} rows, "
        + ", ".join(f"{n} by the {name}" for name, n in by.items())
        + "; the smallest are "
        + listing(f"{row[key]:.1f}x ({row['key']}, {name})" for row, key, name in smallest)
        + "; the geometric means "
        + ", ".join(f"{g:.1f}x ({name})" for g, name in geometric)
        + ", the row median of the ratios of medians "
        f"{statistics.median(row['ratio_casadi_over_lagbang'] for row in guess):.1f}x"
    )
    if failed:
        text += (
            " (IPOPT fails on "
            + listing(f"{row['key']} (`{row['casadi']['status']}`)" for row in failed)
            + ": those ratios compare with a failure)"
        )
    text += (
        f". From no guess {len(fast_none)} of {len(none)} rows are {SPEEDUP_TARGET:g}x faster "
        "by every ratio"
    )
    if fast_none:
        text += f" (smallest ratio {span(map(_smallest_ratio, fast_none), '.3g')}x)"
    if slow_none:
        text += "; not " + listing(
            f"{row['key']} ({_smallest_ratio(row):.1f}x)" for row in slow_none
        )
    return text + ";"


def _targets(results: dict[str, Any]) -> list[str]:
    """The bullets on the issue's targets for the thesis rows (the JSON's ``targets``)."""
    guess, none, t = (
        results["thesis_from_guess"],
        results["thesis_from_no_guess"],
        results["targets"],
    )
    gaps = [
        row["casadi"]["final_time"] - row["lagbang"]["final_time"]
        for row in guess
        if row["casadi"]["success"]
    ]
    not_larger, ok = t["rows_tf_not_larger_where_ipopt_succeeded"], t["rows_casadi_succeeded"]
    fast = min(t["rows_under_0.1_s_wall"], t["rows_under_0.1_s_cpu"])
    certified = [sum(bool(row["lagbang"]["certified"]) for row in rows) for rows in (guess, none)]
    return [
        f"* **every thesis example certified: {met(t['all_certified'])}** ({certified[0]} of "
        f"{len(guess)} from the guess, {certified[1]} of {len(none)} from no guess);",
        f"* **t_f no larger than the direct transcription's: {met(not_larger == ok)}** on "
        f"{not_larger} of the {ok} rows where IPOPT succeeds (its grid costs it "
        f"{min(gaps):.0e} to {max(gaps):.0e} s);",
        f"* **under {ROW_TARGET_S:g} s median: {met(fast == t['rows'])} on {fast} of "
        f"{t['rows']} rows** "
        f"({span((row['lagbang']['median_wall_s'] * 1e3 for row in guess), '.1f')} ms wall, "
        f"{span((row['lagbang']['median_cpu_s'] * 1e3 for row in guess), '.1f')} ms CPU); "
        f"from no guess {span((r['lagbang']['median_wall_s'] * 1e3 for r in none), '.2g')} ms;",
        _speedup(results),
    ]


def _switches(structure: str) -> int:
    """Switches of a structure ``u1: -+ | u2: +-+`` (arcs minus one, per control)."""
    return sum(len(part.split(":", 1)[1].strip()) - 1 for part in structure.split("|"))


def _ur5_run(run: dict[str, Any]) -> str:
    return (
        f"{run['median_wall_s']:.2f} s median ({span(run['wall_s'], '.2f')} s, {run['runs']} runs)"
    )


def _ur5(motions: list[dict[str, Any]], targets: dict[str, Any]) -> list[str]:
    """The UR5 motions: the target (the benchmark's verdict), and each motion's results."""
    lines = [
        f"* **UR5 rest-to-rest certified in under {UR5_TARGET_S:g} s: "
        f"{met(targets['ur5_certified_under_1_s'])}** (by a certified run's median)."
    ]
    for m in motions:
        guess, none = m["from_guess"], m["from_no_guess"]
        verdict = listing(
            f"`{r['status']}` at t_f {r['final_time']:.6f} s"
            for r in {(r["status"], round(r["final_time"], 9)): r for r in (guess, none)}.values()
        )
        lines.append(
            f"  The motion '{m['motion']}' ({guess['structure'].count(':')} controls, "
            f"{_switches(guess['structure'])} switches from the guess) ends {verdict}: in "
            f"{_ur5_run(guess)} from a double-integrator guess and in {_ur5_run(none)} from "
            "no guess."
        )
    return lines


def _calls(run: dict[str, Any]) -> str:
    calls = run["calls"]
    return (
        f"{calls['simulations_with_sensitivities'][0]} simulations with sensitivities at the "
        f"search's tolerance ({calls['simulations_with_sensitivities'][1]:.2f} s), "
        f"{calls['simulations_state_only'][0]} state-only trial simulations "
        f"({calls['simulations_state_only'][1]:.2f} s) and {calls['certificates'][0]} "
        f"certificates ({calls['certificates'][1]:.2f} s)"
    )


def _scaling(results: dict[str, Any]) -> str:
    """How the cost grows: states, switches, where a UR5 run goes, the Panda motion."""
    scaling = results["scaling"]
    joints, switches = scaling["joints"], scaling["switches"]
    fit = scaling["simulate_cpu_fit_vs_arcs"]
    panda = joints["panda"]["minimum_time"]
    return (
        "How the cost grows. With the compiled arcs one simulation with sensitivities costs "
        + ", ".join(
            f"{row['median_wall_s'] * 1e3:.3g} ms ({name}, {row['states']} states)"
            for name, row in joints.items()
        )
        + " at the default tolerance: about n^"
        f"{scaling['compiled_simulate_exponent_in_states']:.1f} in the number of states n "
        "(the n x n transition matrix at every stage times the number of stages). The Python "
        f"right-hand side costs ~n^{scaling['per_rhs_cost_exponent_in_states']:.2f} per call "
        f"and is {span((r['python_over_compiled_cpu'] for r in joints.values()), '.1f')}x "
        "slower overall. With switches (double pendulum, "
        f"{span((r['arcs'] for r in switches), 'd')} arcs) a simulation costs "
        f"{span((r['median_wall_s'] * 1e3 for r in switches), '.2f')} ms (fitted "
        f"{fit['seconds_per_arc'] * 1e3:.3f} ms per arc on {fit['intercept_s'] * 1e3:.2f} ms, "
        f"R^2 {fit['r2']:.2f}); `minimum_time` with "
        f"{span((r['switches_per_control'] for r in switches), 'd')} switches per control "
        f"takes {span((r['minimum_time']['median_wall_s'] * 1e3 for r in switches), '.2g')} ms, "
        "ending "
        + listing(sorted({f"`{r['minimum_time']['status']}`" for r in switches}))
        + f" at t_f {span((r['minimum_time']['final_time'] for r in switches), '.6f')} s. "
        "Where a UR5 run goes (the benchmark's counted run from no guess): "
        + "; ".join(
            f"'{m['motion']}' ({m['where_the_time_goes']['wall_s']:.2f} s): "
            + _calls(m["where_the_time_goes"])
            for m in results["ur5"]
        )
        + f". The Panda motion of the scaling section ({joints['panda']['joints']} joints, "
        f"one run of {panda['first_run_wall_s']:.1f} s, {panda['rounds']} rounds) ends "
        f"`{panda['status']}` at t_f {panda['final_time']:.6f} s (the JSON's `message` says "
        "why)."
    )


def minimum_time(results: dict[str, Any]) -> str:
    """``results/minimum_time.json``: the block of ``docs/benchmarks.md``."""
    settings = results["settings"]
    return "\n".join(
        [
            f"The transcription has N = {settings['intervals']} intervals. Median wall time of "
            f"at least {settings['repeats']} timed runs each, and up to "
            f"{settings['max_repeats']} while a row's turns fit in "
            f"{settings['row_budget_s']:g} s (CPU time and every run are in the JSON).",
            "",
            "From the thesis's guess:",
            "",
            *_table(results["thesis_from_guess"]),
            "",
            "From no guess (each distinct problem once):",
            "",
            *_table(results["thesis_from_no_guess"]),
            "",
            "Against the targets:",
            "",
            *_targets(results),
            *_ur5(results["ur5"], results["targets"]),
            "",
            _scaling(results),
        ]
    )
