"""Recognising a singular optimum from a failed certificate: a switching function that
stays near zero over a long stretch, where no finite bang-bang structure certifies."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .verdict import Certificate

#: :math:`|\sigma_j|` below this fraction of its scale counts as near zero.
NEAR_ZERO = 0.05
#: A near-zero stretch at least this fraction of :math:`t_f` long is a singular arc.
MIN_SHARE = 0.1


@dataclass(frozen=True)
class SingularStretch:
    """Control ``control`` has :math:`|\\sigma| \\le` ``peak`` (relative to its scale)
    on ``[start, end]`` [s]."""

    control: int
    start: float
    end: float
    peak: float


def singular_stretches(
    certificate: Certificate, near_zero: float = NEAR_ZERO, min_share: float = MIN_SHARE
) -> list[SingularStretch]:
    """The longest near-zero stretch of every control's switching function on
    ``certificate``'s samples, where it lasts at least ``min_share`` of :math:`t_f`.

    On a singular arc :math:`\\sigma_j \\equiv 0` and the control is interior; a
    bang-bang schedule approximating it switches ever more often while
    :math:`\\sigma_j` stays small, so a long small stretch on a certificate that
    fails is the sign of one.
    """
    times = certificate.times
    final_time = certificate.schedule.final_time
    found = []
    for j, check in enumerate(certificate.control_checks):
        relative = np.abs(certificate.switching_functions[:, j]) / check.scale
        small = relative <= near_zero
        best: tuple[float, int, int] | None = None
        start = None
        for k, flag in enumerate([*small, False]):
            if flag and start is None:
                start = k
            elif not flag and start is not None:
                length = times[k - 1] - times[start]
                if best is None or length > best[0]:
                    best = (length, start, k - 1)
                start = None
        if best is not None and best[0] >= min_share * final_time:
            _, a, b = best
            peak = float(relative[a : b + 1].max())
            found.append(SingularStretch(j, float(times[a]), float(times[b]), peak))
    return found


def describe_singular(stretches: list[SingularStretch], names: list[str]) -> str:
    """A sentence naming each stretch, e.g. for a not-certified result's message."""
    parts = [
        f"{names[s.control]}'s switching function stays within {100 * s.peak:.2g} % of its "
        f"scale on [{s.start:.6g}, {s.end:.6g}] s"
        for s in stretches
    ]
    return (
        "; ".join(parts) + ": the optimum likely has a singular arc there (the control "
        "interior, no finite bang-bang schedule certifies it); the schedule returned is "
        "the best bang-bang approximation found"
    )
