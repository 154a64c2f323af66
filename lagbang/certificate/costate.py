r"""The costate, switching functions and Hamiltonian sampled along a bang-bang trajectory.

For the minimum-time problem the Hamiltonian is (eq. 2.2)

.. math:: H = 1 + \lambda^T (G(x) + F(x) u),

the costate obeys :math:`\dot\lambda = -(\partial \dot x/\partial x)^T \lambda`
(eq. 2.4.c) and the switching function of control ``j`` is
:math:`\sigma_j = \lambda^T F_j(x)` (the sum of eqs. 2.9-2.10). With the
terminal value :math:`\lambda(t_f) = \nu` the costate is
:math:`\lambda(t) = \Phi(t_f, t)^T \nu`. We sample it without integrating the
adjoint equation: one forward pass per arc integrates the state and the
transition matrix from the arc's start, :math:`C_k = \Phi(t_k, t_a)`, and
records them at the ends of ``samples`` equal sub-intervals of the arc (from
DOP853's dense output; linear systems by exact exponentials). The
costate at the arc's start follows from the arcs' transition matrices,
:math:`\lambda_a = \Phi(t_{a+1}, t_a)^T \lambda_{a+1}`, and inside the arc
:math:`\lambda(t_k) = C_k^{-T} \lambda_a`. The same pass gives the node
states and arc transitions that :func:`lagbang.simulate` would (so the
certificate integrates the trajectory once), and it does not depend on
:math:`\nu`, so one :class:`SampledTrajectory` serves any number of multipliers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InvalidInputError, NumericalError
from ..schedule import Schedule
from ..simulate import Arcs, Simulation, integrate_arcs
from ..system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class SampledTrajectory:
    r"""States and transition matrices at dense samples of every arc, from one pass.

    Every arc of positive length contributes its samples, both of its ends
    included, so each interior node appears twice: as the end of one arc and
    as the start of the next (with that arc's control). Zero-length arcs
    (coincident switches of different controls) contribute none.

    Attributes
    ----------
    times : ndarray, shape (N,)
        Sample times [s], non-decreasing, from 0 to :math:`t_f`.
    states : ndarray, shape (N, n)
        :math:`x(t_k)`.
    controls : ndarray, shape (N, m)
        The control of the sample's arc (:class:`lagbang.simulate.Arcs`).
    arc : ndarray of int, shape (N,)
        The arc of each sample.
    from_arc_start : ndarray, shape (N, n, n)
        :math:`\Phi(t_k, t_a)` from the start :math:`t_a` of the sample's arc.
    simulation : Simulation
        Terminal state, terminal Jacobian, node states and arc transitions of
        the same pass (what :func:`lagbang.simulate` returns with sensitivities).
    """

    times: Vector
    states: Matrix
    controls: Matrix
    arc: NDArray[np.int64]
    from_arc_start: NDArray[np.float64]
    simulation: Simulation

    def costates(self, terminal: Vector) -> Matrix:
        r"""Costate :math:`\lambda(t_k) = \Phi(t_f, t_k)^T \nu` at every sample, shape (N, n).

        Parameters
        ----------
        terminal : ndarray, shape (n,)
            :math:`\nu = \lambda(t_f)`.
        """
        transitions = self.simulation.transitions
        assert transitions is not None  # sample_trajectory always fills them
        at_node = np.empty((transitions.shape[0] + 1, terminal.size))
        at_node[-1] = terminal
        for k in range(transitions.shape[0] - 1, -1, -1):
            at_node[k] = transitions[k].T @ at_node[k + 1]
        start = at_node[self.arc][:, :, None]
        try:
            costates = np.linalg.solve(self.from_arc_start.transpose(0, 2, 1), start)[:, :, 0]
        except np.linalg.LinAlgError as exc:
            raise NumericalError(
                "the state-transition matrices along the trajectory are singular to working "
                "precision, so the costate is undefined: the system is too badly scaled "
                "(rescale its states or its time unit so that the entries of its Jacobian "
                "are of moderate size)"
            ) from exc
        return cast(Matrix, costates)  # numpy's stubs type solve() as floating[Any]


def sample_trajectory(
    system: ControlAffineSystem,
    x0: Vector,
    schedule: Schedule,
    samples: int,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> SampledTrajectory:
    """Integrate ``schedule`` from ``x0`` once, sampling ``samples`` sub-intervals per arc.

    Parameters
    ----------
    system
        The controlled system.
    x0 : ndarray, shape (n,)
        Initial state.
    schedule
        The bang-bang schedule.
    samples
        Equal sub-intervals per arc, ``>= 1``
        (:meth:`lagbang.ControlAffineSystem.sample_arc`).
    rtol, atol
        Integrator tolerances (DOP853); linear systems are propagated exactly.
    """
    if samples < 1:
        raise InvalidInputError("samples", f"need at least 1 sub-interval per arc, got {samples}")
    arcs = Arcs.of(schedule)
    n = system.n_states
    times: list[Vector] = []
    arc_of: list[NDArray[np.int64]] = []
    states: list[Matrix] = []
    from_start: list[NDArray[np.float64]] = []

    def sampled_arc(k: int, x: Vector, u: Vector, duration: float) -> tuple[Vector, Matrix]:
        if duration <= 0.0:  # coincident switches: no samples
            return x.copy(), np.eye(n)
        t, arc_states, phi = system.sample_arc(x, u, duration, samples, rtol, atol)
        times.append(arcs.nodes[k] + t)
        arc_of.append(np.full(t.size, k, dtype=np.int64))
        states.append(arc_states)
        from_start.append(phi)
        return arc_states[-1], phi[-1]

    simulation = integrate_arcs(system, x0, arcs, sampled_arc)
    arc = np.concatenate(arc_of)
    return SampledTrajectory(
        times=np.concatenate(times),
        states=np.concatenate(states),
        controls=system.control(arcs.signs)[arc],
        arc=arc,
        from_arc_start=np.concatenate(from_start),
        simulation=simulation,
    )


def switching_function_between(
    system: ControlAffineSystem,
    trajectory: SampledTrajectory,
    costate_after: Vector,
    index: int,
    control: int,
    t: float,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> float:
    r""":math:`\sigma_j(t)` for ``t`` between samples ``index`` and ``index + 1`` of one arc.

    Re-propagates the state from sample ``index`` to ``t`` and the transition
    matrix from ``t`` to sample ``index + 1``, then
    :math:`\sigma_j(t) = \lambda_{k+1}^T \Phi(t_{k+1}, t) F_j(x(t))`, so a zero
    of :math:`\sigma_j` can be located to integrator accuracy.

    Parameters
    ----------
    costate_after : ndarray, shape (n,)
        :math:`\lambda` at sample ``index + 1``.
    index
        Sample index ``k``; samples ``k`` and ``k + 1`` must lie on the same arc.
    control
        Control index ``j`` (0-based).
    t
        Time [s] in ``[times[k], times[k + 1]]``.
    """
    u = trajectory.controls[index]
    t0, t1 = trajectory.times[index], trajectory.times[index + 1]
    x, _ = system.propagate(trajectory.states[index], u, t - t0, False, rtol, atol)
    _, phi = system.propagate(x, u, t1 - t, True, rtol, atol)
    assert phi is not None  # transition=True always returns a matrix
    return float(costate_after @ phi @ system.input_matrix(x)[:, control])
