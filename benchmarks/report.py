"""The figures of ``docs/benchmarks.md``, generated from the committed JSON of each benchmark.

``python benchmarks/report.py`` rewrites every block of :data:`BLOCKS` (between the
markers of :func:`_quotes.markers`) from ``benchmarks/results/*.json``, so each table
and each figure quoted in the docs is the run the JSON holds;
``tests/test_benchmark_report.py`` checks that the committed docs are current.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from _quotes import fmt, listing, markers, met, span, write_block
from minimum_time_report import minimum_time
from velocity_report import summary as velocity_limits

HERE = Path(__file__).resolve().parent
DOC = HERE.parent / "docs" / "benchmarks.md"
COMMAND = "python benchmarks/report.py"
#: The issue's targets for ``bench_dynamics.py``: UR5's cost relative to a bare
#: ``computeABADerivatives``, and the share of a propagation spent in compiled code.
DYNAMICS_TARGET_RATIO = 3.0
PROPAGATE_TARGET_SHARE = 0.5


def _examples_group(key: str) -> str:
    """The kind of system of thesis row ``key``."""
    if key.endswith("-urdf"):
        return "the URDF rows"
    if key.startswith(("2.", "3.", "5.1")):
        return "linear examples (Ex. 2.1, 3.1, 5.1)"
    return "the thesis's equations (Ex. 5.2-5.4, the generated C++ of `src/thesis/`)"


def examples(results: dict[str, Any]) -> str:
    """``results/examples.json``: default method against the thesis's, per row."""
    rows, target = results["rows"], results["target_default_median_s"]
    runs = listing(sorted({str(row["default"]["runs"]) for row in rows}))
    under = sum(row["default"]["median_wall_s"] < target for row in rows)
    odd = [row for row in rows if row["default"]["status"] != "converged"]
    groups: dict[str, list[float]] = {}
    for row in rows:
        groups.setdefault(_examples_group(row["example"]), []).append(
            row["default"]["median_wall_s"] * 1e3
        )
    failed = [row for row in rows if not row["thesis_method"]["success"]]
    method = rows[0]["thesis_method"]["method"]
    lines = [
        f"Target: the default method converges from the thesis's guess in under "
        f"{target * 1e3:g} ms (median of {runs} runs). **Under {target * 1e3:g} ms on {under} "
        f"of {len(rows)} rows, converged on {len(rows) - len(odd)} of {len(rows)}**"
        + (
            "; "
            + listing(f"{row['example']} ends `{row['default']['status']}`" for row in odd)
            + "."
            if odd
            else "."
        )
        + " Median wall time: "
        + listing(f"{name} {span(ms, '.1f')} ms" for name, ms in groups.items())
        + ".",
        "",
        f"The thesis's method (`{method}`) does not converge on "
        + listing(
            f"{row['example']} (`{row['thesis_method']['status']}` after "
            f"{row['thesis_method']['iterations']} iterations)"
            for row in failed
        )
        + ": those rows' speed-ups compare with a failure.",
        "",
        f"| ex. | default status | it. | median [ms] | < {target * 1e3:g} ms | thesis-method "
        "status | it. | [ms] | speed-up |",
        "|---|---|---:|---:|---|---|---:|---:|---:|",
    ]
    for row in rows:
        d, t = row["default"], row["thesis_method"]
        lines.append(
            f"| {row['example']} | {d['status']} | {d['iterations']} "
            f"| {d['median_wall_s'] * 1e3:.1f} | {'yes' if d['median_wall_s'] < target else 'no'} "
            f"| {t['status']} | {t['iterations']} | {t['median_wall_s'] * 1e3:.0f} "
            f"| {row['speedup']:.0f}x |"
        )
    return "\n".join(lines)


