"""The README's velocity-limit tables, generated from ``results/velocity_limits.json``.

``python benchmarks/velocity_report.py`` rewrites the blocks of ``benchmarks/README.md``
and ``docs/velocity-limits.md`` between :data:`BEGIN` and :data:`END` from the committed
JSON, so both quote exactly the run they name (``tests/test_velocity_peers.py`` checks
that they do).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from _quotes import fmt, listing, markers, met, write_block

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "velocity_limits.json"
README = HERE / "README.md"
DOC = HERE.parent / "docs" / "velocity-limits.md"
BEGIN, END = markers("velocity_limits.json", "python benchmarks/velocity_report.py")


def _lagbang(lag: dict[str, Any], key: str, spec: str) -> str:
    if not lag["available"]:
        return "n/a"
    return fmt(lag.get(key), spec)


def _times(method: dict[str, Any], spec: str) -> str:
    """``median wall (median CPU)`` [s]."""
    if "median_wall_s" not in method:
        return "n/a" if method.get("available") is False else "–"
    return f"{fmt(method['median_wall_s'], spec)} ({fmt(method['median_cpu_s'], spec)})"


def _status(lag: dict[str, Any]) -> str:
    """lagbang's verdict: its plan's status, or why it has none."""
    if not lag["available"]:
        return "n/a"
    return str(lag.get("status") or lag.get("skipped") or lag.get("error") or "–")


def markdown_table(results: dict[str, Any]) -> str:
    """t_f [s] and median wall (CPU) time [s] of each method, and the t_f ratios, per motion."""
    lines = [
        "| motion | TOPP-RA t_f | wall (CPU) | direct t_f | wall (CPU) | IPOPT | lagbang t_f "
        "| wall (CPU) | lagbang status | lagbang/TOPP-RA | lagbang/direct | direct/TOPP-RA |",
        "|---|---:|---:|---:|---:|---|---:|---:|---|---:|---:|---:|",
    ]
    for row in results["motions"]:
        t, d, lag, r = row["toppra"], row["direct_transcription"], row["lagbang"], row["ratios"]
        ipopt = f"{d['status']}, {d['iterations']} it" if "status" in d else d.get("skipped")
        lines.append(
            f"| {row['motion']} | {fmt(t.get('final_time'), '.4f')} | {_times(t, '.3f')} "
            f"| {fmt(d.get('final_time'), '.4f')} | {_times(d, '.1f')} "
            f"| {ipopt} | {_lagbang(lag, 'final_time', '.4f')} | {_times(lag, '.3f')} "
            f"| {_status(lag)} | {fmt(r['tf_lagbang_over_toppra'], '.3f')} "
            f"| {fmt(r['tf_lagbang_over_direct'], '.3f')} "
            f"| {fmt(r['tf_direct_over_toppra'], '.3f')} |"
        )
    return "\n".join(lines)


def checks_table(results: dict[str, Any]) -> str:
    """The independent checks: largest velocity and torque ratios and the goal error."""
    lines = [
        "| motion | TOPP-RA max v/vmax | max τ/τmax | direct max v/vmax | max τ/τmax "
        "| goal error | lagbang max v/vmax | max τ/τmax |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in results["motions"]:
        t = row["toppra"].get("check") or {}
        d = row["direct_transcription"].get("check") or {}
        lag = row["lagbang"]
        lines.append(
            f"| {row['motion']} | {fmt(t.get('max_velocity_ratio'), '.6f')} "
            f"| {fmt(t.get('max_torque_ratio'), '.6f')} "
            f"| {fmt(d.get('max_velocity_ratio'), '.6f')} "
            f"| {fmt(d.get('max_torque_ratio'), '.6f')} | {fmt(d.get('goal_error'), '.1e')} "
            f"| {_lagbang(lag, 'max_velocity_ratio', '.6f')} "
            f"| {_lagbang(lag, 'max_torque_ratio', '.6f')} |"
        )
    return "\n".join(lines)


def _run(run: dict[str, Any]) -> str:
    """One invocation: commit, duration, IPOPT's time limit and the motions it ran."""
    cap = run["settings"].get("ipopt_max_wall_time_s")
    names = [m if isinstance(m, str) else m["motion"] for m in run["motions"]]
    return (
        f"commit `{run['commit']}`, {run['total_wall_s'] / 60:.0f} min, IPOPT "
        f"{f'stopped after {cap:g} s' if cap else 'without a time limit'}: {', '.join(names)}"
    )


