"""The global benchmark's summary (issue 19) in ``docs/search-effort.md``, from its JSON.

``python benchmarks/bench_global.py --report`` rewrites the block of :data:`DOC`
between :data:`BEGIN` and :data:`END` from ``results/global.json``, so the doc quotes
exactly the run it names (``tests/test_global_benchmark.py`` checks that it does).
Needs only the standard library.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "global.json"
DOC = HERE.parent / "docs" / "search-effort.md"
BEGIN, END = "<!-- global-summary -->", "<!-- /global-summary -->"


def _miss(name: str, miss: dict[str, Any]) -> str:
    gap = miss["gap"]
    if gap is None:
        return f"{name} #{miss['motion']} ({miss['plan_status']}, no certified reference)"
    runs = [k for k in miss["reference_from"] if not k.startswith("transcription")]
    starts = len(miss["reference_from"]) - len(runs)
    found = ", ".join(runs + ([f"{starts} of the transcription's starts"] if starts else []))
    return f"{name} #{miss['motion']} ({miss['plan_status']}, {gap:+.2e}, by {found})"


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
    misses, below, singular = [], [], []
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
        uncertified = s["motions"] - round(s["certified_share"] * s["motions"])
        if uncertified:
            singular.append(f"{name} {s['uncertified_naming_a_singular_arc']} of {uncertified}")
    lines += [
        "",
        "Default plans not within 1e-6 of the reference (solver status, relative gap "
        f"t_f / reference - 1, runs that found the reference): "
        f"{'; '.join(misses) if misses else 'none'}.",
        "",
        "Uncertified default plans whose message names a likely singular arc (a switching "
        "function near zero over a stretch, which no bang-bang schedule certifies): "
        f"{'; '.join(singular) if singular else 'none uncertified'}.",
        "",
        "A successful IPOPT solve more than 0.1 % faster than the reference (a faster "
        "basin nothing certified), or any where nothing was certified: "
        f"{', '.join(below) if below else 'none'}.",
    ]
    return "\n".join([*lines, END])


def write_doc(results: dict[str, Any]) -> None:
    """Replace the block of :data:`DOC` by :func:`summary_block`."""
    text = DOC.read_text()
    head, rest = text.split(BEGIN, 1)
    tail = rest.split(END, 1)[1] if END in rest else rest
    DOC.write_text(head + summary_block(results) + tail)
