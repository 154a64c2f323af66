r"""A Pontryagin certificate: does a bang-bang schedule satisfy the minimum principle?

The minimum-time problem with free final time and fixed terminal state has the
Hamiltonian :math:`H = 1 + \lambda^T (G + F u)` (eq. 2.2). Its necessary
conditions (eqs. 2.4-2.10) are checked for a given schedule:

1. **Terminal multipliers.** :math:`\lambda(t_f) = \nu` is free. The schedule
   itself fixes it: :math:`\sigma_j(t_i) = 0` at every switch :math:`t_i` of
   control ``j`` and :math:`H(t_f) = 0` (eq. 2.4.d). These conditions are
   linear in :math:`\nu` with the columns of the terminal Jacobian
   :math:`J = \partial X(t_f)/\partial T` of :func:`lagbang.simulate` as
   coefficients (column ``i`` is :math:`\Phi(t_f, t_i) F_j (u_j^- - u_j^+)`,
   the last :math:`\dot x(t_f)`):

   .. math:: J^T \nu = [0, \dots, 0, -1]^T.

   Row ``i`` of :math:`J^T\nu - b` is the jump of :math:`H` at switch ``i``
   and the last row is :math:`H(t_f)`, so the residual is dimensionless.
   It is solved in least squares. With more switches than the ``n - 1`` an
   extremal generically has (chattering), it has no solution and the residual
   says so. When :math:`J` has rank below ``n`` (few switches, or dependent
   columns), :math:`\nu` is not unique: the minimum-norm :math:`\nu` is
   tested. A pass is then still a valid certificate (that :math:`\nu` is a
   multiplier), but a failed sign check is inconclusive, since another
   :math:`\nu + N z` (:math:`N` spanning the null space of :math:`J^T`) might
   pass; :attr:`Certificate.multiplier_rank` and the message say so.
2. **Sign condition** (eq. 2.10): control ``j`` must be at its lower bound where
   :math:`\sigma_j = \lambda^T F_j > 0` and at its upper bound where
   :math:`\sigma_j < 0`.
3. **Switches**: :math:`\sigma_j` vanishes and changes sign at each switch of
   control ``j``, and changes sign nowhere else (a zero crossing without a
   switch is a missing switch).
4. **Hamiltonian** (eq. 2.4.e): :math:`H(t) = 0` along the whole trajectory.
   :math:`H` is constant on every arc of an autonomous system and jumps by
   :math:`\sigma_j(t_i)(u_j^+ - u_j^-)` at a switch, so this restates checks
   1 and 3 on the samples; it also catches integration error.
5. **Singular arcs**: where :math:`\sigma_j \approx 0` for a finite time the
   minimum principle says nothing about :math:`u_j` (eq. 2.10.c), so a
   bang-bang schedule there is not certified.

Switching functions are normalised by their scale
:math:`\max_t |\sigma_j(t)|` over the horizon, so every tolerance on
:math:`\sigma` is dimensionless. The costate is normal (:math:`\lambda_0 = 1`);
abnormal extremals are not certified. These are *necessary* conditions: a
certificate says the schedule is a Pontryagin extremal, not that no faster
schedule exists.

Before the checks, void switches are removed: switches at :math:`t = 0` (they
flip the initial sign), at :math:`t_f`, and pairs of one control closer than
``void_tol`` (they cancel). Such switches change nothing in the trajectory but
would add spurious conditions :math:`\sigma_j(t_i) = 0`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._threads import single_threaded_blas
from .._validation import as_vector, count, optional_duration, positive_number
from ..schedule import Schedule
from ..simulate import check_schedule
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem
from ._message import verdict
from .costate import sample_trajectory
from .switching_function import ControlCertificate, check_switching_function

logger = logging.getLogger(__name__)

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class Certificate:
    """Outcome of :func:`certify`.

    Attributes
    ----------
    ok : bool
        True only if every check passes its tolerance (and, with a
        ``target``, the schedule reaches it).
    message : str
        What passed, or which checks failed, where in time, and what to change.
    failed_checks : tuple of str
        Names of the failed checks, among ``"target"``, ``"multipliers"``,
        ``"sign"``, ``"switches"``, ``"missing_switches"``, ``"hamiltonian"``
        and ``"singular"``.
    schedule : Schedule
        The schedule that was checked (the input without void switches).
    worst_violation : float
        The largest :attr:`ControlCertificate.sign_violation` (dimensionless).
    control_checks : tuple of ControlCertificate
        Per-control detail, in control order.
    hamiltonian_deviation : float
        :math:`\\max_t |H(t)|` over the samples (dimensionless; 0 on an extremal).
    multipliers : ndarray, shape (n,)
        :math:`\\nu = \\lambda(t_f)`, least-squares (minimum-norm) solution of
        :math:`J^T \\nu = [0, \\dots, 0, -1]^T`.
    multiplier_residual : float
        :math:`\\|J^T\\nu - b\\|_\\infty`: the largest jump of :math:`H` at a
        switch or :math:`|H(t_f)|`.
    multiplier_rank : int
        Rank of :math:`J`; below ``n`` the multipliers are not unique.
    terminal_error : ndarray, shape (n,), or None
        :math:`x(t_f) - x_d` when a ``target`` was given.
    times : ndarray, shape (N,)
        Sample times [s]; interior nodes appear twice (before and after).
    states, costates : ndarray, shape (N, n)
    controls : ndarray, shape (N, m)
        Control values on each sample's arc.
    switching_functions : ndarray, shape (N, m)
        :math:`\\sigma_j(t) = \\lambda^T F_j(x)`, not normalised.
    hamiltonian : ndarray, shape (N,)
        :math:`H(t)` with each sample's arc control.
    """

    ok: bool
    message: str
    failed_checks: tuple[str, ...]
    schedule: Schedule
    worst_violation: float
    control_checks: tuple[ControlCertificate, ...]
    hamiltonian_deviation: float
    multipliers: Vector
    multiplier_residual: float
    multiplier_rank: int
    terminal_error: Vector | None
    times: Vector = field(repr=False)
    states: Matrix = field(repr=False)
    costates: Matrix = field(repr=False)
    controls: Matrix = field(repr=False)
    switching_functions: Matrix = field(repr=False)
    hamiltonian: Vector = field(repr=False)


@single_threaded_blas
def certify(
    system: ControlAffineSystem,
    x0: ArrayLike,
    schedule: Schedule,
    *,
    target: ArrayLike | None = None,
    samples: int = 32,
    multiplier_tol: float = 1e-6,
    sign_tol: float = 1e-6,
    switch_tol: float = 1e-6,
    hamiltonian_tol: float = 1e-6,
    singular_tol: float = 1e-6,
    singular_duration: float | None = None,
    target_tol: float = 1e-6,
    void_tol: float = 1e-9,
    crossing_xtol: float = 1e-12,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> Certificate:
    r"""Check ``schedule`` against the minimum principle for minimum time (eqs. 2.2-2.10).

    Parameters
    ----------
    system
        The control-affine system.
    x0 : array_like, shape (n,)
        Initial state.
    schedule
        The bang-bang schedule to check.
    target : array_like, shape (n,), optional
        Desired final state; when given, a schedule that misses it by more
        than ``target_tol`` (max norm, state units) fails.
    samples
        Equal sub-intervals per arc at whose ends :math:`\lambda`,
        :math:`\sigma` and :math:`H` are sampled (from the integrator's dense
        output between its steps; :meth:`lagbang.ControlAffineSystem.sample_arc`).
    multiplier_tol
        Bound on :math:`\|J^T \nu - b\|_\infty` (dimensionless: jumps of H).
    sign_tol
        Bound on the normalised sign violation :math:`s_j \sigma_j/\text{scale}`.
    switch_tol
        Bound on :math:`|\sigma_j(t_i)|/\text{scale}` at a switch; normalised
        values below it count as zero when looking for sign changes.
    hamiltonian_tol
        Bound on :math:`\max_t |H(t)|`.
    singular_tol, singular_duration
        :math:`|\sigma_j|/\text{scale} <` ``singular_tol`` for longer than
        ``singular_duration`` [s] (default 1 % of :math:`t_f`) flags a
        possible singular arc. The default is ``switch_tol``'s: below it
        :math:`\sigma_j` counts as zero (its sign is not trusted), above it the
        sign checks hold it to the bound it demands. (It was 1e-3; that flagged
        a UR5 schedule whose :math:`\sigma` has a resolved lobe of 2.5e-5 of
        its scale between two switches, every sign check passing.)
    void_tol
        Switches within ``void_tol`` [s] of 0 or :math:`t_f`, and pairs of one
        control closer than it, are void and removed before checking.
    crossing_xtol
        Time tolerance [s] of :func:`scipy.optimize.brentq` when locating a
        zero crossing of :math:`\sigma_j` (by re-propagation).
    rtol, atol
        Integrator tolerances.

    Returns
    -------
    Certificate
        A failed check is a result (``ok`` False), not an exception.

    Raises
    ------
    InvalidInputError
        On a non-positive tolerance, bad ``x0``/``target`` or a schedule with
        the wrong number of controls.
    """
    check_schedule(system, schedule, moving=True)
    tolerances = {
        "multiplier_tol": multiplier_tol,
        "sign_tol": sign_tol,
        "switch_tol": switch_tol,
        "hamiltonian_tol": hamiltonian_tol,
        "singular_tol": singular_tol,
        "target_tol": target_tol,
        "void_tol": void_tol,
        "crossing_xtol": crossing_xtol,
    }
    for name, value in {**tolerances, "rtol": rtol, "atol": atol}.items():
        positive_number(value, name)
    optional_duration(singular_duration, "singular_duration", zero=True)
    count(samples, "samples")
    x0v = as_vector(x0, "x0", system.n_states)
    reduced, removed = schedule.without_void_switches(void_tol)
    duration = 0.01 * reduced.final_time if singular_duration is None else singular_duration
    trajectory = sample_trajectory(system, x0v, reduced, samples, rtol, atol)
    sim = trajectory.simulation
    assert sim.jacobian is not None  # sample_trajectory always returns it
    nu, jumps, rank = _terminal_multipliers(sim.jacobian)
    costates = trajectory.costates(nu)
    sigma = np.einsum("kn,knm->km", costates, system.input_matrices(trajectory.states))
    velocity = system.velocities(trajectory.states, trajectory.controls)
    hamiltonian = 1.0 + np.einsum("kn,kn->k", costates, velocity)
    arcs = sim.arcs
    delta = system.control(arcs.signs[arcs.switch_node - 1]) - system.control(
        arcs.signs[arcs.switch_node]
    )
    switch_sigma = jumps[:-1] / delta[np.arange(arcs.switch_node.size), arcs.switch_control]
    checks = tuple(
        check_switching_function(
            system,
            trajectory,
            costates,
            sigma[:, j],
            j,
            reduced.switch_times[j],
            switch_sigma[arcs.switch_control == j],
            sign_tol,
            switch_tol,
            singular_tol,
            duration,
            crossing_xtol,
            rtol,
            atol,
        )
        for j in range(system.n_controls)
    )
    error = None if target is None else sim.terminal_state - as_vector(target, "target", nu.size)
    deviation = abs(hamiltonian)
    h_dev = float(deviation.max())
    failed, message = verdict(
        checks,
        jumps,
        reduced.to_vector()[:-1],
        arcs.switch_control,
        rank,
        nu.size,
        (h_dev, float(trajectory.times[deviation.argmax()])),
        error,
        removed,
        tolerances,
    )
    logger.debug("certify: %s", message)
    return Certificate(
        ok=not failed,
        message=message,
        failed_checks=failed,
        schedule=reduced,
        worst_violation=max(c.sign_violation for c in checks),
        control_checks=checks,
        hamiltonian_deviation=h_dev,
        multipliers=nu,
        multiplier_residual=float(abs(jumps).max()),
        multiplier_rank=rank,
        terminal_error=error,
        times=trajectory.times,
        states=trajectory.states,
        costates=costates,
        controls=trajectory.controls,
        switching_functions=sigma,
        hamiltonian=hamiltonian,
    )


def _terminal_multipliers(jacobian: Matrix) -> tuple[Vector, Vector, int]:
    r"""Least-squares :math:`\nu` of :math:`J^T \nu = [0, \dots, 0, -1]`, residual and rank.

    Returns
    -------
    nu : ndarray, shape (n,)
    residual : ndarray, shape (p,)
        :math:`J^T \nu - b`: the jump of H at each switch, then :math:`H(t_f)`.
    rank : int
    """
    rhs = np.zeros(jacobian.shape[1])
    rhs[-1] = -1.0
    nu, _, rank, _ = np.linalg.lstsq(jacobian.T, rhs, rcond=None)
    return cast(Vector, nu), jacobian.T @ nu - rhs, int(rank)  # numpy's stubs: floating[Any]
