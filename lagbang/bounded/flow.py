r"""Arcs that hold state bounds: the closed-loop field and its sensitivities.

On an arc, control ``j`` is at a bound (kind +-1), holds bound ``b`` (kind
+-2) or coasts (kind 3: holds its component at the value it has, with no
junction condition): with ``I`` the held components and ``J`` their controls,

.. math::

    u_J(x) = -F_{IJ}(x)^{-1} \big(G_I(x) + F_{IA}(x) u_A\big), \qquad
    f(x) = G(x) + F(x) u(x),

so that :math:`\dot x_I = 0`: a bound holds exactly on the arc once it holds
at its entry. For a robot, ``F = [0; M^{-1}]`` and this is the partitioned
solve of :math:`M \ddot q + h = \tau` with :math:`\ddot q_B = 0`. The
closed-loop Jacobian follows from differentiating :math:`\dot x_I = 0`:

.. math::

    \frac{\partial f}{\partial x} = \Big(I - F_J F_{IJ}^{-1} E_I\Big) A_0, \qquad
    A_0 = \frac{\partial G}{\partial x} + \sum_k u_k \frac{\partial F_k}{\partial x},

with :math:`A_0` the system's own analytic state Jacobian at the frozen
control (Pinocchio's ABA derivatives for a robot) and :math:`E_I` the rows
``I``. The terminal sensitivities keep the jump rule's form, with the
controls on both sides of an event evaluated at its state:
:math:`\partial X(t_f)/\partial t_i = \Phi(t_f, t_i) F(x_i) (u^-(x_i) - u^+(x_i))`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from ..exceptions import InvalidScheduleError
from ..simulate import Arcs
from ..system import ControlAffineSystem
from .bounds import StateBounds

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class Junction:
    """An equality condition of the switching-time problem at node ``node``.

    ``exit`` False: the control of bound ``bound`` enters it there,
    :math:`x_i(t) - s c_i = 0`. ``exit`` True: it leaves the bound onto the
    bang arc of the same sign (the holding control has reached that bound, it
    saturates): the exit is tangential, :math:`f_i(x(t)) = 0` on the arc after.
    """

    node: int
    bound: int
    sign: int
    exit: bool = False


class ArcField:
    """The closed-loop vector field of one arc (its kinds per control).

    Parameters
    ----------
    system, bounds
        The system and its state bounds.
    kinds : ndarray of int, shape (m,)
        The kind of every control on the arc.
    """

    def __init__(self, system: ControlAffineSystem, bounds: StateBounds, kinds: NDArray[np.int64]):
        self.system = system
        held = np.flatnonzero(np.abs(kinds) >= 2)  # holding a bound, or coasting
        self.held = held
        index = [bounds.of_control(int(j)) for j in held]
        if -1 in index:
            raise InvalidScheduleError(
                "kinds",
                f"control {held[index.index(-1)]} holds or coasts, but no state bound names "
                "it; add one (an infinite limit lets it coast)",
            )
        self.rows = np.array([bounds.states[b] for b in index], dtype=int)
        base = system.control(np.sign(kinds))
        base[held] = 0.0
        self.base = base
        #: the compiled flow's form of the arc, NaN at the held controls, when it holds
        #: them itself (:meth:`lagbang.Robot.holds_velocities`); else None
        self.compiled: Vector | None = None
        holds = getattr(system, "holds_velocities", None)
        if held.size and holds is not None and holds(held, self.rows):
            self.compiled = base.copy()
            self.compiled[held] = np.nan

    def control(self, x: Vector, F: Matrix | None = None) -> Vector:
        """The arc's control at ``x``, shape (m,): the bounds, and the holding values."""
        if not self.held.size:
            return self.base
        if F is None:
            F = self.system.input_matrix(x)
        u = self.base.copy()
        f0 = self.system.dynamics(x, u)
        u[self.held] = -np.linalg.solve(F[np.ix_(self.rows, self.held)], f0[self.rows])
        return u

    def control_and_jacobian(self, x: Vector) -> tuple[Vector, Matrix]:
        r"""The arc's control at ``x`` (m,) and the gradient of its holding values
        :math:`\partial u_J/\partial x = -F_{IJ}^{-1} A_{0,I}` (len(held), n)."""
        if not self.held.size:
            return self.base, np.empty((0, x.size))
        _, u, _, _, du = self._linearised(x)
        return u, du

    def velocity(self, x: Vector) -> Vector:
        r""":math:`f(x)`, shape (n,)."""
        return self.system.dynamics(x, self.control(x))

    def velocity_and_jacobian(self, x: Vector) -> tuple[Vector, Matrix]:
        r""":math:`f(x)` (n,) and its Jacobian (n, n),
        :math:`A_0 + F_J\,\partial u_J/\partial x`."""
        if not self.held.size:
            return self.system.dynamics_and_jacobian(x, self.base)
        F, _, f, A0, du = self._linearised(x)
        return f, A0 + F[:, self.held] @ du

    def _linearised(self, x: Vector) -> tuple[Matrix, Vector, Vector, Matrix, Matrix]:
        """F (n, m), the control u (m,), f (n,), the frozen-control Jacobian A0 (n, n) and
        du_J/dx (len(held), n) at ``x``, one system linearisation for all of them."""
        F = self.system.input_matrix(x)
        u = self.control(x, F)
        f, A0 = self.system.dynamics_and_jacobian(x, u)
        du = -np.linalg.solve(F[np.ix_(self.rows, self.held)], A0[self.rows])
        return F, u, f, A0, du

    def propagate(
        self, x: Vector, duration: float, transition: bool, rtol: float, atol: float
    ) -> tuple[Vector, Matrix | None]:
        """The arc from ``x`` for ``duration`` [s]; with ``transition`` its :math:`\\Phi`."""
        if not self.held.size:
            return self.system.propagate(x, self.base, duration, transition, rtol, atol)
        if self.compiled is not None:
            return self.system.propagate(x, self.compiled, duration, transition, rtol, atol)
        n = self.system.n_states
        if duration <= 0.0:
            return x.copy(), (np.eye(n) if transition else None)
        y0 = np.concatenate([x, np.eye(n).ravel()]) if transition else np.array(x, dtype=float)
        y = self.system._integrate(self.rhs(transition), y0, duration, rtol, atol)
        return (y[:n], y[n:].reshape(n, n)) if transition else (y, None)

    def rhs(self, transition: bool) -> Callable[[float, Vector], Vector]:
        r"""Right-hand side ``f(t, y)`` of the state, or of state and :math:`\Phi` stacked."""
        n = self.system.n_states
        if not transition:
            return lambda _t, y: self.velocity(y)

        def rhs(_t: float, y: Vector) -> Vector:
            f, jac = self.velocity_and_jacobian(y[:n])
            out = np.empty_like(y)
            out[:n] = f
            out[n:] = (jac @ y[n:].reshape(n, n)).ravel()
            return out

        return rhs


