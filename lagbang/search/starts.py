"""Generated starting schedules of the structure search (step 1 of
:func:`lagbang.minimum_time`): pulse-test signs, evenly spaced switches, a sweep of
horizons, nearest the target first."""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterator

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InvalidInputError
from ..schedule import Schedule
from ..simulate import simulate
from .problem import SEARCH_ATOL, SEARCH_RTOL, Search

Vector = NDArray[np.float64]

#: Horizons [s] tried, in order, when no guess is given and the system has no
#: time scale (docs/tuning.md).
HORIZONS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
#: Horizons in units of the system's time scale, when it has one (docs/tuning.md).
HORIZON_FACTORS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0)
#: Switches per control of a generated start beyond ceil((n-1)/m) (docs/tuning.md).
EXTRA_SWITCHES = 2


def generated_guesses(search: Search) -> Iterator[Schedule]:
    """Schedules to start from (step 1): ceil((n-1)/m) to ceil((n-1)/m) +
    :data:`EXTRA_SWITCHES` switches per control (at most ``search.limit``), over every
    horizon (:data:`HORIZON_FACTORS` times the system's time scale, or
    :data:`HORIZONS`), the pairs in diagonal order (below); none after the deadline."""
    system, x0, target, limit = search.system, search.x0, search.target, search.limit
    first = min(max(1, math.ceil((system.n_states - 1) / system.n_controls)), limit)
    middle = 0.5 * (system.lower + system.upper)
    scale = system.time_scale(x0, target)
    if scale is not None and not (np.isfinite(scale) and scale > 0.0):
        raise InvalidInputError(
            "system", f"time_scale(x0, target) must be a duration > 0 s or None, got {scale!r}"
        )
    horizons = HORIZONS if scale is None else tuple(scale * f for f in HORIZON_FACTORS)
    pulses: dict[float, Vector | None] = {}

    def pulse(horizon: float) -> Vector | None:
        """dC/du_j of a pulse at t = 0 (positive: the lower bound reduces the error),
        computed when first needed: long horizons cost long integrations."""
        if horizon not in pulses:
            try:
                x_end, phi = system.propagate(x0, middle, horizon, transition=True)
            except FloatingPointError:
                pulses[horizon] = None
            else:
                assert phi is not None
                pulses[horizon] = (x_end - target) @ phi @ system.input_matrix(x0)
        return pulses[horizon]

    levels = range(first, max(first, min(limit, first + EXTRA_SWITCHES)) + 1)
    # Diagonal order: (switches, horizon) pairs by the sum of their indices, fewer
    # switches first, so more switches at a short horizon come before a long horizon
    # (a long horizon spins a robot's joints fast: each such start costs seconds).
    pairs = sorted(
        itertools.product(range(len(levels)), range(len(horizons))),
        key=lambda pair: (pair[0] + pair[1], pair[0]),
    )
    for level, index in pairs:
        if time.perf_counter() > search.deadline:
            return
        per_control, horizon = levels[level], horizons[index]
        sensitivity = pulse(horizon)
        if sensitivity is None:
            continue
        favoured = np.where(sensitivity > 0.0, -1, 1)
        times = horizon * np.arange(1, per_control + 1) / (per_control + 1)
        # The favoured signs and each with one control flipped (the pulse
        # test only looks at t = 0 and drift, e.g. gravity, can mislead it),
        # nearest the target first.
        candidates = []
        for flip in range(-1, system.n_controls):
            signs = favoured.copy()
            if flip >= 0:
                signs[flip] = -signs[flip]
            candidates.append(Schedule(signs, [times] * system.n_controls, horizon))
        yield from sorted(candidates, key=lambda c: miss(search, c))


def miss(search: Search, schedule: Schedule) -> float:
    """Terminal-error norm of ``schedule`` at the search tolerances (inf if it diverges,
    or without simulating past the deadline).

    Ranking a horizon's generated starts by it is cheap (state only) next to
    Gauss-Newton from a start that fails.
    """
    if time.perf_counter() > search.deadline:
        return math.inf
    try:
        x_end = simulate(
            search.system, search.x0, schedule, rtol=SEARCH_RTOL, atol=SEARCH_ATOL
        ).terminal_state
    except FloatingPointError:
        return math.inf
    return float(np.linalg.norm(x_end - search.target))
