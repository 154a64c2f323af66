"""The global benchmark's summary (issue 19) in ``docs/search-effort.md``, from its JSON.

``python benchmarks/bench_global.py --report`` rewrites the block of :data:`DOC`
between :data:`BEGIN` and :data:`END`, and the README's shorter one, from
``results/global.json``, so both quote exactly the run they name
(``tests/test_global_benchmark.py`` checks that they do).
Needs only the standard library.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "global.json"
DOC = HERE.parent / "docs" / "search-effort.md"
BEGIN, END = "<!-- global-summary -->", "<!-- /global-summary -->"
#: The README's shorter quote: the per-robot figures the issue's targets name.
README = HERE.parent / "README.md"
README_BEGIN, README_END = "<!-- global-readme -->", "<!-- /global-readme -->"


def _miss(name: str, miss: dict[str, Any]) -> str:
    gap = miss["gap"]
    if gap is None:
        return f"{name} #{miss['motion']} ({miss['plan_status']}, no certified reference)"
    runs = [k for k in miss["reference_from"] if not k.startswith("transcription")]
    starts = len(miss["reference_from"]) - len(runs)
    found = ", ".join(runs + ([f"{starts} of the transcription's starts"] if starts else []))
    return f"{name} #{miss['motion']} ({miss['plan_status']}, {gap:+.2e}, by {found})"


def uncertified_below(name: str, row: dict[str, Any]) -> str | None:
    """The fastest schedule of ``row`` (one motion) that reaches the goal without a
    certificate (status ``not_certified``: the default plan, the thorough plan or a
    refined transcription) faster than the certified reference, described; None if
    there is none or no reference. Such a schedule bounds the optimum from above: it
    lies below the reference, likely on a singular arc."""
    reference = row["reference"]
    if reference is None:
        return None
    runs = [
        (row[run]["final_time"], run)
        for run in ("plan", "thorough")
        if row[run]["solver_status"] == "not_certified"
    ]
    runs += [
        (solve["refined"]["final_time"], f"transcription {solve['start']} refined")
        for solve in row["transcription"]
        if solve["refined"]["status"] == "not_certified"
    ]
    below = [(t, run) for t, run in runs if t < reference * (1 - 1e-6)]
    if not below:
        return None
    final_time, run = min(below)
    gap = final_time / reference - 1
    return f"{name} #{row['index']} ({run}, t_f {final_time:.6g} s, {gap:+.2e})"


def summary_block(results: dict[str, Any]) -> str:
    """The Markdown that :data:`DOC` quotes between :data:`BEGIN` and :data:`END`, from
    ``results`` (the JSON's contents)."""
    partial = " **Partial run: not every motion.**" if results["partial"] else ""
    lines = [
        BEGIN,
        f"Commit {results['commit']}, {results['wall_s'] / 60:.0f} min, seed "
        f"{results['settings']['seed']}, 1-minute load {results['load_average_start']:.1f} "
        f"at the start (2 cores).{partial}",
        "",
        "| robot | joints | motions | within 1e-6 of the reference | certified | median wall "
        "[s] | reference found by plan / thorough / transcription | IPOPT solves succeeded "
        "| refined and certified |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    misses, below, singular, faster = [], [], [], []
    for name, entry in results["robots"].items():
        s = entry["summary"]
        lines.append(
            f"| {name} | {entry['joints']} | {s['motions']} | {s['within_share']:.0%} | "
            f"{s['certified_share']:.0%} | {s['median_wall_s']:.3g} | "
            f"{' / '.join(str(k) for k in s['reference_found_by'].values())} | "
            f"{s['ipopt_succeeded']}/{s['ipopt_solves']} | {s['refined_certified']} |"
        )
        misses += [_miss(name, m) for m in s["misses"]]
        below += [f"{name} #{i}" for i in s["ipopt_below_reference"]]
        faster += [
            text
            for i, row in enumerate(entry["motions"])
            if (text := uncertified_below(name, {**row, "index": i})) is not None
        ]
        uncertified = s["motions"] - round(s["certified_share"] * s["motions"])
        if uncertified:
            singular.append(f"{name} {s['uncertified_naming_a_singular_arc']} of {uncertified}")
    lines += [
        "",
        "Default plans not within 1e-6 of the reference (solver status, relative gap "
        f"t_f / reference - 1, runs that found the reference): "
        f"{'; '.join(misses) if misses else 'none'}.",
        "",
        "Uncertified default plans whose message says that no bang-bang schedule certifies "
        "the optimum (a switching function near zero over a stretch, a likely singular "
        "arc, or rounds that chatter; `singular_arc_named` in the JSON): "
        f"{'; '.join(singular) if singular else 'none uncertified'}.",
        "",
        "A successful IPOPT solve more than 0.1 % faster than the reference (a faster "
        "basin nothing certified), or any where nothing was certified: "
        f"{', '.join(below) if below else 'none'}.",
        "",
        "A schedule that reaches the goal faster than the certified reference without a "
        "certificate (so the optimum is below the reference, likely on a singular arc; the "
        "fastest such run, t_f and its gap to the reference): "
        f"{'; '.join(faster) if faster else 'none'}.",
    ]
    return "\n".join([*lines, END])


def readme_block(results: dict[str, Any]) -> str:
    """The Markdown that :data:`README` quotes between :data:`README_BEGIN` and
    :data:`README_END`: per robot, the default plan's share within 1e-6 of the
    reference, its share certified and its median wall time."""
    total = sum(e["summary"]["motions"] for e in results["robots"].values())
    within = sum(
        round(e["summary"]["within_share"] * e["summary"]["motions"])
        for e in results["robots"].values()
    )
    nothing = sum(e["summary"]["no_reference"] for e in results["robots"].values())
    lines = [
        README_BEGIN,
        f"`benchmarks/results/global.json` (commit {results['commit']}): the default `plan` "
        f"is within 1e-6 of the fastest certified plan known on {within} of {total} "
        f"seeded motions; no run certified any plan of {nothing} of them (targets: 95 %, "
        "under 1 s median for 2-3 joints, 5 s for 6-7).",
        "",
        "| robot | motions | within 1e-6 of the reference | certified | median wall [s] |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, entry in results["robots"].items():
        s = entry["summary"]
        lines.append(
            f"| {name} | {s['motions']} | {s['within_share']:.0%} | "
            f"{s['certified_share']:.0%} | {s['median_wall_s']:.3g} |"
        )
    return "\n".join([*lines, README_END])


def _replace(path: Path, begin: str, end: str, block: str) -> None:
    text = path.read_text()
    head, rest = text.split(begin, 1)
    tail = rest.split(end, 1)[1] if end in rest else rest
    path.write_text(head + block + tail)


def write_doc(results: dict[str, Any]) -> None:
    """Replace the blocks of :data:`DOC` and :data:`README` by :func:`summary_block` and
    :func:`readme_block`."""
    _replace(DOC, BEGIN, END, summary_block(results))
    _replace(README, README_BEGIN, README_END, readme_block(results))