def symbolic(results: dict[str, Any]) -> str:
    """``results/symbolic.json``: hand-written, committed and run-time builds of Ex. 5.2-5.4."""
    solves, target = results["solves"], results["target_ratio"]
    same = all(
        row["same_schedule_1e-8"] and len(set(row["iterations"].values())) == 1 for row in solves
    )
    lines = [
        "| ex. | status | it. | hand-written [ms] | committed [ms] | run-time [ms] "
        "| committed paired | run-time paired |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for row in solves:
        lines.append(
            f"| {row['example']} | {row['status']} | {row['iterations']['committed']} "
            f"| {row['hand_written_median_s'] * 1e3:.2f} | {row['committed_median_s'] * 1e3:.2f} "
            f"| {row['runtime_median_s'] * 1e3:.2f} | {row['committed_paired_ratio']:.2f}x "
            f"| {row['runtime_paired_ratio']:.2f}x |"
        )

    def ratios(key: str) -> str:
        return span((row[key] for row in solves), ".2f") + "x"

    arcs = results["arcs"]
    plain = [row for row in results["python_paths"] if "plain_python_median_s" in row]
    budget = results["budget"]
    lines += [
        "",
        f"- **Target (<= {target:g}x on every row): {met(results['within_target'])}**: the "
        f"committed C++ is paired {ratios('committed_paired_ratio')} of the hand-written "
        f"closed forms (best runs {ratios('committed_ratio_of_best')}), the run-time C paired "
        f"{ratios('runtime_paired_ratio')} (best runs {ratios('runtime_ratio_of_best')}); "
        + (
            "the same status, iteration count and schedule (to 1e-8) on each."
            if same
            else "**the builds disagree on a status, iteration count or schedule**."
        ),
        "- One arc (hand-written / committed / run-time, best rounds): "
        + ", ".join(
            f"{a['system']} {a['hand_written_arc_us']:.1f} / {a['committed_arc_us']:.1f} / "
            f"{a['runtime_arc_us']:.1f} us"
            for a in arcs
        )
        + " (paired: committed "
        + ", ".join(f"{a['committed_paired_ratio']:.2f}x" for a in arcs)
        + "; run-time "
        + ", ".join(f"{a['runtime_paired_ratio']:.2f}x" for a in arcs)
        + ").",
        "- **Building** a system: the committed ones "
        + span((b["committed_s"] * 1e6 for b in results["builds"]), ".0f")
        + " us; through `lagbang.symbolic` (empty cache / library cached) "
        + ", ".join(
            f"{b['system']} {b['cold_cache_s']:.2f} / {b['cached_library_s']:.2f} s"
            for b in results["builds"]
        )
        + ".",
        "- **NumPy backend** (exact symbolic Jacobians, SciPy's integrator): "
        + ", ".join(
            f"{row['example']} {row['numpy_backend_s']:.2f} s ({row['numpy_backend_status']})"
            for row in results["python_paths"]
        )
        + ".",
        "- **Plain callables without Jacobians** (median of "
        + listing(sorted({str(row["plain_python_runs"]) for row in plain}))
        + "): "
        + ", ".join(
            f"{row['example']} {row['plain_python_median_s']:.2f} s ({row['plain_python_status']})"
            for row in plain
        )
        + ".",
        f"- **`max_time={budget['max_time_s']:g}`** on plain-callable Ex. {budget['example']}: "
        f"status {listing(f'`{s}`' for s in budget['statuses'])} in all "
        f"{len(budget['wall_s'])} runs, {span(budget['wall_s'], '.3f')} s wall, worst overrun "
        f"{budget['worst_overrun_percent']:.2f} %.",
    ]
    return "\n".join(lines)


def dynamics(results: dict[str, Any]) -> str:
    """``results/dynamics.json``: dynamics throughput and a UR5 propagation's compiled share."""
    lines = [
        "| robot | joints | evaluations/s | µs/eval | bare Pinocchio µs | ratio |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, row in results["throughput"].items():
        lines.append(
            f"| {name} | {row['joints']} | {row['evaluations_per_second']:,.0f} "
            f"| {row['microseconds_per_evaluation']:.1f} "
            f"| {row['bare_computeABADerivatives_microseconds']:.1f} "
            f"| {row['ratio_to_bare_computeABADerivatives']:.2f} |"
        )
    ur5 = results["throughput"]["ur5"]["ratio_to_bare_computeABADerivatives"]
    p = results["propagate_ur5"]
    share = p["compiled_profiled_share_in_flow"]
    lines += [
        "",
        f"Target <= {DYNAMICS_TARGET_RATIO:g}x for UR5: "
        f"**{met(ur5 <= DYNAMICS_TARGET_RATIO)} ({ur5:.2f}x)**.",
        "",
        f"Share of a UR5 `propagate(..., transition=True)` ({p['duration_s']:g} s) spent in "
        f"compiled code. Target >= {PROPAGATE_TARGET_SHARE:.0%}: "
        f"**{met(share >= PROPAGATE_TARGET_SHARE)}, {share:.1%}**: `Robot.propagate` is one "
        f"call into `lagbang._flow`, {p['compiled_cpu_time_s'] * 1e3:.1f} ms. The same arc on "
        f"SciPy's DOP853 with the Python right-hand side ({p['dynamics_and_jacobian_calls']} "
        f"calls, {p['cpu_microseconds_per_rhs_unprofiled']:.1f} µs each) takes "
        f"{p['cpu_time_unprofiled_s'] * 1e3:.1f} ms ({p['python_over_compiled']:.1f}x), "
        f"{p['unprofiled_share_compiled_estimate']:.0%} of it in compiled code (Pinocchio "
        f"{p['unprofiled_share_pinocchio']:.0%}, the variational matrix product "
        f"{p['unprofiled_share_variational_matmul']:.0%}).",
    ]
    return "\n".join(lines)


def _motion(row: dict[str, Any]) -> str:
    """A rest-to-rest motion: start and displacement [rad]."""
    q0 = ", ".join(f"{q:g}" for q in row["q0"])
    dq = ", ".join(f"{q:g}" for q in row["dq"])
    return f"{row['robot']} | [{q0}] | [{dq}]"


def structure_search(results: dict[str, Any]) -> str:
    """``results/structure_search.json``: horizons from the time scale against absolute ones."""
    rows, certified = results["motions"], results["certified"]
    n = len(rows)
    lines = [
        f"`minimum_time` from no guess, {results['budget_s']:g} s budget, on {n} rest-to-rest "
        f"motions of {len({row['robot'] for row in rows})} robots, with the generated horizons "
        "from the robot's time scale (the default) and from the absolute sweep: "
        f"**{certified['scaled']} of {n} certified against {certified['absolute']} of {n}**.",
        "",
        "| # | robot | start [rad] | displacement [rad] | time scale [s] | time-scale status "
        "| t_f [s] | wall [s] | absolute status | t_f [s] | wall [s] |",
        "|---:|---|---|---|---:|---|---:|---:|---|---:|---:|",
    ]
    for i, row in enumerate(rows, 1):
        s, a = row["scaled"], row["absolute"]
        lines.append(
            f"| {i} | {_motion(row)} | {row['time_scale_s']:.3f} | {s['status']} "
            f"| {fmt(s['final_time'], '.6f')} | {s['wall_s']:.2f} | {a['status']} "
            f"| {fmt(a['final_time'], '.6f')} | {a['wall_s']:.2f} |"
        )

    def certified_by(row: dict[str, Any], key: str) -> bool:
        return bool(row[key]["status"] == "certified")

    def numbers(keep: Callable[[dict[str, Any]], bool]) -> str:
        return listing(str(i) for i, row in enumerate(rows, 1) if keep(row))

    both = [row for row in rows if certified_by(row, "scaled") and certified_by(row, "absolute")]
    slowest = max(range(n), key=lambda i: rows[i]["scaled"]["wall_s"])
    lines += [
        "",
        "Not certified from absolute horizons: motions "
        + numbers(lambda row: not certified_by(row, "absolute"))
        + "; not certified from the time scale: "
        + numbers(lambda row: not certified_by(row, "scaled"))
        + ". Both certified, the absolute sweep at a slower extremal (t_f larger by more than "
        "1e-6 relative): "
        + numbers(
            lambda row: (
                row in both
                and row["absolute"]["final_time"] > row["scaled"]["final_time"] * (1 + 1e-6)
            )
        )
        + "; the time scale at a slower one: "
        + numbers(
            lambda row: (
                row in both
                and row["scaled"]["final_time"] > row["absolute"]["final_time"] * (1 + 1e-6)
            )
        )
        + f". The slowest with the time scale is motion {slowest + 1} "
        f"({rows[slowest]['scaled']['wall_s']:.1f} s).",
    ]
    return "\n".join(lines)


def singular_probe(results: dict[str, Any]) -> str:
    """``results/singular_probe.json``: bang-singular extremals where none bang-bang certifies."""
    lines = [
        f"Commit `{results['commit']}`, {results['wall_s']:.0f} s, 1-minute load "
        f"{results['load_average_start']:.1f} at the start; CasADi {results['casadi']}, "
        f"{results['steps']} RK4 steps per arc in the solve, conditions sampled on a DOP853 "
        "re-integration (1e-12).",
        "",
        "| motion | plan | plan t_f [s] (switches) | probe t_f [s] | extremal "
        "| below plan [s] | IPOPT N=100 t_f [s] | residual | worst condition "
        "| max u_S / bound | max Kelley gain | aba replay error |",
        "|---|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for row in results["motions"]:
        switches = "+".join(str(n) for n in row["plan"]["switches"])
        if row["structure"] is None:
            lines.append(
                f"| {row['robot']} #{row['motion']} | {row['plan']['status']} "
                f"| {row['plan']['final_time']:.7f} ({switches}) | no chattering cluster "
                "| – | – | " + f"{row['ipopt_best']:.7f} |" + " – |" * 5
            )
            continue
        check = row["check"]
        worst = max(
            check[k] for k in ("wrong_sign", "sigma_on_singular", "hamiltonian", "terminal_error")
        )
        lines.append(
            f"| {row['robot']} #{row['motion']} | {row['plan']['status']} "
            f"| {row['plan']['final_time']:.7f} "
            f"({switches}) | {row['final_time']:.7f} | {'yes' if row['extremal'] else 'no'} "
            f"| {row['below_plan']:.2e} | {row['ipopt_best']:.7f} | {row['residual']:.1e} "
            f"| {worst:.1e} | {check['singular_control']:.3f} "
            f"| {check['kelley']:.3g} | {row['replay_terminal_error']:.1e} |"
        )
    nodes = ", ".join(f"{name} {count:,}" for name, count in results["arm_field_nodes"].items())
    lines += [
        "",
        "Not probed: the arms. One evaluation of the state-costate field on an arc where the "
        f"first joint is singular is {nodes} CasADi nodes, and the probe unrolls "
        f"{results['steps']} RK4 steps of it per arc into one expression.",
    ]
    return "\n".join(lines)


@dataclass(frozen=True)
class Block:
    """A block of :data:`DOC` and the function that renders it from its JSON."""

    results: str
    render: Callable[[dict[str, Any]], str]

    @property
    def markers(self) -> tuple[str, str]:
        """Its begin and end markers."""
        return markers(self.results, COMMAND)

    def expected(self) -> str:
        """The block rendered from the committed JSON."""
        return self.render(json.loads((HERE / "results" / self.results).read_text()))


BLOCKS = (
    Block("examples.json", examples),
    Block("symbolic.json", symbolic),
    Block("dynamics.json", dynamics),
    Block("minimum_time.json", minimum_time),
    Block("structure_search.json", structure_search),
    Block("velocity_limits.json", velocity_limits),
    Block("singular_probe.json", singular_probe),
)


def main() -> None:
    """Rewrite every block of :data:`DOC` from the committed JSON."""
    for block in BLOCKS:
        changed = write_block(DOC, *block.markers, block.expected())
        print(f"{block.results}: {'updated' if changed else 'already current'}")


if __name__ == "__main__":
    main()
