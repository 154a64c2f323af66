r"""Pontryagin's conditions for minimum time with first-order state bounds.

With bounds :math:`S_b(x) = s_b x_{i_b} - c_b \le 0` adjoined directly
(Hartl, Sethi & Vickson 1995, informal theorem 4.1; Maurer 1977 for
control-affine systems and first-order bounds), an extremal has a costate
:math:`\lambda`, a multiplier :math:`\mu_b(t) \ge 0` that vanishes off the
bound, and jumps :math:`\eta \ge 0` at junctions such that

.. math::

    \dot\lambda = -H_x - \sum_b \mu_b \nabla S_b, \qquad
    \lambda(\tau^-) = \lambda(\tau^+) + \eta_b \nabla S_b, \qquad
    H = 1 + \lambda^T (G + F u) \equiv 0,

and ``u`` minimises :math:`H` pointwise: :math:`\sigma_j = \lambda^T F_j`
has the sign of its bang arc, and vanishes where ``j`` holds a bound (an
interior control).

**How it is computed.** The switching-time problem's KKT conditions give
terminal multipliers :math:`\nu` and one multiplier :math:`\nu_e` per junction
condition, in least squares: :math:`[J; J_g]^T [\nu; \nu_g] = [0, \dots, 0, -1]`
(the stationarity residual is checked). Its adjoint :math:`\lambda_{cl}`,
propagated backwards along the closed-loop field, jumps by :math:`\nu_e e_i`
at each entry. On a held arc, :math:`\lambda = \lambda_{cl} + E_I^T \beta`,
:math:`\beta = -F_{IJ}^{-T} \sigma_{cl,J}`, makes :math:`\sigma_J = 0` and
satisfies the adjoint equation above with :math:`\mu_b = -s_b \dot\beta_b`
(substitute :math:`\partial f_{cl}/\partial x`, :mod:`lagbang.bounded.flow`).

**Checks.** Stationarity (the KKT residual), the sign of every
:math:`\sigma_j` on bang arcs (normalised by its scale), :math:`\mu_b \ge 0`
(:math:`s_b \beta_b` non-increasing on every held arc), :math:`\sigma_j = 0`
where ``j`` coasts (a singular arc: its control is interior), :math:`\eta \ge 0`
at every junction, :math:`H \equiv 0`, the holding controls strictly inside
their bounds, the bounds respected on bang arcs, the target reached, and no
switching function near zero over a stretch of a bang arc is *reported*: there
the minimum principle leaves the control free (a joint that does not limit
:math:`t_f`), so the schedule is one extremal of many (the search keeps the
fewest switches). These are
necessary conditions: a certified schedule is an extremal, a candidate for a
local minimum of :math:`t_f`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._budget import checked
from .._validation import as_vector
from ..schedule import COAST, Schedule
from ..simulate import Arcs
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem
from .bounds import StateBounds
from .flow import ArcField, arc_fields, simulate_bounded

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class BoundedCertificate:
    """Outcome of :func:`certify_bounded`.

    Attributes
    ----------
    ok : bool
        Every check passed.
    message : str
    failed_checks : tuple of str
    multipliers : ndarray, shape (n,)
        :math:`\\nu = \\lambda(t_f)`.
    junction_multipliers : ndarray, shape (J,)
    stationarity : float
        :math:`\\|[J; J_g]^T [\\nu; \\nu_g] - b\\|_\\infty`.
    sign_violation : ndarray, shape (m,)
        Worst normalised :math:`\\sigma_j` of the wrong sign on bang arcs.
    multiplier_violation : float
        Worst normalised decrease of :math:`\\mu`'s integral (negative :math:`\\mu`).
    coast_violation : float
        Largest normalised :math:`|\\sigma_j|` where control ``j`` coasts (it must vanish
        there: the control is interior).
    jump_violation : float
        Worst negative junction jump :math:`\\eta` (normalised).
    hamiltonian_deviation : float
    holding_margin : float
        Smallest distance of a holding control to its bounds, relative to the range
        (0 where a held arc ends because its control reaches a bound).
    singular_controls : tuple of int
        Controls whose :math:`\\sigma_j` vanishes over a stretch of a bang arc: the
        conditions hold for any control there (it does not limit :math:`t_f`); not
        a failure, but the schedule is then one extremal of many.
    times, states, costates, controls, switching_functions : ndarray
        Samples: (N,), (N, n), (N, n), (N, m), (N, m).
    terminal_error : ndarray, shape (n,), or None
    """

    ok: bool
    message: str
    failed_checks: tuple[str, ...]
    multipliers: Vector
    junction_multipliers: Vector
    stationarity: float
    sign_violation: Vector
    multiplier_violation: float
    coast_violation: float
    jump_violation: float
    hamiltonian_deviation: float
    holding_margin: float
    singular_controls: tuple[int, ...]
    times: Vector
    states: Matrix
    costates: Matrix
    controls: Matrix
    switching_functions: Matrix
    terminal_error: Vector | None

    @property
    def worst_violation(self) -> float:
        """The largest normalised violation of a sign, multiplier or coast condition."""
        return max(
            float(self.sign_violation.max(initial=0.0)),
            self.multiplier_violation,
            self.coast_violation,
            self.jump_violation,
        )


def certify_bounded(
    system: ControlAffineSystem,
    bounds: StateBounds,
    x0: ArrayLike,
    schedule: Schedule,
    *,
    target: ArrayLike | None = None,
    samples: int = 64,
    tol: float = 1e-6,
    target_tol: float = 1e-6,
    singular_duration: float | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> BoundedCertificate:
    """Check ``schedule`` against the conditions of the module docstring.

    Parameters
    ----------
    samples
        Equal sub-intervals per arc at which costate and switching functions are sampled.
    tol
        Bound on every normalised violation (dimensionless) and on :math:`|H|`.
    target_tol
        Bound on the terminal error (max norm, state units).
    singular_duration
        A bang arc's :math:`|\\sigma_j|/` scale below ``tol`` for longer than
        this [s] (default 1 % of :math:`t_f`) is a possibly singular stretch.
    """
    x = as_vector(x0, "x0", system.n_states)
    arcs = Arcs.of(schedule)
    fields = arc_fields(system, bounds, arcs)
    sim = simulate_bounded(system, bounds, x, arcs, True, rtol, atol, fields)
    assert sim.jacobian is not None and sim.junction_jacobian is not None
    A = np.vstack([sim.jacobian, sim.junction_jacobian])
    rhs = np.zeros(A.shape[1])
    rhs[-1] = -1.0
    multipliers: Vector = np.asarray(np.linalg.lstsq(A.T, rhs, rcond=None)[0], dtype=float)
    stationarity = float(abs(A.T @ multipliers - rhs).max())
    n = system.n_states
    nu, nu_g = multipliers[:n], multipliers[n:]
    jump_at = {e.node: np.zeros(n) for e in sim.junctions}
    for e, value in zip(sim.junctions, nu_g):
        jump_at[e.node][bounds.states[e.bound]] += value
    # backwards: the closed-loop adjoint at the end of every arc, then along it
    K = len(fields)
    end_costate = np.empty((K, n))
    lam = nu.copy()
    assert sim.transitions is not None
    for k in range(K - 1, -1, -1):
        end_costate[k] = lam
        lam = sim.transitions[k].T @ lam
        lam = lam + jump_at.get(k, 0.0)
    t_all, x_all, l_all, u_all, s_all, arc_of = [], [], [], [], [], []
    pmp_start, pmp_end = np.empty((K, n)), np.empty((K, n))
    multiplier_violation = 0.0
    holding_margin = np.inf
    for k, field in enumerate(fields):
        start, end = arcs.nodes[k], arcs.nodes[k + 1]
        duration = end - start
        if duration <= 0.0:
            pmp_start[k] = pmp_end[k] = end_costate[k]
            continue
        local, states, phis = _sample_arc(field, sim.node_states[k], duration, samples, rtol, atol)
        # lambda_cl(t) = Phi(t, t_k)^{-T} Phi_k^T lambda_cl(t_{k+1}^-)
        end_lam = sim.transitions[k].T @ end_costate[k]
        costates = np.linalg.solve(np.transpose(phis, (0, 2, 1)), end_lam[None, :, None])[..., 0]
        F = system.input_matrices(states)
        controls = np.array([field.control(s, f) for s, f in zip(states, F)])
        bound = np.abs(arcs.signs[k, field.held]) == 2  # held at a bound, not coasting
        if bound.any():
            held, rows = field.held[bound], field.rows[bound]
            sigma_cl = np.einsum("kn,knj->kj", costates, F[:, :, held])
            FIJ = F[:, rows][:, :, held]
            beta = -np.linalg.solve(np.transpose(FIJ, (0, 2, 1)), sigma_cl[..., None])[..., 0]
            costates = costates.copy()
            costates[:, rows] += beta
            signs = np.sign(arcs.signs[k, held])
            beta_scale = max(float(abs(beta).max()), 1e-300)
            rise = np.diff(signs * beta, axis=0) / beta_scale  # mu >= 0: s beta non-increasing
            multiplier_violation = max(multiplier_violation, float(rise.max(initial=0.0)))
        if field.held.size:
            held_u = controls[:, field.held]
            lo, hi = system.lower[field.held], system.upper[field.held]
            margin = np.minimum(held_u - lo, hi - held_u) / (hi - lo)
            holding_margin = min(holding_margin, float(margin.min()))
        pmp_start[k], pmp_end[k] = costates[0], costates[-1]
        t_all.append(start + local)
        x_all.append(states)
        l_all.append(costates)
        u_all.append(controls)
        s_all.append(np.einsum("kn,knm->km", costates, F))
        arc_of.append(np.full(local.size, k))
    times = np.concatenate(t_all)
    states = np.concatenate(x_all)
    costates = np.concatenate(l_all)
    controls = np.concatenate(u_all)
    sigma = np.concatenate(s_all)
    arc_index = np.concatenate(arc_of)
    kinds = arcs.signs[arc_index]
    velocity = np.array(
        [fields[k].system.dynamics(s, u) for k, s, u in zip(arc_index, states, controls)]
    )
    hamiltonian = 1.0 + np.einsum("kn,kn->k", costates, velocity)
    h_dev = float(abs(hamiltonian).max())
    bang = np.abs(kinds) == 1
    scale = np.where(bang, abs(sigma), 0.0).max(axis=0)
    scale = np.where(scale > 0.0, scale, 1.0)
    wrong = np.where(bang, np.sign(kinds) * sigma / scale, -np.inf)
    sign_violation = np.maximum(wrong.max(axis=0), 0.0)
    # a coasting control is interior: its switching function must vanish (a singular arc)
    coast_violation = float(np.where(kinds == COAST, abs(sigma) / scale, 0.0).max(initial=0.0))
    # junction jumps: lambda(t-) - lambda(t+) = eta s e_i with eta >= 0 along the bounds
    # entered or left there, and no jump in any other component
    jump_violation = 0.0
    lam_scale = max(float(abs(costates).max()), 1e-300)
    for k in range(1, K):
        jump = (pmp_end[k - 1] - pmp_start[k]) / lam_scale
        free = np.ones(n, dtype=bool)
        for b in range(bounds.size):
            j, i = int(bounds.controls[b]), int(bounds.states[b])
            held = [arcs.signs[k - 1, j], arcs.signs[k, j]]
            if max(abs(held[0]), abs(held[1])) == 2:
                s = int(np.sign(held[0] if abs(held[0]) == 2 else held[1]))
                jump_violation = max(jump_violation, float(-s * jump[i]))
                free[i] = False
        jump_violation = max(jump_violation, float(abs(jump[free]).max(initial=0.0)))
    # bounds respected on bang arcs
    excess: float = 0.0
    for b in range(bounds.size):
        j, i = int(bounds.controls[b]), int(bounds.states[b])
        free = np.abs(kinds[:, j]) != 2
        if free.any():
            over = abs(states[free, i]) / bounds.limits[b] - 1.0
            excess = max(excess, float(np.max(over)))
    duration = 0.01 * schedule.final_time if singular_duration is None else singular_duration
    singular = _singular(times, np.where(bang, abs(sigma) / scale, np.inf), tol, duration)
    error = None if target is None else sim.terminal_state - as_vector(target, "target", n)
    checks = {
        "stationarity": stationarity > tol,
        "sign": bool((sign_violation > tol).any()),
        "state_multiplier": multiplier_violation > tol,
        "coast": coast_violation > tol,
        "junction_jump": jump_violation > tol,
        "hamiltonian": h_dev > tol,
        "holding_control": bool(holding_margin < -tol),
        "state_bound": excess > tol,
        "target": error is not None and float(abs(error).max()) > target_tol,
    }
    failed = tuple(name for name, bad in checks.items() if bad)
    message = _message(failed, stationarity, sign_violation, h_dev, excess)
    if singular:
        names = ", ".join(system.control_names[j] for j in singular)
        message += (
            f"; {names}: switching function near zero over a stretch of a bang arc, where "
            "the minimum principle leaves the control free (it does not limit t_f: many "
            "motions are extremal; this one keeps the fewest switches)"
        )
    return BoundedCertificate(
        ok=not failed,
        message=message,
        failed_checks=failed,
        multipliers=nu,
        junction_multipliers=nu_g,
        stationarity=stationarity,
        sign_violation=sign_violation,
        multiplier_violation=multiplier_violation,
        coast_violation=coast_violation,
        jump_violation=jump_violation,
        hamiltonian_deviation=h_dev,
        holding_margin=float(holding_margin),
        singular_controls=tuple(singular),
        times=times,
        states=states,
        costates=costates,
        controls=controls,
        switching_functions=sigma,
        terminal_error=error,
    )


def _sample_arc(
    field: ArcField, x: Vector, duration: float, samples: int, rtol: float, atol: float
) -> tuple[Vector, Matrix, NDArray[np.float64]]:
    """Times (samples + 1,), states and transition matrices along one arc (compiled
    when the system holds the arc's controls itself)."""
    if field.compiled is not None or not field.held.size:
        u = field.base if field.compiled is None else field.compiled
        return field.system.sample_arc(x, u, duration, samples, rtol, atol)
    n = x.size
    local = np.linspace(0.0, duration, samples + 1)
    y0 = np.concatenate([x, np.eye(n).ravel()])
    sol = solve_ivp(
        checked(field.rhs(True)), (0.0, duration), y0, "DOP853", t_eval=local, rtol=rtol, atol=atol
    )
    y = sol.y.T
    return local, y[:, :n], y[:, n:].reshape(-1, n, n)


def _singular(times: Vector, normalised: Matrix, tol: float, duration: float) -> list[int]:
    """Controls whose normalised :math:`|\\sigma_j|` stays below ``tol`` on a bang arc
    for longer than ``duration`` [s]."""
    out = []
    for j in range(normalised.shape[1]):
        small = normalised[:, j] < tol
        run_start = None
        for t, flag in zip(times, small):
            if flag and run_start is None:
                run_start = t
            elif not flag:
                run_start = None
            if run_start is not None and t - run_start > duration:
                out.append(j)
                break
    return out


def _message(
    failed: tuple[str, ...],
    stationarity: float,
    sign_violation: Vector,
    h_dev: float,
    excess: float,
) -> str:
    if not failed:
        return (
            "ok: the schedule satisfies the minimum principle with state constraints "
            f"(stationarity {stationarity:.2e}, worst sign violation "
            f"{float(sign_violation.max()):.2e}, |H| <= {h_dev:.2e}, multipliers of the "
            "bounds >= 0): an extremal, a candidate for minimum time (necessary, not sufficient)"
        )
    parts = []
    if "state_bound" in failed:
        parts.append(f"a bang arc exceeds a state bound by {excess:.2e} (relative)")
    others = [name for name in failed if name != "state_bound"]
    if others:
        parts.append("failed " + ", ".join(others))
    return "not certified: " + "; ".join(parts)
