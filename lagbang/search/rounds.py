"""Steps 3-5 of :func:`lagbang.minimum_time` from one start: rounds of minimise,
simplify, certify and repair, until certified, chattering or out of rounds."""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

from ..certificate import Certificate, certify
from ..exceptions import OutOfTime
from ..optimize import SwitchingTimeResult, solve_switching_times
from ..schedule import Schedule
from .problem import START_ITERATIONS, Search, evaluation
from .repairs import costate_schedule, grow, near_extremal, refine
from .result import Structure, better, describe_structure
from .shortest import shortest

#: The rounds chatter when, over CHATTER_ROUNDS consecutive rounds, t_f fell by less
#: than CHATTER_GAIN (relative) in each while switches were added (docs/tuning.md).
CHATTER_ROUNDS, CHATTER_GAIN = 3, 1e-4


@dataclass
class Rounds:
    """What the rounds of one start found.

    Attributes
    ----------
    schedule : Schedule
        The best schedule certified-checked (certified first, then the shortest).
    certificate : Certificate
        Its own certificate.
    structures : list of Structure
        ``(initial signs, switch counts, t_f)`` after every round.
    iterations : int
        Optimiser iterations over the rounds.
    chatter : str or None
        Why the rounds chatter (:func:`chattering`), when that ended them.
    """

    schedule: Schedule
    certificate: Certificate
    structures: list[Structure] = field(default_factory=list)
    iterations: int = 0
    chatter: str | None = None


def run_rounds(search: Search, reached: SwitchingTimeResult) -> Rounds:
    """Steps 3-5 from a start that reaches the target (until ``deadline``, or the
    enclosing time budget, which ends a round inside a simulation: then the best
    round so far, or :class:`OutOfTime` if the first round did not end).

    A structure met again with the same :math:`t_f` (a cycle of repairs) also ends
    the rounds.
    """
    structures: list[Structure] = []
    iterations = 0
    best: tuple[Schedule, Certificate] | None = None
    chatter: str | None = None
    system, x0, target = search.system, search.x0, search.target
    options, notify = search.certificate_options, search.notify
    schedule, evaluated = reached.schedule, evaluation(reached)
    for round_index in range(1, search.max_rounds + 1):
        try:
            if round_index > 1 and time.perf_counter() > search.deadline:
                break
            schedule, its = shortest(search, schedule, evaluated)
            evaluated = None
            iterations += its
            certificate = certify(system, x0, schedule, target=target, **options)
            if not certificate.ok and near_extremal(certificate):
                refined = refine(search, certificate.schedule)
                if refined is not None:
                    checked = certify(system, x0, refined, target=target, **options)
                    if better(refined, checked, schedule, certificate):
                        schedule, certificate = refined, checked
            if best is None or better(schedule, certificate, *best):
                best = (schedule, certificate)
            structure = (
                tuple(int(s) for s in schedule.initial),
                schedule.switch_counts,
                schedule.final_time,
            )
            if any(
                seen[:2] == structure[:2] and abs(seen[2] - structure[2]) <= search.merge_tol
                for seen in structures
            ):
                break  # back at a schedule already checked: the repairs go round in a cycle
            structures.append(structure)
            verdict = "ok" if certificate.ok else "fails"
            notify(
                f"round {round_index}: t_f = {schedule.final_time:.9g} s, "
                f"{describe_structure(schedule)}, certificate {verdict}"
            )
            if certificate.ok:
                break
            chatter = chattering(structures)
            if chatter is not None:
                notify(f"stopped: {chatter}")
                break
            implied = costate_schedule(certificate, search.limit)
            if implied is not None:
                repaired = solve_switching_times(
                    system,
                    x0,
                    target,
                    implied,
                    maxiter=START_ITERATIONS,
                    max_time=search.left(),
                    **search.search_options,
                )
                iterations += repaired.iterations
                if repaired.success:
                    schedule, evaluated = repaired.schedule, evaluation(repaired)
                    continue
            grown = grow(schedule, certificate, search.limit)
            if grown is None:
                break
            schedule = grown
        except OutOfTime:
            if best is None:  # nothing certified-checked: the caller keeps the start
                raise
            break
    assert best is not None  # max_rounds >= 1 and the first round always runs
    return Rounds(best[0], best[1], structures, iterations, chatter)


def chattering(structures: list[Structure]) -> str | None:
    """Why the latest rounds chatter, or None.

    They chatter when each of the last :data:`CHATTER_ROUNDS` rounds lowered
    :math:`t_f` by less than :data:`CHATTER_GAIN` of it (or raised it) and
    the rounds added switches in all.
    """
    if len(structures) <= CHATTER_ROUNDS:
        return None
    window = structures[-CHATTER_ROUNDS - 1 :]
    if any(
        before[2] - after[2] >= CHATTER_GAIN * before[2]
        for before, after in itertools.pairwise(window)
    ):
        return None
    (_, first, first_tf), (_, last, last_tf) = window[0], window[-1]
    if sum(last) <= sum(first):
        return None
    grown = ", ".join(f"u{j + 1} {a} -> {b}" for j, (a, b) in enumerate(zip(first, last)) if b > a)
    return (
        f"it chatters: the last {CHATTER_ROUNDS} rounds added switches ({grown}) and "
        f"moved t_f by only {last_tf - first_tf:+.2g} s in all, as where the optimal "
        "control switches infinitely often or has a singular arc, which no bang-bang "
        "schedule certifies; the schedule returned is the best bang-bang one found "
        "(bound the switches with max_switches, or accept it as near-optimal)"
    )