@dataclass(frozen=True)
class BoundedSimulation:
    """Result of :func:`simulate_bounded`.

    Attributes
    ----------
    terminal_state : ndarray, shape (n,)
    node_states : ndarray, shape (K + 1, n)
    arcs : Arcs
    junctions : tuple of Junction
    junction_error : ndarray, shape (J,)
        :math:`x_i(t_e) - s c_i` at each junction.
    jacobian : ndarray, shape (n, p), or None
        :math:`\\partial X(t_f)/\\partial T`, columns in the order of T.
    junction_jacobian : ndarray, shape (J, p), or None
        The gradient of each junction error with respect to T.
    transitions : ndarray, shape (K, n, n), or None
    drives : ndarray, shape (S, n), or None
        The jump of the velocity at every switch, :math:`F(x_k)(u_{k-1} - u_k)(x_k)`.
    fields : list of ArcField
        The field of every arc.
    """

    terminal_state: Vector
    node_states: Matrix
    arcs: Arcs
    junctions: tuple[Junction, ...]
    junction_error: Vector
    jacobian: Matrix | None
    junction_jacobian: Matrix | None
    transitions: NDArray[np.float64] | None
    drives: Matrix | None
    fields: list[ArcField]


def junctions(arcs: Arcs, bounds: StateBounds) -> tuple[Junction, ...]:
    """The entries into held bounds after t = 0 and the saturating exits, in node order."""
    out = []
    for k in range(1, arcs.signs.shape[0]):
        before, after = arcs.signs[k - 1], arcs.signs[k]
        for j in np.flatnonzero((np.abs(after) == 2) & (after != before)):
            out.append(Junction(k, bounds.of_control(int(j)), int(np.sign(after[j]))))
        for j in np.flatnonzero((np.abs(before) == 2) & (after == np.sign(before))):
            out.append(Junction(k, bounds.of_control(int(j)), int(after[j]), exit=True))
    return tuple(out)


def junction_condition(
    bounds: StateBounds, junction: Junction, x: Vector, after: ArcField
) -> tuple[float, Vector]:
    """The junction's residual at its state ``x`` and its gradient with respect to ``x``."""
    i = int(bounds.states[junction.bound])
    if not junction.exit:
        gradient = np.zeros(x.size)
        gradient[i] = 1.0
        return float(x[i] - junction.sign * bounds.limits[junction.bound]), gradient
    f, jac = after.velocity_and_jacobian(x)
    return float(f[i]), jac[i]


