r"""True minimum time: structure search, fixed-structure time minimisation, certificate.

The thesis drives the terminal error to zero for a *given* switching
structure; :func:`minimum_time` also minimises :math:`t_f` and finds the
structure (initial signs and number of switches per control) itself:

1. **Start.** From the user's guess, or from a generated one: each control
   starts at the bound that the sensitivity of the terminal error to a control
   pulse at :math:`t = 0` favours (and each one-control flip of that),
   with :math:`\lceil (n-1)/m \rceil` evenly spaced switches (an extremal
   generically has :math:`n - 1` switches in all) or more, over horizons of a
   geometric sweep (from the system's time scale when it has one: a robot's
   double-integrator estimate; else from 0.25 s); more switches at a short
   horizon are tried before a long horizon, and within a horizon the start
   nearest the target goes first.
2. **Reach the target** with :func:`lagbang.solve_switching_times` (default
   constrained Gauss-Newton, with ``step_memory``).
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
   chatter (:data:`CHATTER_ROUNDS` rounds in a row add switches for a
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
import logging
import math
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypedDict, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._budget import DEFAULT_MAX_TIME, time_budget
from ._threads import single_threaded_blas
from ._validation import as_vector, check_keywords, count, optional_duration, positive_number
from .certificate import Certificate, certify
from .certificate.singular_arcs import describe_singular, singular_stretches
from .effort import Extremal, add_extremal, effort_named
from .exceptions import InvalidInputError, OutOfTime
from .optimize import SwitchingTimeResult, solve_switching_times
from .optimize._final_time import Evaluation, minimise_final_time
from .optimize._kkt import solve_kkt
from .optimize._problem import SwitchingTimeProblem
from .schedule import Schedule
from .simulate import check_schedule, check_system, simulate
from .status import Status
from .system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem

logger = logging.getLogger(__name__)

Vector = NDArray[np.float64]


class _Tolerances(TypedDict):
    """Terminal-error and integrator tolerances of one solve."""

    tol: float
    rtol: float
    atol: float


#: Horizons [s] tried, in order, when no guess is given and the system has no
#: time scale (shortest first: the thesis notes chatter is rarer when the guess
#: of t_f is below the optimum).
HORIZONS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0)
#: Horizons in units of the system's time scale (``system.time_scale``; a robot's
#: double-integrator estimate), when it has one. Measured in
#: ``benchmarks/bench_structure_search.py``: 11 of 11 robot motions certified
#: from no guess, against 8 of 11 with :data:`HORIZONS` (example-robot-data's
#: light double pendulum, optima 0.05-0.1 s, and a Panda shoulder motion are not
#: reached at all; a UR5 wrist motion takes 28.6 s against 25.5 s). Factors
#: from 0.5 were slower on both UR5 motions of ``bench_minimum_time.py`` (1.1
#: and 2.6 s against 0.5 and 1.0 s when measured).
HORIZON_FACTORS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0)
#: Generated starts have ceil((n-1)/m) switches per control and at most this
#: many more (every thesis problem and the UR5 motions start from the first two
#: counts; more switches come from the certificate's repairs, up to max_switches).
EXTRA_SWITCHES = 2
#: A switching structure after a round: initial signs, switch counts, t_f [s].
Structure = tuple[tuple[int, ...], tuple[int, ...], float]

#: The rounds chatter when, over CHATTER_ROUNDS consecutive rounds, t_f fell by less
#: than CHATTER_GAIN (relative) in each while switches were added: switches pile up
#: where the optimal control has infinitely many (a chattering, Fuller-type junction)
#: or is singular, and no finite bang-bang structure certifies. Measured on a Panda
#: motion of ``benchmarks/bench_minimum_time.py``: from its third round each round
#: adds switches to joints 1 and 3 (up to 20 on joint 1 by round 12) for 2e-7 to
#: 2e-5 relative in t_f, at ~10 s a round. On the UR5 motions that certify, one
#: round of such a small gain precedes the certified one, never two; the UR5 wrist
#: motion of ``benchmarks/bench_structure_search.py`` (absolute horizons) adds
#: switches for 2e-4 to 5e-4 a round in rounds 3-6 and is certified in round 8, so
#: a gain of 1e-3 would stop a search that succeeds.
CHATTER_ROUNDS, CHATTER_GAIN = 3, 1e-4

#: Gauss-Newton iterations allowed to reach the target from a start (guess or generated).
#: The starts reach it with ``step_memory`` (each backtracking starts at the last
#: accepted step length): measured on the 29 thesis runs of ``minimum_time`` (every
#: guess, and no guess once a problem) 1149 search simulations against 1477
#: (5.1a-1 from no guess 365 -> 209, 5.1b-1 610 -> 462), the same t_f and
#: certificates, and on the four UR5 runs of ``benchmarks/bench_minimum_time.py``
#: 117, 98, 340, 331 against 139, 114, 337, 329. In the repairs too it took a UR5 shoulder
#: motion of ``benchmarks/bench_structure_search.py`` to a schedule whose switches
#: sit 7e-7 s off the zeros of sigma (not certified, 4 s against 0.8 s), so the
#: repairs backtrack from the full step.
START_ITERATIONS = 40
#: Loosest terminal error [state units] and integrator tolerances of the search
#: (start and SLSQP); the result is polished and certified at the caller's.
SEARCH_TOL, SEARCH_RTOL, SEARCH_ATOL = 1e-6, 1e-6, 1e-8
#: A failed certificate is refined by Newton's method on the optimality conditions
#: (``_refine``) when its stationarity residual and sign violations are at most
#: NEAR_EXTREMAL and the structure is right (``_near_extremal``): SLSQP stops at the
#: resolution of the search tolerances, which on UR5 motions left switches 2e-6 (of
#: sigma's scale) off the zeros of sigma against the certificate's 1e-6.
NEAR_EXTREMAL = 1e-3


#: The certificate type of a :class:`MinimumTimeResult`.
CertificateT = TypeVar("CertificateT")


@dataclass(frozen=True)
class MinimumTimeResult(Generic[CertificateT]):
    """Outcome of :func:`minimum_time`.

    Attributes
    ----------
    schedule : Schedule
        The minimal-structure schedule found; when the status is
        ``"unreachable"``, the start that came nearest the target (its
        ``terminal_error`` says how near; infinite if no start was simulated).
    final_time : float
        :math:`t_f` [s].
    certificate : Certificate, BoundedCertificate or None
        Pontryagin check of ``schedule`` (None if no schedule reached the
        target, or if ``x0`` is the target); a
        :class:`lagbang.bounded.BoundedCertificate` from
        :func:`lagbang.minimum_time_bounded`.
    success : bool
        True when the target is reached and the certificate is ``ok``, or when
        ``x0`` is the target.
    status : str
        ``"certified"``, ``"not_certified"`` (reaches the target, fails the
        certificate), ``"unreachable"`` (no structure tried reaches the target)
        or ``"at_target"`` (``|x0 - target| <= tol``: the schedule has
        :math:`t_f = 0`, no switches, and is optimal without a certificate).
    message : str
        Reason, with what to change on failure.
    terminal_error : ndarray, shape (n,)
        :math:`X(t_f) - X_d`.
    iterations : int
        Optimiser iterations over all rounds.
    rounds : int
        Structure rounds (solve, simplify, certify).
    wall_time : float
        Seconds.
    structures : list of tuple
        ``(initial signs, switch counts, t_f)`` after every round.
    extremals : list of Extremal
        Every distinct certified extremal found, fastest first (the optimality
        report: with ``effort="thorough"`` the result is the first of them).
    starts : int
        Starts that reached the target and went through the rounds.
    """

    schedule: Schedule
    final_time: float
    certificate: CertificateT | None
    success: bool
    status: str
    message: str
    terminal_error: Vector
    iterations: int
    rounds: int
    wall_time: float
    structures: list[Structure] = field(repr=False)
    extremals: list[Extremal] = field(default_factory=list, repr=False)
    starts: int = 0

    @property
    def structure(self) -> str:
        """The switching structure, e.g. ``"u1: -+ | u2: +-+"``."""
        return describe_structure(self.schedule)


def describe_structure(schedule: Schedule, names: list[str] | None = None) -> str:
    """Signs of every arc of every control, e.g. ``"u1: -+ | u2: +-+"``."""
    parts = []
    for j, (sign, times) in enumerate(zip(schedule.initial, schedule.switch_times)):
        signs = "".join("+" if sign * (-1) ** k > 0 else "-" for k in range(times.size + 1))
        parts.append(f"{names[j] if names else f'u{j + 1}'}: {signs}")
    return " | ".join(parts)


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
        Starting schedules that reach the target to try (the guess first, then
        generated ones); default ``effort``'s.
    effort
        ``"quick"`` (default: the first certified extremal ends the search, at most
        6 starts) or ``"thorough"`` (24 starts, every one taken through its rounds,
        the fastest certified extremal returned); :data:`lagbang.effort.EFFORTS`.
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
    solve_options: _Tolerances = {"tol": tol, "rtol": rtol, "atol": atol}
    search_options: _Tolerances = {
        "tol": max(tol, SEARCH_TOL),
        "rtol": max(rtol, SEARCH_RTOL),
        "atol": max(atol, SEARCH_ATOL),
    }
    notify = progress or (lambda _line: None)
    offset = x0v - target_v
    if float(np.linalg.norm(offset)) <= tol:  # no motion: t_f = 0 is the minimum
        stay = Schedule(np.ones(system.n_controls), [[]] * system.n_controls, 0.0)
        message = (
            f"x0 is the target (|x0 - target| = {np.linalg.norm(offset):.3g} <= tol = {tol:g}): "
            "the minimum time is 0 s, no motion"
        )
        return _result(start, system, stay, None, Status.AT_TARGET, message, 0, [], offset)

    deadline = math.inf if max_time is None else start + float(max_time)
    generated = _generated_guesses(system, x0v, target_v, limit, deadline)
    starts = itertools.chain([guess] if guess is not None else [], generated)
    iterations, feasible_starts = 0, 0
    extremals: list[Extremal] = []
    chatter: str | None = None
    best: tuple[Schedule, Certificate, list[Structure]] | None = None
    nearest: SwitchingTimeResult | None = None  # of the starts, when none is certified-checked
    interrupted = False  # by the budget, inside a simulation
    try:
        with time_budget(max_time):
            for candidate in starts:
                if time.perf_counter() > deadline:
                    break
                reached = solve_switching_times(
                    system,
                    x0v,
                    target_v,
                    candidate,
                    maxiter=START_ITERATIONS,
                    max_time=_left(deadline),
                    step_memory=True,
                    **search_options,
                )
                iterations += reached.iterations
                if nearest is None or reached.cost < nearest.cost:
                    nearest = reached  # shown only if no start is certified-checked in time
                if not reached.success:
                    continue
                feasible_starts += 1
                schedule, certificate, structures, its, chattered = _rounds(
                    system,
                    x0v,
                    target_v,
                    reached,
                    max_rounds,
                    limit,
                    maxiter,
                    merge_tol,
                    (search_options, solve_options),
                    options,
                    notify,
                    deadline,
                )
                iterations += its
                chatter = chattered or chatter
                if certificate.ok:
                    found = Extremal(schedule.final_time, describe_structure(schedule), schedule)
                    add_extremal(extremals, found)
                if best is None or _better(schedule, certificate, best[0], best[1]):
                    best = (schedule, certificate, structures)
                if (certificate.ok and level.stop_at_certified) or feasible_starts >= max_starts:
                    break
    except OutOfTime:
        interrupted = True
    out_of_time = (best is None or not best[1].ok) and (
        interrupted or time.perf_counter() > deadline
    )
    budget = (
        f"; stopped at the time budget max_time={max_time} s: raise it or pass a guess"
        if out_of_time
        else ""
    )
    if best is None:
        return _result(
            start,
            system,
            None if nearest is None else nearest.schedule,
            None,
            Status.UNREACHABLE,
            "no switching structure tried reaches the target: check that the target is "
            "reachable with these control bounds, or pass a guess with more switches" + budget,
            iterations,
            [],
            None if nearest is None else nearest.terminal_error,
            starts=feasible_starts,
        )
    schedule, certificate, structures = best
    stopped = (
        f"the rounds of a start were stopped because {chatter}; "
        if chatter is not None and not certificate.ok
        else ""
    )
    stretches = [] if certificate.ok else singular_stretches(certificate)
    if stretches:
        stopped = describe_singular(stretches, system.control_names) + "; " + stopped
    return _result(
        start,
        system,
        schedule,
        certificate,
        Status.CERTIFIED if certificate.ok else Status.NOT_CERTIFIED,
        stopped + certificate.message + budget,
        iterations,
        structures,
        extremals=extremals,
        starts=feasible_starts,
    )


def _better(a: Schedule, cert_a: Certificate, b: Schedule, cert_b: Certificate) -> bool:
    """Certified beats uncertified, reaching the target beats missing it; then the
    shorter final time wins."""
    rank_a = (cert_a.ok, "target" not in cert_a.failed_checks)
    rank_b = (cert_b.ok, "target" not in cert_b.failed_checks)
    if rank_a != rank_b:
        return rank_a > rank_b
    return a.final_time < b.final_time


def _rounds(
    system: ControlAffineSystem,
    x0: Vector,
    target: Vector,
    reached: SwitchingTimeResult,
    max_rounds: int,
    limit: int,
    maxiter: int,
    merge_tol: float,
    options: tuple[_Tolerances, _Tolerances],
    certificate_options: dict[str, Any],
    notify: Callable[[str], None],
    deadline: float,
) -> tuple[Schedule, Certificate, list[Structure], int, str | None]:
    """Steps 3-5 from a start that reaches the target (until ``deadline``, or the
    enclosing time budget, which ends a round inside a simulation: then the best
    round so far, or :class:`OutOfTime` if the first round did not end).

    Returns the best schedule that was certified-checked (certified first,
    then the shortest), with its own certificate, the structures, the
    iterations, and why the rounds chatter (:func:`_chattering`) when that
    ended them; a structure met again with the same :math:`t_f` (a cycle of
    repairs) also ends the rounds.
    """
    structures: list[Structure] = []
    iterations = 0
    best: tuple[Schedule, Certificate] | None = None
    chatter: str | None = None
    schedule, evaluated = reached.schedule, _evaluation(reached)
    for round_index in range(1, max_rounds + 1):
        try:
            if round_index > 1 and time.perf_counter() > deadline:
                break
            schedule, its = _shortest(
                system, x0, target, schedule, maxiter, merge_tol, options, deadline, evaluated
            )
            evaluated = None
            iterations += its
            certificate = certify(system, x0, schedule, target=target, **certificate_options)
            if not certificate.ok and _near_extremal(certificate):
                refined = _refine(system, x0, target, certificate.schedule, options[1])
                if refined is not None:
                    checked = certify(system, x0, refined, target=target, **certificate_options)
                    if _better(refined, checked, schedule, certificate):
                        schedule, certificate = refined, checked
            if best is None or _better(schedule, certificate, *best):
                best = (schedule, certificate)
            structure = (
                tuple(int(s) for s in schedule.initial),
                schedule.switch_counts,
                schedule.final_time,
            )
            if any(
                seen[:2] == structure[:2] and abs(seen[2] - structure[2]) <= merge_tol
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
            chatter = _chattering(structures)
            if chatter is not None:
                notify(f"stopped: {chatter}")
                break
            implied = _costate_schedule(certificate, limit)
            if implied is not None:
                repaired = solve_switching_times(
                    system,
                    x0,
                    target,
                    implied,
                    maxiter=START_ITERATIONS,
                    max_time=_left(deadline),
                    **options[0],
                )
                iterations += repaired.iterations
                if repaired.success:
                    schedule, evaluated = repaired.schedule, _evaluation(repaired)
                    continue
            grown = _grow(schedule, certificate, limit)
            if grown is None:
                break
            schedule = grown
        except OutOfTime:
            if best is None:  # nothing certified-checked: the caller keeps the start
                raise
            break
    assert best is not None  # max_rounds >= 1 and the first round always runs
    return best[0], best[1], structures, iterations, chatter


def _near_extremal(certificate: Certificate) -> bool:
    """Whether a failed certificate fails by little: the structure is right (sigma
    changes sign at every switch, no missing switch, no singular arc) and the
    stationarity residual and sign violations are at most :data:`NEAR_EXTREMAL`."""
    return (
        set(certificate.failed_checks) <= {"multipliers", "sign", "switches", "hamiltonian"}
        and certificate.multiplier_residual <= NEAR_EXTREMAL
        and certificate.worst_violation <= NEAR_EXTREMAL
        and all(check.switch_sign_changes.all() for check in certificate.control_checks)
    )


def _refine(
    system: ControlAffineSystem,
    x0: Vector,
    target: Vector,
    schedule: Schedule,
    tolerances: _Tolerances,
) -> Schedule | None:
    """``schedule`` after Newton's method on its optimality conditions
    (:func:`~lagbang.optimize._kkt.solve_kkt`) at ``tolerances``; None where it
    does not apply."""
    problem = _problem(system, x0, target, schedule, tolerances)
    T = schedule.to_vector()
    try:
        r, J = problem.residual_and_jacobian(T)
        outcome = solve_kkt(problem, T, r, J, tolerances["tol"])
    except FloatingPointError:
        return None
    logger.debug("KKT refinement: %s", "not applicable" if outcome is None else outcome.status)
    return None if outcome is None else schedule.with_vector(outcome.T)


def _problem(
    system: ControlAffineSystem,
    x0: Vector,
    target: Vector,
    schedule: Schedule,
    tolerances: _Tolerances,
    deadline: float = math.inf,
) -> SwitchingTimeProblem:
    """The switching-time problem of ``schedule``'s structure, unit weights, at
    ``tolerances``."""
    return SwitchingTimeProblem(
        system,
        x0,
        target,
        schedule,
        np.ones(x0.size),
        rtol=tolerances["rtol"],
        atol=tolerances["atol"],
        deadline=deadline,
    )


def _chattering(structures: list[Structure]) -> str | None:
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


def _result(
    start: float,
    system: ControlAffineSystem,
    schedule: Schedule | None,
    certificate: Certificate | None,
    status: str,
    message: str,
    iterations: int,
    structures: list[Structure],
    error: Vector | None = None,
    extremals: list[Extremal] | None = None,
    starts: int = 0,
) -> MinimumTimeResult:
    """The result of ``schedule`` with its certificate, whose simulation gives the
    terminal error; an unreachable target comes with the nearest start and its
    ``error`` or, when no start was simulated, a placeholder schedule."""
    if schedule is None:
        schedule = Schedule(
            np.ones(system.n_controls, dtype=int), [[] for _ in range(system.n_controls)], 1.0
        )
    if error is None and certificate is not None and certificate.terminal_error is not None:
        error = certificate.terminal_error  # the certificate simulated this schedule
    if error is None:
        error = np.full(system.n_states, np.inf)
    if status == Status.CERTIFIED:
        message = f"certified minimum time t_f = {schedule.final_time:.9g} s"
    elif status == Status.NOT_CERTIFIED:
        message = (
            f"reaches the target in t_f = {schedule.final_time:.9g} s but is not "
            f"certified time-optimal: {message}"
        )
    return MinimumTimeResult(
        schedule=schedule,
        final_time=schedule.final_time,
        certificate=certificate,
        success=status in (Status.CERTIFIED, Status.AT_TARGET),
        status=status,
        message=message,
        terminal_error=error,
        iterations=iterations,
        rounds=len(structures),
        wall_time=time.perf_counter() - start,
        structures=structures,
        extremals=[] if extremals is None else extremals,
        starts=starts,
    )


def _left(deadline: float) -> float | None:
    """Seconds to ``deadline`` (a :func:`time.perf_counter` value), ``None`` for no deadline."""
    return None if deadline == math.inf else max(deadline - time.perf_counter(), 0.0)


def _generated_guesses(
    system: ControlAffineSystem,
    x0: Vector,
    target: Vector,
    limit: int,
    deadline: float = math.inf,
) -> Iterator[Schedule]:
    """Schedules to start from (step 1): ceil((n-1)/m) to ceil((n-1)/m) +
    :data:`EXTRA_SWITCHES` switches per control (at most ``limit``), over every
    horizon (:data:`HORIZON_FACTORS` times the system's time scale, or
    :data:`HORIZONS`), the pairs in diagonal order (below); none after
    ``deadline``."""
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
    # (on a UR5 a 4-32 s horizon spins the wrists at thousands of rad/s: each such
    # start cost seconds, and a motion whose short starts fail swept them for 3 min).
    pairs = sorted(
        itertools.product(range(len(levels)), range(len(horizons))),
        key=lambda pair: (pair[0] + pair[1], pair[0]),
    )
    for level, index in pairs:
        if time.perf_counter() > deadline:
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
        yield from sorted(candidates, key=lambda c: _miss(system, x0, target, c, deadline))


def _miss(
    system: ControlAffineSystem,
    x0: Vector,
    target: Vector,
    schedule: Schedule,
    deadline: float = math.inf,
) -> float:
    """Terminal-error norm of ``schedule`` at the search tolerances (inf if it diverges,
    or without simulating past ``deadline``).

    Ranking a horizon's generated starts by it is cheap (state only) next to
    Gauss-Newton from a start that fails: measured on the UR5 shoulder motion,
    the one start of its first horizon that reaches the target is also the
    nearest (|r| 130 against 136-171), and each failing start cost 0.15-0.23 s.
    """
    if time.perf_counter() > deadline:
        return math.inf
    try:
        x_end = simulate(system, x0, schedule, rtol=SEARCH_RTOL, atol=SEARCH_ATOL).terminal_state
    except FloatingPointError:
        return math.inf
    return float(np.linalg.norm(x_end - target))


def _shortest(
    system: ControlAffineSystem,
    x0: Vector,
    target: Vector,
    schedule: Schedule,
    maxiter: int,
    merge_tol: float,
    options: tuple[_Tolerances, _Tolerances],
    deadline: float = math.inf,
    evaluated: Evaluation | None = None,
) -> tuple[Schedule, int]:
    """Steps 3-4: minimise t_f on this structure, simplify, repeat while it shrinks.

    ``options`` are the solver options of the search (SLSQP, repairs) and of
    the final polish: the schedule returned reaches the target at the latter.
    Past ``deadline`` the search stops; the polish still runs. ``evaluated``
    is the terminal error and Jacobian at ``schedule`` from the solve that
    reached it at the search's tolerances: SLSQP starts from them instead of
    simulating that point again.

    Where SLSQP converged, the simplified schedule is polished at once: void
    switches change neither the trajectory nor the optimality conditions of the
    other switch times (a switch at 0 or :math:`t_f`, or a coincident pair,
    sits on an active constraint of its own), so the point is a KKT point of
    the smaller structure too, where a new SLSQP would stop at its first
    iterate (measured on Ex. 5.1a: one iteration, after a repair that also did
    nothing).

    A structure with no more unknowns (switch times and t_f) than states is not
    minimised: where it reaches the target with a full-rank terminal Jacobian
    the reached point is isolated, and SLSQP could only confirm it (on Ex. 2.1,
    5.2-5.4 the optimum has exactly n - 1 switches). The certificate still
    judges it.
    """
    search, final = options
    iterations = 0
    while True:
        T = schedule.to_vector()
        minimised = schedule  # the SLSQP point, when SLSQP runs
        converged = False
        last = evaluated  # the search's residual and Jacobian at ``minimised``, if known
        if T.size > x0.size:  # else no more unknowns than terminal conditions: nothing to move
            problem = _problem(system, x0, target, schedule, search, deadline)
            T, its, converged, last = minimise_final_time(problem, T, maxiter, evaluated)
            iterations += its
            minimised = schedule.with_vector(problem.feasible(T))
        simplified, removed = minimised.without_void_switches(merge_tol)
        jacobian = None if last is None else last[1]
        if removed and converged:  # the same KKT point, on the smaller structure
            if last is not None:
                jacobian = _without_void_columns(
                    system, last, target, minimised, simplified, merge_tol
                )
            minimised = simplified
        elif removed:  # a smaller structure: reach the target again and minimise anew
            repaired = solve_switching_times(
                system, x0, target, simplified, max_time=_left(deadline), **search
            )
            iterations += repaired.iterations
            if repaired.success:
                schedule, evaluated = repaired.schedule, _evaluation(repaired)
                continue
            logger.debug("the smaller structure does not reach the target; keeping this one")
        polished = solve_switching_times(
            system, x0, target, minimised, final_jacobian=False, jacobian=jacobian, **final
        )
        iterations += polished.iterations
        if polished.success:
            return polished.schedule, iterations
        logger.debug("SLSQP point does not polish (%s); polishing the start", polished.message)
        start = solve_switching_times(system, x0, target, schedule, final_jacobian=False, **final)
        return start.schedule, iterations + start.iterations


def _without_void_columns(
    system: ControlAffineSystem,
    evaluation: Evaluation,
    target: Vector,
    schedule: Schedule,
    simplified: Schedule,
    merge_tol: float,
) -> NDArray[np.float64]:
    """The terminal Jacobian of ``simplified``, ``schedule.without_void_switches(merge_tol)``,
    from the residual and Jacobian of ``schedule``: a void switch moves nothing, so the
    other columns hold, except that of t_f after a switch at t_f, where x'(t_f) takes
    the control before it: recomputed at x(t_f) = target + residual."""
    residual, jacobian = evaluation
    kept = jacobian[:, ~schedule.void_switches(merge_tol)]
    final_time = schedule.final_time
    if any(t.size and t[-1] >= final_time - merge_tol for t in schedule.switch_times):
        control = simplified.controls(final_time, system.lower, system.upper)
        kept[:, -1] = system.velocities((target + residual)[None, :], control[None, :])[0]
    return kept


def _evaluation(result: SwitchingTimeResult) -> Evaluation | None:
    """The terminal error and Jacobian at ``result.schedule``, when the solve simulated them."""
    if result.terminal_jacobian is None:
        return None
    return result.terminal_error, result.terminal_jacobian


def _costate_schedule(certificate: Certificate, limit: int) -> Schedule | None:
    r"""Step 5, first try: every failing control replaced by the bang-bang control
    its switching function asks for (eq. 2.10): the lower bound where
    :math:`\sigma_j > 0`, the upper where :math:`\sigma_j < 0`, switching at its
    zero crossings. ``None`` when no control fails or the switches exceed ``limit``.

    This moves the trajectory (the target must be reached again), but it
    corrects a control that is on the wrong bound for a whole arc in one go,
    e.g. a wrong initial sign, which inserting switch pairs cannot.
    """
    schedule = certificate.schedule
    initial = schedule.initial.copy()
    switches = list(schedule.switch_times)
    changed = False
    for j, check in enumerate(certificate.control_checks):
        if not check.violation_intervals and not check.missing_switches.size:
            continue
        sigma = certificate.switching_functions[:, j]
        significant = np.flatnonzero(np.abs(sigma) > 1e-6 * check.scale)
        crossings = check.zero_crossings[
            (check.zero_crossings > 0.0) & (check.zero_crossings < schedule.final_time)
        ]
        if not significant.size or crossings.size > limit:
            continue
        initial[j] = -1 if sigma[significant[0]] > 0.0 else 1
        switches[j] = np.sort(crossings)
        changed = True
    return Schedule(initial, switches, schedule.final_time) if changed else None


def _grow(schedule: Schedule, certificate: Certificate, limit: int) -> Schedule | None:
    """Step 5: insert a coincident switch pair where the certificate says a control
    should flip; ``None`` when nothing can be added."""
    switches = [list(t) for t in schedule.switch_times]
    grown = False
    for j, check in enumerate(certificate.control_checks):
        at = list(check.missing_switches)
        if check.sign_violation > 0.0 and not at:
            at = [check.worst_time]
        for t in at[:1]:
            if len(switches[j]) + 2 > limit or not 0.0 < t < schedule.final_time:
                continue
            switches[j] = sorted(switches[j] + [float(t), float(t)])
            grown = True
    if not grown:
        return None
    return Schedule(schedule.initial, switches, schedule.final_time)
