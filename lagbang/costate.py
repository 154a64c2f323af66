r"""The costate, switching functions and Hamiltonian sampled along a bang-bang trajectory.

For the minimum-time problem the Hamiltonian is (eq. 2.2)

.. math:: H = 1 + \lambda^T (G(x) + F(x) u),

the costate obeys :math:`\dot\lambda = -(\partial \dot x/\partial x)^T \lambda`
(eq. 2.4.c) and the switching function of control ``j`` is
:math:`\sigma_j = \lambda^T F_j(x)` (the sum of eqs. 2.9-2.10). With the
terminal value :math:`\lambda(t_f) = \nu` the costate is
:math:`\lambda(t) = \Phi(t_f, t)^T \nu`. We sample it without integrating the
adjoint equation: every arc is cut into equal sub-intervals, the state and the
sub-interval's transition matrix :math:`\Phi_k` come from one
:meth:`~lagbang.ControlAffineSystem.propagate` call each, and the costate is
accumulated backwards, :math:`\lambda_k = \Phi_k^T \lambda_{k+1}`. The forward
pass does not depend on :math:`\nu`, so one :class:`SampledTrajectory` serves
any number of multipliers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .exceptions import InvalidInputError
from .simulate import Simulation
from .system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class SampledTrajectory:
    """States and sub-interval transition matrices at dense samples of every arc.

    Every arc of positive length contributes ``samples + 1`` samples, both of
    its ends included, so each interior node appears twice: as the end of one
    arc and as the start of the next (with that arc's control). Zero-length
    arcs (coincident switches of different controls) contribute none.

    Attributes
    ----------
    times : ndarray, shape (N,)
        Sample times [s], non-decreasing, from 0 to :math:`t_f`.
    states : ndarray, shape (N, n)
        :math:`x(t_k)`.
    controls : ndarray, shape (N, m)
        The control of the sample's arc (:class:`lagbang.simulate.Arcs`).
    steps : ndarray, shape (N - 1, n, n)
        :math:`\\Phi(t_{k+1}, t_k)`; the identity between the two samples of a node.
    """

    times: Vector
    states: Matrix
    controls: Matrix
    steps: NDArray[np.float64]

    def costates(self, terminal: Vector) -> Matrix:
        r"""Costate :math:`\lambda(t_k) = \Phi(t_f, t_k)^T \nu` at every sample, shape (N, n).

        Parameters
        ----------
        terminal : ndarray, shape (n,)
            :math:`\nu = \lambda(t_f)`.
        """
        out = np.empty_like(self.states)
        out[-1] = terminal
        for k in range(self.times.size - 2, -1, -1):
            out[k] = self.steps[k].T @ out[k + 1]
        return out


def sample_trajectory(
    system: ControlAffineSystem,
    simulation: Simulation,
    samples: int,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> SampledTrajectory:
    """Sample the trajectory of ``simulation`` with ``samples`` equal sub-intervals per arc.

    Each arc starts from the simulation's node state, so samples are as
    accurate as :func:`lagbang.simulate` itself.

    Parameters
    ----------
    system
        The system that was simulated.
    simulation
        Output of :func:`lagbang.simulate` for the schedule.
    samples
        Sub-intervals per arc, ``>= 1``.
    rtol, atol
        Integrator tolerances (DOP853); linear systems are propagated exactly.
    """
    if samples < 1:
        raise InvalidInputError("samples", f"need at least 1 sub-interval per arc, got {samples}")
    arcs = simulation.arcs
    controls = system.control(arcs.signs)
    n = system.n_states
    times: list[Vector] = []
    arc_of: list[NDArray[np.int64]] = []
    states: list[Matrix] = []
    steps: list[NDArray[np.float64]] = []
    for k in range(arcs.nodes.size - 1):
        start, end = arcs.nodes[k], arcs.nodes[k + 1]
        if end <= start:
            continue
        dt = (end - start) / samples
        x = simulation.node_states[k]
        arc_states = np.empty((samples + 1, n))
        arc_steps = np.empty((samples, n, n))
        arc_states[0] = x
        for i in range(samples):
            x, phi = system.propagate(x, controls[k], dt, True, rtol, atol)
            arc_states[i + 1] = x
            arc_steps[i] = phi
        if steps:
            steps.append(np.eye(n)[None])  # the node's two samples
        times.append(np.linspace(start, end, samples + 1))
        arc_of.append(np.full(samples + 1, k, dtype=np.int64))
        states.append(arc_states)
        steps.append(arc_steps)
    return SampledTrajectory(
        times=np.concatenate(times),
        states=np.concatenate(states),
        controls=controls[np.concatenate(arc_of)],
        steps=np.concatenate(steps),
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