def arc_fields(system: ControlAffineSystem, bounds: StateBounds, arcs: Arcs) -> list[ArcField]:
    """One :class:`ArcField` per arc."""
    return [ArcField(system, bounds, kinds) for kinds in arcs.signs]


def simulate_bounded(
    system: ControlAffineSystem,
    bounds: StateBounds,
    x0: Vector,
    arcs: Arcs,
    sensitivities: bool,
    rtol: float,
    atol: float,
    fields: list[ArcField] | None = None,
) -> BoundedSimulation:
    """Integrate ``arcs`` (kinds per control, :attr:`Arcs.signs`) from ``x0``.

    Returns
    -------
    BoundedSimulation
        With the terminal and junction Jacobians when ``sensitivities``.

    Raises
    ------
    FloatingPointError
        When an arc's integration fails or its sensitivities overflow.
    """
    if fields is None:
        fields = arc_fields(system, bounds, arcs)
    K, n = arcs.signs.shape[0], system.n_states
    durations = arcs.nodes[1:] - arcs.nodes[:-1]
    phis: NDArray[np.float64] | None
    if all(f.compiled is not None or not f.held.size for f in fields):
        # every arc in one compiled call (held joints as NaN torques)
        controls = np.array([f.base if f.compiled is None else f.compiled for f in fields])
        nodes, phis = system.propagate_arcs(x0, controls, durations, sensitivities, rtol, atol)
    else:
        nodes = np.empty((K + 1, n))
        nodes[0] = x0
        phis = np.empty((K, n, n)) if sensitivities else None
        for k, field in enumerate(fields):
            nodes[k + 1], phi = field.propagate(nodes[k], durations[k], sensitivities, rtol, atol)
            if phis is not None:
                phis[k] = phi
    found = junctions(arcs, bounds)
    conditions = [junction_condition(bounds, e, nodes[e.node], fields[e.node]) for e in found]
    error = np.array([value for value, _ in conditions])
    if phis is None:
        return BoundedSimulation(
            nodes[-1], nodes, arcs, found, error, None, None, None, None, fields
        )
    drives = np.empty((arcs.switch_node.size, n))
    for s, k in enumerate(arcs.switch_node):
        F = system.input_matrix(nodes[k])
        drives[s] = F @ (fields[k - 1].control(nodes[k], F) - fields[k].control(nodes[k], F))
    sim = BoundedSimulation(nodes[-1], nodes, arcs, found, error, None, None, phis, drives, fields)
    with np.errstate(over="ignore", invalid="ignore"):  # checked below
        jac = state_rows(sim, K, np.eye(n))
        rows = [
            state_rows(sim, e.node, gradient[None, :])
            for e, (_, gradient) in zip(found, conditions)
        ]
    jjac = np.vstack(rows) if rows else np.zeros((0, jac.shape[1]))
    if not (np.isfinite(jac).all() and np.isfinite(jjac).all()):
        raise FloatingPointError(
            "the terminal Jacobian overflows: the trajectory diverges so fast that its "
            "sensitivities leave floating point; shorten t_f or change the switches"
        )
    return replace(sim, jacobian=jac, junction_jacobian=jjac)


def state_rows(sim: BoundedSimulation, node: int, W: Matrix) -> Matrix:
    r""":math:`W\,\partial x(t_e)/\partial T`, shape (r, p), for rows ``W`` (r, n) in the
    state at node ``e`` of ``sim`` (simulated with sensitivities).

    The jump at every earlier switch node ``k`` reaches it as
    :math:`W \Phi(t_e, t_k)` times the jump; the event at node ``e`` itself moves
    it by :math:`W f_{e-1}(x_e)`, and so does :math:`t_f` when ``e`` is the last node.
    """
    assert sim.transitions is not None and sim.drives is not None
    phis, arcs = sim.transitions, sim.arcs
    out = np.zeros((W.shape[0], arcs.switch_node.size + 1))
    if node == 0:
        return out
    before = W @ sim.fields[node - 1].velocity(sim.node_states[node])
    reached = {}
    rows = W
    for k in range(node - 1, 0, -1):  # W Phi(t_e, t_k)
        rows = rows @ phis[k]
        reached[k] = rows
    for s, k in enumerate(arcs.switch_node):
        if k < node:
            out[:, s] = reached[k] @ sim.drives[s]
        elif k == node:
            out[:, s] = before
    if node == phis.shape[0]:
        out[:, -1] = before
    return out
