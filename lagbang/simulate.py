r"""Simulation of a bang-bang schedule, with sensitivities to the switch times.

The state is integrated interval by interval between consecutive switch
instants, so no integration step ever straddles a switch. With
``sensitivities=True`` each interval also yields its state-transition matrix
:math:`\Phi_k` (variational equation, the transition-matrix form of eq. 2.15),
and the terminal Jacobian follows from the jump condition of eq. (2.14):

.. math::

    \frac{\partial X(t_f)}{\partial t_i} = \Phi(t_f, t_i)\, F_j(X(t_i))\,(u_j^- - u_j^+),
    \qquad
    \frac{\partial X(t_f)}{\partial t_f} = G(X(t_f)) + F(X(t_f))\, U(t_f^+),

where control ``j`` switches at :math:`t_i` from :math:`u_j^-` to
:math:`u_j^+`. The products :math:`\Phi(t_f, t_k)` are accumulated backwards
from the per-interval matrices. We chose this form over integrating one
sensitivity vector per switch (eq. 2.15 as printed) because it costs one
:math:`n \times n` variational integration per run, whatever the number of
switches, and the same :math:`\Phi` products give the costate of the Pontryagin
certificate. The system assembles the Jacobian
(:meth:`lagbang.ControlAffineSystem.terminal_jacobian`): in numpy, or in one
C++ call for compiled systems.

.. note::
   The thesis prints eq. (2.16) as :math:`\partial X/\partial t_f = -F U`. The
   derivative of the terminal state with respect to the final time is the
   state velocity :math:`G + F U` there; ``tests/test_simulate.py`` checks ours
   against finite differences.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_array, as_vector, positive_number
from .exceptions import InvalidInputError
from .schedule import Schedule
from .system import DEFAULT_ATOL, DEFAULT_RTOL, ControlAffineSystem

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class Arcs:
    """The constant-control arcs of a schedule, in time order.

    Attributes
    ----------
    nodes : ndarray, shape (K + 1,)
        Arc boundaries [s]: 0, every switch time in ascending order, t_f.
        Coincident switches give zero-length arcs.
    signs : ndarray of int, shape (K, m)
        The kind of every control on each arc: bang-bang signs +-1, or +-2 where
        the control holds a state bound (:data:`lagbang.schedule.HOLD_UPPER`).
    switch_node : ndarray of int, shape (sum(ns),)
        For entry ``i`` of the T vector (eq. 3.1), the node at which it switches.
    switch_control : ndarray of int, shape (sum(ns),)
        For entry ``i`` of T, the (0-based) control that switches.
    """

    nodes: Vector
    signs: NDArray[np.int64]
    switch_node: NDArray[np.int64]
    switch_control: NDArray[np.int64]

    @classmethod
    def of(cls, schedule: Schedule) -> Arcs:
        """Split ``schedule`` into arcs."""
        controls = np.repeat(np.arange(schedule.n_controls), schedule.switch_counts)
        return cls.of_vector(schedule.initial, controls, schedule.to_vector(), schedule.kinds)

    @classmethod
    def of_vector(
        cls,
        initial: NDArray[np.int64],
        controls: NDArray[np.int64],
        T: Vector,
        kinds: tuple[NDArray[np.int64], ...] | None = None,
    ) -> Arcs:
        """The arcs of the T vector (eq. 3.1) of a valid schedule, unchecked.

        Parameters
        ----------
        initial : ndarray of int, shape (m,)
            Initial signs.
        controls : ndarray of int, shape (sum(ns),)
            The (0-based) control of each switch entry of ``T``.
        T : ndarray, shape (sum(ns) + 1,)
            Switch times grouped by control (each group ascending), then t_f.
        kinds : tuple of m ndarray of int, optional
            Each control's arc kinds (:attr:`lagbang.Schedule.kinds`); None: bang-bang.
        """
        times = T[:-1]
        order = np.argsort(times, kind="stable")
        nodes = np.empty(T.size + 1)
        nodes[0], nodes[1:-1], nodes[-1] = 0.0, times[order], T[-1]
        # the sign of control j on arc k flips with every switch of j before node k
        flips = np.zeros((T.size, initial.size), dtype=np.int64)
        flips[np.arange(1, T.size), controls[order]] = 1
        counts = np.cumsum(flips, axis=0)
        if kinds is None:
            signs = initial * (1 - 2 * (counts & 1))
        else:
            signs = np.stack([k[counts[:, j]] for j, k in enumerate(kinds)], axis=-1)
        switch_node = np.empty(times.size, dtype=np.int64)
        switch_node[order] = np.arange(1, times.size + 1)
        return cls(nodes, signs, switch_node, controls)


@dataclass(frozen=True)
class Simulation:
    """Result of :func:`simulate`.

    Attributes
    ----------
    terminal_state : ndarray, shape (n,)
        :math:`X(t_f)`.
    jacobian : ndarray, shape (n, sum(ns) + 1), or None
        :math:`\\partial X(t_f)/\\partial T`, columns in the order of the T
        vector (eq. 3.1): switch times of control 1, ..., control m, then t_f.
    arcs : Arcs
        The schedule's arcs.
    node_states : ndarray, shape (K + 1, n)
        The state at every arc boundary.
    transitions : ndarray, shape (K, n, n), or None
        State-transition matrix of each arc.
    """

    terminal_state: Vector
    jacobian: Matrix | None
    arcs: Arcs
    node_states: Matrix
    transitions: NDArray[np.float64] | None


def simulate(
    system: ControlAffineSystem,
    x0: ArrayLike,
    schedule: Schedule,
    sensitivities: bool = False,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> Simulation:
    """Integrate ``system`` from ``x0`` under the bang-bang ``schedule``.

    Parameters
    ----------
    system
        The controlled system.
    x0 : array_like, shape (n,)
        Initial state.
    schedule
        Bang-bang schedule with ``system.n_controls`` controls.
    sensitivities
        Also return the terminal Jacobian with respect to T.
    rtol, atol
        Integrator tolerances (DOP853); linear systems are propagated exactly.

    Returns
    -------
    Simulation
    """
    check_schedule(system, schedule)
    x = as_vector(x0, "x0", system.n_states)
    check_tolerances(rtol, atol)
    system.dynamics(x, system.control(schedule.initial))  # a malformed model fails here, typed
    return simulate_arcs(system, x, Arcs.of(schedule), sensitivities, rtol, atol)


def simulate_arcs(
    system: ControlAffineSystem,
    x0: Vector,
    arcs: Arcs,
    sensitivities: bool,
    rtol: float,
    atol: float,
    controls: Matrix | None = None,
) -> Simulation:
    """:func:`simulate` of arcs already split, without checking the arguments (the
    optimisers' inner loop); ``controls`` (K, m), when given, are
    ``system.control(arcs.signs)``."""
    if controls is None:
        controls = system.control(arcs.signs)
    node_states, transitions = system.propagate_arcs(
        x0, controls, arcs.nodes[1:] - arcs.nodes[:-1], sensitivities, rtol, atol
    )
    return _simulation(system, arcs, controls, node_states, transitions)


#: ``arc_step(k, x, u, duration) -> (x_end, Phi or None)``: integrates arc ``k``.
ArcStep = Callable[[int, Vector, Vector, float], tuple[Vector, Matrix | None]]


def integrate_arcs(
    system: ControlAffineSystem, x0: Vector, arcs: Arcs, arc_step: ArcStep
) -> Simulation:
    """Integrate ``arcs`` in time order from ``x0``, each by ``arc_step``.

    When every arc returns its transition matrix, the terminal Jacobian is
    assembled too (:func:`terminal_jacobian`).
    """
    controls = system.control(arcs.signs)
    node_states = np.empty((arcs.nodes.size, system.n_states))
    node_states[0] = x0
    phis: list[Matrix] = []
    for k in range(arcs.nodes.size - 1):
        duration = arcs.nodes[k + 1] - arcs.nodes[k]
        node_states[k + 1], phi = arc_step(k, node_states[k], controls[k], duration)
        if phi is not None:
            phis.append(phi)
    transitions = np.stack(phis) if len(phis) == arcs.nodes.size - 1 else None
    return _simulation(system, arcs, controls, node_states, transitions)


def _simulation(
    system: ControlAffineSystem,
    arcs: Arcs,
    controls: Matrix,
    node_states: Matrix,
    transitions: NDArray[np.float64] | None,
) -> Simulation:
    """The :class:`Simulation` of integrated arcs (controls (K, m)), with the terminal
    Jacobian when every arc's transition matrix is known."""
    if transitions is None:
        return Simulation(node_states[-1], None, arcs, node_states, None)
    jacobian = terminal_jacobian(system, arcs, node_states, transitions, controls)
    return Simulation(node_states[-1], jacobian, arcs, node_states, transitions)


def check_tolerances(rtol: Any, atol: Any) -> None:
    """Raise :class:`InvalidInputError` unless both integrator tolerances are numbers > 0."""
    positive_number(rtol, "rtol")
    positive_number(atol, "atol")


def check_system(system: Any) -> None:
    """Raise :class:`InvalidInputError` unless ``system`` is a control-affine system."""
    if not isinstance(system, ControlAffineSystem):
        raise InvalidInputError(
            "system",
            "must be a lagbang.ControlAffineSystem (a Robot, a LinearSystem, ...), got "
            f"{type(system).__name__}",
        )


def check_schedule(
    system: ControlAffineSystem, schedule: Schedule, name: str = "schedule", moving: bool = False
) -> None:
    """Raise :class:`InvalidInputError` if ``system`` is not a system (:func:`check_system`),
    or ``schedule`` (the argument ``name``) is not a :class:`Schedule` with
    ``system.n_controls`` controls or, if ``moving``, has :math:`t_f = 0` (the
    solvers and the certificate need a motion)."""
    check_system(system)
    if not isinstance(schedule, Schedule):
        raise InvalidInputError(name, f"must be a lagbang.Schedule, got {type(schedule).__name__}")
    if schedule.n_controls != system.n_controls:
        raise InvalidInputError(
            name,
            f"has {schedule.n_controls} controls but the system has {system.n_controls}",
        )
    if moving and schedule.final_time == 0.0:
        raise InvalidInputError(
            name, "has final_time 0 s (no motion); give a schedule with final_time > 0 s"
        )


def terminal_jacobian(
    system: ControlAffineSystem,
    arcs: Arcs,
    node_states: Matrix,
    transitions: NDArray[np.float64],
    controls: Matrix,
) -> Matrix:
    """Assemble dX(t_f)/dT from per-arc transition matrices (eqs. 2.14-2.16).

    Raises
    ------
    FloatingPointError
        When the products overflow: the trajectory diverges so fast that its
        sensitivities leave floating point (a hopeless trial schedule).
    """
    columns = system.terminal_jacobian(node_states, transitions, controls, arcs.switch_node)
    if not np.isfinite(columns).all():
        raise FloatingPointError(
            "the terminal Jacobian overflows: the trajectory diverges so fast that its "
            "sensitivities leave floating point; shorten t_f or change the switches"
        )
    return columns


def sample_states(
    system: ControlAffineSystem,
    x0: ArrayLike,
    schedule: Schedule,
    times: ArrayLike,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> Matrix:
    """States at the given ``times`` [s] in ``[0, t_f]``, shape ``(len(times), n)``.

    Integrates arc by arc, stopping at every sample time and every switch, so
    samples are as accurate as the terminal state.
    """
    check_schedule(system, schedule)
    x = as_vector(x0, "x0", system.n_states)
    check_tolerances(rtol, atol)
    t = as_array(times, "times").ravel()
    system.dynamics(x, system.control(schedule.initial))  # a malformed model fails here, typed
    if t.size and (not np.all(np.isfinite(t)) or t.min() < 0.0 or t.max() > schedule.final_time):
        raise InvalidInputError(
            "times", f"sample times must be finite and lie in [0, {schedule.final_time}]"
        )
    arcs = Arcs.of(schedule)
    order = np.argsort(t, kind="stable")
    out = np.empty((t.size, system.n_states))
    controls = system.control(arcs.signs)
    now, k, arc_end = 0.0, 0, arcs.nodes[1]
    for idx in order:
        target = t[idx]
        while target > arc_end and k < controls.shape[0] - 1:
            x, _ = system.propagate(x, controls[k], arc_end - now, False, rtol, atol)
            now, k = arc_end, k + 1
            arc_end = arcs.nodes[k + 1]
        x, _ = system.propagate(x, controls[k], target - now, False, rtol, atol)
        now = target
        out[idx] = x
    return out