def readme_block(results: dict[str, Any]) -> str:
    """The text between :data:`BEGIN` and :data:`END`."""
    runs = "; ".join(_run(run) for run in results.get("invocations", [results]))
    return "\n\n".join(
        [
            f"Runs: {runs}. t_f in [s]; wall (CPU) = median wall and CPU time [s] (IPOPT: "
            "of its solves, one on the arms).",
            markdown_table(results),
            "Independent checks (ratio 1 is on the limit; the transcription's goal error "
            "[rad, rad/s] is of the replay):",
            checks_table(results),
        ]
    )


#: The issue's target [s]: UR5 and Panda velocity-limited plans certified within this.
ARM_TARGET_S = 1.0


def summary(results: dict[str, Any]) -> str:
    """The figures ``docs/benchmarks.md`` quotes: the peers' settings and lagbang's verdicts."""
    settings, motions = results["settings"], results["motions"]
    by_status: dict[str, list[str]] = {}
    for row in motions:
        by_status.setdefault(_status(row["lagbang"]), []).append(row["motion"])
    arms = [row["lagbang"] for row in motions if row["motion"].startswith(("UR5", "Panda"))]
    ok = all(
        lag.get("status") == "certified" and lag["median_wall_s"] < ARM_TARGET_S for lag in arms
    )
    below = [
        row["motion"]
        for row in motions
        if row["lagbang"].get("status") == "certified"
        and row["ratios"]["tf_lagbang_over_direct"] is not None
        and row["ratios"]["tf_lagbang_over_direct"] <= 1.0
    ]
    return (
        f"TOPP-RA on the straight joint-space path ({settings['toppra_gridpoints']} grid "
        f"points) and a CasADi + IPOPT transcription (N = {settings['intervals']}, RK4, started "
        f"from TOPP-RA) beside lagbang, on the {len(motions)} motions of "
        "`benchmarks/velocity_motions.py`. The issue's target, UR5/Panda velocity-limited "
        f"plans certified in under {ARM_TARGET_S:g} s, is **{met(ok)}**. lagbang's plans: "
        + "; ".join(f"`{status}` on {listing(names)}" for status, names in by_status.items())
        + f" (certified at most at the transcription's t_f: {listing(below)})."
    )


def _ratio(row: dict[str, Any], peer: str) -> float | None:
    """lagbang's t_f over ``peer``'s, certified or not (None when either has none)."""
    mine, theirs = row["lagbang"].get("final_time"), row[peer].get("final_time")
    if mine is None or theirs is None or not row[peer].get("success", False):
        return None
    return float(mine) / float(theirs)


def _row_commit(results: dict[str, Any], row: dict[str, Any]) -> str:
    """The commit of ``row``'s lagbang run: its own, else that of the last invocation that
    ran its motion (``--append`` keeps the others' rows), else the file's."""
    ran = [i["commit"] for i in results.get("invocations", []) if row["motion"] in i["motions"]]
    return str(row["lagbang"].get("commit", ran[-1] if ran else results["commit"]))


def arms_block(results: dict[str, Any]) -> str:
    """What ``docs/velocity-limits.md`` quotes: lagbang's verdict on each arm motion, its
    t_f against both peers' (certified or not) and the largest speed and torque ratios."""
    rows = [row for row in results["motions"] if row["motion"].startswith(("UR5", "Panda"))]
    certified = sum(row["lagbang"].get("status") == "certified" for row in rows)
    commits = listing(sorted({_row_commit(results, row) for row in rows}))
    lines = [
        f"Committed run (lagbang's rows at commit {commits}): **{certified} of {len(rows)} "
        "arm motions certified**. The ratios compare t_f whatever the status; speeds and "
        "torques are lagbang's trajectory sampled against the limits.",
        "",
        "| motion | lagbang | t_f [s] | / TOPP-RA | / transcription | max speed / limit "
        "| max torque / limit |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        lag = row["lagbang"]
        lines.append(
            f"| {row['motion']} | {_status(lag)} | {_lagbang(lag, 'final_time', '.5f')} "
            f"| {fmt(_ratio(row, 'toppra'), '.4f')} "
            f"| {fmt(_ratio(row, 'direct_transcription'), '.4f')} "
            f"| {_lagbang(lag, 'max_velocity_ratio', '.4g')} "
            f"| {_lagbang(lag, 'max_torque_ratio', '.3g')} |"
        )
    return "\n".join(lines)


def update_docs(results_path: Path = RESULTS) -> list[Path]:
    """Rewrite the README's and the doc's blocks from ``results_path``; the files changed."""
    results = json.loads(results_path.read_text())
    changed = write_block(README, BEGIN, END, readme_block(results))
    return [README] * changed + [DOC] * write_block(DOC, BEGIN, END, arms_block(results))


if __name__ == "__main__":
    changed = update_docs()
    print(f"updated {[str(path) for path in changed]}" if changed else "already current")
