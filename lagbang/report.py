"""The thesis's examples table: thesis result next to ours, measured in one run."""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .optimize import SwitchingTimeResult, solve_switching_times
from .search import MinimumTimeResult, describe_structure, minimum_time
from .thesis import EXAMPLES, URDF_EXAMPLES, ThesisExample


@dataclass(frozen=True)
class ExampleRow:
    """One example solved from the thesis's guess with our default and the thesis's method."""

    example: ThesisExample
    default: SwitchingTimeResult
    seed: SwitchingTimeResult | None
    minimum: MinimumTimeResult
    wall_time: float

    def thesis_order(self, result: SwitchingTimeResult) -> np.ndarray:
        """``result``'s T vector with controls in the thesis's order."""
        return self.example.to_thesis_order(result.schedule).to_vector()


def run_example(example: ThesisExample, seed: bool = True, seed_maxiter: int = 200) -> ExampleRow:
    """Solve ``example`` from its thesis guess: zero terminal error with the default
    method and, if ``seed``, with the thesis's method (``"seed"`` or ``"steepest"``,
    at most ``seed_maxiter`` iterations); then the certified minimum time."""
    system = example.system()
    start = time.perf_counter()
    default = solve_switching_times(system, example.x0, example.target, example.guess)
    thesis_method = None
    if seed:
        thesis_method = solve_switching_times(
            system,
            example.x0,
            example.target,
            example.guess,
            method=example.method,
            maxiter=seed_maxiter,
        )
    minimum = minimum_time(system, example.x0, example.target, example.guess)
    return ExampleRow(example, default, thesis_method, minimum, time.perf_counter() - start)


def run_examples(keys: Iterable[str] | None = None, seed: bool = True) -> list[ExampleRow]:
    """Rows for the examples with ``keys`` (default: all, equations then URDF rows)."""
    wanted = None if keys is None else set(keys)
    return [
        run_example(ex, seed)
        for ex in EXAMPLES + URDF_EXAMPLES
        if wanted is None or ex.key in wanted
    ]


def _vector(values: Sequence[float] | np.ndarray | None, digits: int = 5) -> str:
    if values is None:
        return "-"
    return "[" + " ".join(f"{v:.{digits}g}" for v in values) + "]"


def _outcome(result: SwitchingTimeResult | None) -> str:
    if result is None:
        return "-"
    mark = "" if result.success else f" ({result.status})"
    return f"{result.iterations}{mark}"


def _verdict(result: MinimumTimeResult) -> str:
    if result.certificate is None:
        return result.status
    return (
        "ok" if result.certificate.ok else "fails: " + ", ".join(result.certificate.failed_checks)
    )


def _structure(row: ExampleRow) -> str:
    return describe_structure(row.example.to_thesis_order(row.minimum.schedule))


def format_table(rows: Sequence[ExampleRow]) -> str:
    """A Markdown table: thesis T, our T, iterations, final cost and wall time."""
    lines = [
        "| ex. | thesis T | our T (default) | our T (thesis method) | thesis it. "
        "| default it. | thesis-method it. | final cost | time default [s] "
        "| time thesis method [s] | minimum t_f [s] | certificate | structure found |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for row in rows:
        ex, d, s = row.example, row.default, row.seed
        lines.append(
            f"| {ex.key} | {_vector(ex.thesis_T)} | {_vector(row.thesis_order(d))} "
            f"| {_vector(None if s is None else row.thesis_order(s))} "
            f"| {ex.thesis_iterations or '-'} | {_outcome(d)} | {_outcome(s)} "
            f"| {d.cost:.1e} | {d.wall_time:.3f} "
            f"| {'-' if s is None else f'{s.wall_time:.2f}'} "
            f"| {row.minimum.final_time:.7g} | {_verdict(row.minimum)} "
            f"| {_structure(row)} |"
        )
        if ex.notes:
            notes.append(f"- {ex.key}: {ex.notes}")
    return "\n".join(lines + ([""] + notes if notes else []))
