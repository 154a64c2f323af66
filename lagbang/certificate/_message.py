"""The verdict of :func:`lagbang.certificate.certify`: failed checks and what to change."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .switching_function import ControlCertificate, Intervals

Vector = NDArray[np.float64]

#: Items of one list (intervals, switches, crossings) the message names; the rest are
#: counted (every one is in :attr:`lagbang.Certificate.control_checks`).
MESSAGE_ITEMS = 4


def _listed(items: list[str], what: str) -> str:
    """``items`` joined, the first :data:`MESSAGE_ITEMS` of them when there are more."""
    if len(items) <= MESSAGE_ITEMS:
        return ", ".join(items)
    return (
        ", ".join(items[:MESSAGE_ITEMS])
        + f" and {len(items) - MESSAGE_ITEMS} more (the control check's {what})"
    )


def _spans(intervals: Intervals, what: str) -> str:
    return _listed([f"[{a:.6g}, {b:.6g}] s" for a, b in intervals], what)


def _switch_notes(check: ControlCertificate, switch_tol: float) -> tuple[list[str], Vector]:
    """Advice for switches where sigma does not cross zero, and the unexplained crossings."""
    bad = (np.abs(check.switch_residuals) > switch_tol) | ~check.switch_sign_changes
    spare = list(check.missing_switches)
    advice = []
    for t, r, changes in zip(
        check.switch_times[bad], check.switch_residuals[bad], check.switch_sign_changes[bad]
    ):
        text = f"t = {t:.6g} s (sigma/scale = {r:.3g}{'' if changes else ', no sign change'})"
        if changes:
            near = min(check.zero_crossings, key=lambda z: abs(z - t))
            text += f": move it to the zero of sigma at {near:.6g} s"
        elif spare:
            near = min(spare, key=lambda z: abs(z - t))
            spare.remove(near)
            text += f": move it to the zero of sigma at {near:.6g} s"
        else:
            text += ": remove it"
        advice.append(text)
    notes = []
    if advice:
        notes.append(
            f"{check.name} switches where sigma does not cross zero: "
            + _listed(advice, "switch_times and switch_residuals")
        )
    return notes, np.asarray(spare, dtype=float)


def verdict(
    checks: tuple[ControlCertificate, ...],
    jumps: Vector,
    switch_times: Vector,
    switch_control: NDArray[np.int64],
    rank: int,
    n_states: int,
    hamiltonian: tuple[float, float],
    error: Vector | None,
    removed: int,
    tol: dict[str, float],
) -> tuple[tuple[str, ...], str]:
    """Names of the failed checks and a message saying which, where in time, and what to change.

    Parameters
    ----------
    checks
        Per-control results.
    jumps : ndarray, shape (p,)
        :math:`J^T \\nu - b`: the jump of H at each switch (T order), then H(t_f).
    switch_times, switch_control : ndarray, shape (p - 1,)
        Time [s] and control of each switch, T order.
    rank, n_states
        Rank of the terminal Jacobian and the number of states.
    hamiltonian
        :math:`\\max |H|` and where [s].
    error : ndarray, shape (n,), or None
        Terminal error, when a target was given.
    removed
        Number of void switches removed.
    tol
        The tolerances of :func:`~lagbang.certificate.certify`, by name.
    """
    failed: list[str] = []
    notes: list[str] = []
    if error is not None and np.max(np.abs(error)) > tol["target_tol"]:
        failed.append("target")
        notes.append(
            f"x(t_f) misses the target by {np.max(np.abs(error)):.3g} (max norm) > "
            f"target_tol={tol['target_tol']:g}: the schedule is infeasible; solve its switching "
            "times first (lagbang.solve_switching_times)"
        )
    if np.max(np.abs(jumps)) > tol["multiplier_tol"]:
        failed.append("multipliers")
        worst = np.argsort(-np.abs(jumps[:-1]))[:3]
        where = ", ".join(
            f"{checks[switch_control[i]].name} at {switch_times[i]:.6g} s (H jumps {jumps[i]:.3g})"
            for i in worst
        )
        notes.append(
            "no terminal costate makes every sigma_j vanish at its switches with H(t_f) = 0 "
            f"(residual {np.max(np.abs(jumps)):.3g} > multiplier_tol={tol['multiplier_tol']:g}; "
            f"{jumps.size} conditions on {n_states} multipliers, rank {rank}): the schedule is "
            "not an extremal" + (f"; worst switches: {where}" if where else "")
        )
    for c in checks:
        if c.sign_violation > tol["sign_tol"]:
            failed.append("sign")
            notes.append(
                f"{c.name} is on the wrong bound on "
                f"{_spans(c.violation_intervals, 'violation_intervals')} "
                f"(worst sigma/scale = {c.sign_violation:.3g} at t = {c.worst_time:.6g} s; "
                "eq. 2.10 wants the lower bound where sigma > 0, the upper where sigma < 0)"
            )
        switch_notes, unexplained = _switch_notes(c, tol["switch_tol"])
        if switch_notes:
            failed.append("switches")
            notes.extend(switch_notes)
        if c.missing_switches.size:
            failed.append("missing_switches")
        if unexplained.size:
            times = _listed([f"{t:.6g} s" for t in unexplained], "missing_switches")
            notes.append(
                f"sigma of {c.name} crosses zero at t = {times} where {c.name} does not "
                "switch: add a switch there"
            )
        if c.singular_intervals:
            failed.append("singular")
            notes.append(
                f"sigma of {c.name} stays near zero on "
                f"{_spans(c.singular_intervals, 'singular_intervals')}: possible "
                f"singular arc, where the minimum principle does not fix {c.name} (eq. 2.10.c) "
                "and a bang-bang schedule is not certified"
            )
    h_dev, h_time = hamiltonian
    if h_dev > tol["hamiltonian_tol"]:
        failed.append("hamiltonian")
        notes.append(
            f"|H| reaches {h_dev:.3g} at t = {h_time:.6g} s > "
            f"hamiltonian_tol={tol['hamiltonian_tol']:g} (H must vanish, eq. 2.4.e)"
        )
    voided = f" ({removed} void switches removed first)" if removed else ""
    if not failed:
        return (), (
            "the schedule satisfies the minimum principle's necessary conditions "
            f"(eqs. 2.4-2.10) to tolerance{voided}: a Pontryagin extremal, a candidate for "
            "minimum time (necessary, not sufficient)"
            + ("" if error is not None else "; the terminal state was not checked (no target)")
        )
    if rank < n_states and set(failed) - {"target", "multipliers"}:
        notes.append(
            f"the terminal costate is not unique (rank {rank} < n = {n_states}): the "
            "minimum-norm one was tested and another might pass, so this is inconclusive, "
            "not a proof of non-optimality"
        )
    return tuple(dict.fromkeys(failed)), "NOT certified" + voided + ": " + "; ".join(notes)
