r"""True minimum time: structure search, fixed-structure time minimisation, certificate.

The thesis drives the terminal error to zero for a *given* switching
structure; :func:`minimum_time` also minimises :math:`t_f` and finds the
structure (initial signs and number of switches per control) itself:

1. **Start.** From the user's guess; then, with ``effort="global"`` or
   ``"thorough"``, from the bang patterns of coarse direct transcriptions
   (piecewise-constant controls on 20 intervals, minimum :math:`t_f` by SLSQP,
   :mod:`lagbang.search.transcription`), fastest first; then from a generated one: each control
   starts at the bound that the sensitivity of the terminal error to a control
   pulse at :math:`t = 0` favours (and each one-control flip of that),
   with :math:`\lceil (n-1)/m \rceil` evenly spaced switches (an extremal
   generically has :math:`n - 1` switches in all) or more, over horizons of a
   geometric sweep (from the system's time scale when it has one: a robot's
   double-integrator estimate; else from 0.25 s); more switches at a short
   horizon are tried before a long horizon, and within a horizon the start
   nearest the target goes first.
2. **Reach the target** with :func:`lagbang.solve_switching_times` (default
   constrained Gauss-Newton, with ``step_memory`` except from a coarse seed).
3. **Minimise** :math:`t_f` subject to :math:`X(t_f) = X_d` and the ordering
   constraints of eq. (3.3), by SciPy's SLSQP on the switching-time vector
   (objective :math:`t_f` scaled by :math:`\min(1, 3\,\mathrm{s} / t_{f0})`), with the exact
   terminal Jacobian as the constraint Jacobian; then polish the terminal
   error with Gauss-Newton, its first step with the search's last Jacobian.
4. **Simplify**: switches that meet cancel, a switch at 0 flips the initial
   sign (Ex. 3.1), a switch at :math:`t_f` is dropped; if anything was
   removed, go back to 3 with the smaller structure.
5. **Certify** with :func:`lagbang.certify` (Pontryagin). Where it fails by
   little (sigma changes sign at every switch, but the switches sit just off
   its zeros, as SLSQP leaves them at the search's resolution), the schedule is
   first refined by Newton's method on the optimality conditions, with a
   finite-difference reduced Hessian, at the caller's tolerances
   (:mod:`lagbang.optimize._kkt`), and certified again. Where it still fails,
   every failing control is first replaced by the bang-bang control its
   switching function asks for (lower bound where :math:`\sigma_j > 0`,
   switches at the zero crossings of :math:`\sigma_j`) and the target is
   reached again from there; this corrects a wrong initial sign in one go.
   If that does not reach the target, a pair of coincident switches is
   inserted where a switching function demands the other bound (or crosses
   zero with no switch) -- it leaves the trajectory unchanged, so step 3
   starts feasible and can open the pair. The loop repeats until the
   schedule is certified or ``max_rounds`` is spent, or until the rounds
   chatter (:data:`~lagbang.search.rounds.CHATTER_ROUNDS` rounds in a row add switches for a
   negligible gain in :math:`t_f`): switches piling up mean the optimal
   control switches infinitely often or has a singular arc, which no
   bang-bang structure certifies, so the next start is tried and the
   result's message says so.

The search (steps 2-4) integrates at ``rtol >= 1e-6`` and stops the first
reach at a terminal error of ``1e-6``; every schedule it keeps is polished,
and certified, at the caller's tolerances.

Growing the structure from the switching functions, rather than a direct
transcription on a time grid, keeps every intermediate schedule exactly
bang-bang and uses the certificate we need anyway. The result is
a Pontryagin extremal, a local minimum of :math:`t_f`: not a proof that no
faster schedule with another structure exists.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from .._budget import DEFAULT_MAX_TIME, time_budget
from .._threads import single_threaded_blas
from .._validation import as_vector, check_keywords, count, optional_duration, positive_number
from ..certificate import Certificate, certify
from ..certificate.singular_arcs import describe_singular, singular_stretches
from ..exceptions import InvalidInputError, OutOfTime
from ..optimize import GaussNewtonOptions, SwitchingTimeResult, solve_switching_times
from ..schedule import Schedule
from ..simulate import check_schedule, check_system
from ..status import Status
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem
from .effort import Extremal, add_extremal, effort_named
from .problem import SEARCH_ATOL, SEARCH_RTOL, SEARCH_TOL, START_ITERATIONS, Search, Tolerances
from .result import MinimumTimeResult, better, describe_structure, make_result
from .rounds import Rounds, run_rounds
from .starts import generated_guesses
from .transcription import coarse_guesses


@single_threaded_blas
def minimum_time(
    system: ControlAffineSystem,
    x0: ArrayLike,
    target: ArrayLike,
    guess: Schedule | None = None,
    *,
    tol: float = 1e-9,
    merge_tol: float = 1e-6,
    max_rounds: int = 12,
    max_switches: int | None = None,
    max_starts: int | None = None,
    effort: str = "quick",
    max_time: float | None = DEFAULT_MAX_TIME,
    maxiter: int = 200,
    certificate_options: dict[str, float] | None = None,
    progress: Callable[[str], None] | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> MinimumTimeResult[Certificate]:
    r"""Minimum-time bang-bang schedule from ``x0`` to ``target``, certified.

    Parameters
    ----------
    system
        Any control-affine system (a :class:`lagbang.Robot` included).
    x0, target : array_like, shape (n,)
        Initial and final state.
    guess
        Optional starting schedule: a starting point, not a cage -- signs and
        switch counts change as the search requires.
    tol
        Terminal-error norm to reach (state units).
    merge_tol
        Switches closer than this [s] (to each other, to 0 or to :math:`t_f`)
        are void and removed.
    max_rounds
        Limit on solve-simplify-certify rounds.
    max_switches
        Limit on switches per control, ``>= 1``; default ``2 n`` or the most
        switches of one control of ``guess``. A guess with more is refused.
    max_starts
        Starting schedules that reach the target to try (the guess first, then the
        global phase's seeds, then generated ones); default ``effort``'s.
    effort
        ``"quick"`` (default: generated starts, the first certified extremal ends
        the search, at most 6 starts), ``"global"`` (the same after a global phase:
        three coarse direct transcriptions whose bang patterns are the first starts,
        :mod:`lagbang.search.transcription`) or ``"thorough"`` (six coarse
        transcriptions, 24 starts, every one taken through its rounds, the fastest
        certified extremal returned); :data:`lagbang.search.effort.EFFORTS`. Quick and
        global stop 12 starts after one that ends on a singular arc or chatter while
        none is certified (``Effort.after_unprovable``); thorough tries every start.
        Every distinct certified extremal found is in the result's ``extremals``.
    max_time
        Wall-time budget [s] of the whole call, checked before every simulation
        and at every integrator step (the start generator's, the polish's and
        the certificate's included): when it is spent the best schedule
        certified-checked so far is returned, with a message that says so.
        Default :data:`DEFAULT_MAX_TIME` (60 s); None: no budget.
    maxiter
        SLSQP iteration limit per round.
    certificate_options
        Keyword arguments for :func:`lagbang.certify` (tolerances).
    progress
        Called with a one-line status after each round (e.g. to print).
    rtol, atol
        Integrator tolerances.

    Returns
    -------
    MinimumTimeResult
        Failure (unreachable target, no certificate) is a result, not an exception.
    """
    start = time.perf_counter()
    check_system(system)
    x0v = as_vector(x0, "x0", system.n_states)
    target_v = as_vector(target, "target", system.n_states)
    with np.errstate(all="ignore"):
        start_rates = system.dynamics(x0v, 0.5 * (system.lower + system.upper))
        start_inputs = system.input_matrix(x0v)
    if not (np.all(np.isfinite(start_rates)) and np.all(np.isfinite(start_inputs))):
        raise InvalidInputError(
            "x0",
            f"the dynamics are not finite at x0 = {x0v} (a singular mass matrix there?): "
            "choose another start",
        )
    if guess is not None:
        check_schedule(system, guess, "guess", moving=True)
    for name, value in (("tol", tol), ("merge_tol", merge_tol), ("rtol", rtol), ("atol", atol)):
        positive_number(value, name)
    optional_duration(max_time, "max_time")
    level = effort_named(effort)
    max_starts = level.starts if max_starts is None else max_starts
    for name, number in (
        ("max_rounds", max_rounds),
        ("max_starts", max_starts),
        ("maxiter", maxiter),
    ):
        count(number, name)
    limit = 2 * system.n_states if max_switches is None else count(max_switches, "max_switches")
    if guess is not None and max_switches is None:
        limit = max(limit, *guess.switch_counts)  # the default bound does not cage a guess
    if guess is not None and max(guess.switch_counts) > limit:
        raise InvalidInputError(
            "guess",
            f"has {max(guess.switch_counts)} switches on one control, more than "
            f"max_switches={limit}: raise max_switches or pass a guess with fewer switches",
        )
    if certificate_options is not None and not isinstance(certificate_options, Mapping):
        raise InvalidInputError(
            "certificate_options",
            f"must be a dict of certify's options, got {certificate_options!r}",
        )
    if progress is not None and not callable(progress):
        raise InvalidInputError("progress", f"must be a callable of one str, got {progress!r}")
    options = dict(certificate_options or {})
    check_keywords(options, certify, "certificate_options")
    if "target" in options:
        raise InvalidInputError(
            "certificate_options", "must not hold 'target': the certificate checks this target"
        )
    solve_options: Tolerances = {"tol": tol, "rtol": rtol, "atol": atol}
    search_options: Tolerances = {
        "tol": max(tol, SEARCH_TOL),
        "rtol": max(rtol, SEARCH_RTOL),
        "atol": max(atol, SEARCH_ATOL),
    }
    offset = x0v - target_v
    if float(np.linalg.norm(offset)) <= tol:  # no motion: t_f = 0 is the minimum
        stay = Schedule(np.ones(system.n_controls), [[]] * system.n_controls, 0.0)
        message = (
            f"x0 is the target (|x0 - target| = {np.linalg.norm(offset):.3g} <= tol = {tol:g}): "
            "the minimum time is 0 s, no motion"
        )
        return make_result(
            start,
            system,
            schedule=stay,
            certificate=None,
            status=Status.AT_TARGET,
            message=message,
            iterations=0,
            structures=[],
            error=offset,
        )

    deadline = math.inf if max_time is None else start + float(max_time)
    search = Search(
        system,
        x0v,
        target_v,
        limit=limit,
        maxiter=maxiter,
        merge_tol=merge_tol,
        max_rounds=max_rounds,
        search_options=search_options,
        final_options=solve_options,
        certificate_options=options,
        notify=progress or (lambda _line: None),
        deadline=deadline,
    )
    generated = generated_guesses(search)
    coarse = coarse_guesses(search, level.coarse_factors)
    # (start, step_memory): a coarse seed is close to the target, where the memory of the
    # steps of a far start stalled Gauss-Newton (a Panda seed: stalled with it,
    # converged in 31 iterations without)
    starts = itertools.chain(
        [(guess, True)] if guess is not None else [],
        ((seed, False) for seed in coarse),
        ((generated_start, True) for generated_start in generated),
    )
    iterations, feasible_starts, tried = 0, 0, 0
    unprovable_at: int | None = None  # starts tried when one first ended unprovable
    extremals: list[Extremal] = []
    chatter: str | None = None
    best: Rounds | None = None
    nearest: SwitchingTimeResult | None = None  # of the starts, when none is certified-checked
    interrupted = False  # by the budget, inside a simulation
    gave_up = False  # after an unprovable start
    try:
        with time_budget(max_time):
            for candidate, memory in starts:
                if time.perf_counter() > deadline:
                    break
                if (
                    level.after_unprovable is not None
                    and unprovable_at is not None
                    and not extremals
                    and tried - unprovable_at >= level.after_unprovable
                ):
                    gave_up = True
                    break
                tried += 1
                reached = solve_switching_times(
                    system,
                    x0v,
                    target_v,
                    candidate,
                    maxiter=START_ITERATIONS,
                    max_time=search.left(),
                    options=GaussNewtonOptions(step_memory=memory),
                    **search_options,
                )
                iterations += reached.iterations
                if nearest is None or reached.cost < nearest.cost:
                    nearest = reached  # shown only if no start is certified-checked in time
                if not reached.success:
                    continue
                feasible_starts += 1
                rounds = run_rounds(search, reached)
                iterations += rounds.iterations
                chatter = rounds.chatter or chatter
                schedule, certificate = rounds.schedule, rounds.certificate
                if unprovable_at is None and not certificate.ok:
                    if rounds.chatter is not None or singular_stretches(certificate):
                        unprovable_at = tried
                if certificate.ok:
                    found = Extremal(schedule.final_time, describe_structure(schedule), schedule)
                    add_extremal(extremals, found)
                if best is None or better(schedule, certificate, best.schedule, best.certificate):
                    best = rounds
                if (certificate.ok and level.stop_at_certified) or feasible_starts >= max_starts:
                    break
    except OutOfTime:
        interrupted = True
    out_of_time = (best is None or not best.certificate.ok) and (
        interrupted or time.perf_counter() > deadline
    )
    budget = (
        f"; stopped at the time budget max_time={max_time} s: raise it or pass a guess"
        if out_of_time
        else ""
    )
    if gave_up:
        budget += (
            f"; the search stopped {level.after_unprovable} starts after the first that ended "
            f"on a singular arc or chatter: effort='thorough' tries every start"
        )
    if best is None:
        return make_result(
            start,
            system,
            schedule=None if nearest is None else nearest.schedule,
            certificate=None,
            status=Status.UNREACHABLE,
            message="no switching structure tried reaches the target: check that the target is "
            "reachable with these control bounds, or pass a guess with more switches" + budget,
            iterations=iterations,
            structures=[],
            error=None if nearest is None else nearest.terminal_error,
            starts=feasible_starts,
        )
    schedule, certificate = best.schedule, best.certificate
    stopped = (
        f"the rounds of a start were stopped because {chatter}; "
        if chatter is not None and not certificate.ok
        else ""
    )
    stretches = [] if certificate.ok else singular_stretches(certificate)
    if stretches:
        stopped = describe_singular(stretches, system.control_names) + "; " + stopped
    return make_result(
        start,
        system,
        schedule=schedule,
        certificate=certificate,
        status=Status.CERTIFIED if certificate.ok else Status.NOT_CERTIFIED,
        message=stopped + certificate.message + budget,
        iterations=iterations,
        structures=best.structures,
        extremals=extremals,
        starts=feasible_starts,
    )
