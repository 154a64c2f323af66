r"""Path constraints of a held-arc schedule at its events, as inequalities of the SLSQP stage.

The switching-time problem's equalities (target, junctions) say nothing about
the bounds between the held arcs: the minimisation can speed a coasting or bang
arc past its bound, or ask a holding control for more than its limit, and the
search's repairs then chase each other (a coast whose holding torque saturates
comes back after every solve). Two families of margins :math:`g(T) \ge 0`,
per event, so that their number and order do not change when events of
different controls reorder:

* at every event (a switch of any control, and :math:`t_f`), on the arcs on
  both sides of it, every holding or coasting control within its limits,
  :math:`u^+_j - u_j(x(t_e)) \ge 0` and :math:`u_j(x(t_e)) - u^-_j \ge 0`
  (the holding value jumps where another control switches);
* at every switch, every bounded component whose control neither enters nor
  leaves a held arc there within its bound, :math:`c_b \mp x_{i_b}(t_e) \ge 0`
  (a coast keeps the speed it enters with; a bang arc's extreme speed is at an
  event while its acceleration keeps its sign).

Their gradients come from the state's sensitivity at the event,
:math:`\partial x(t_e)/\partial T` (:func:`lagbang.bounded.flow.state_rows`),
and :math:`\partial u_J/\partial x = -F_{IJ}^{-1} A_{0,I}`
(:meth:`~lagbang.bounded.flow.ArcField.control_and_jacobian`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..system import ControlAffineSystem
from .bounds import StateBounds
from .flow import BoundedSimulation, state_rows

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


def event_margins(
    system: ControlAffineSystem, bounds: StateBounds, sim: BoundedSimulation
) -> tuple[Vector, Matrix]:
    """The margins of the module docstring at ``sim`` (simulated with sensitivities).

    Each event (entry ``s`` of T, then :math:`t_f`) owns ``6 m`` rows: the
    holding margins of every control on the arc before and on the arc after it,
    then the speed margins of every bounded control. A row that does not apply
    there (the control is not held on that arc; it enters or leaves a held arc)
    is a constant 1 with zero gradient, so that each row follows its event when
    events of different controls reorder.

    Returns
    -------
    g : ndarray, shape (6 m (p),)
        The margins, in the units of the controls and the bounds.
    G : ndarray, shape (6 m p, p)
        Their gradients with respect to T.
    """
    arcs, nodes, K = sim.arcs, sim.node_states, sim.arcs.signs.shape[0]
    m, n, p = system.n_controls, system.n_states, arcs.switch_node.size + 1
    g = np.ones((p, 6 * m))
    G = np.zeros((p, 6 * m, p))
    limited = np.zeros(m, dtype=bool)
    state, limit = np.zeros(m, dtype=int), np.ones(m)
    for b in range(bounds.size):
        j = int(bounds.controls[b])
        limited[j] = bool(np.isfinite(bounds.limits[b]))
        state[j], limit[j] = bounds.states[b], bounds.limits[b]
    for e, node in enumerate([*arcs.switch_node.tolist(), K]):
        x, rows, W = nodes[node], [], []
        for side, arc in enumerate((node - 1, node)):
            if arc >= K or not sim.fields[arc].held.size:
                continue
            held = sim.fields[arc].held
            u, du = sim.fields[arc].control_and_jacobian(x)
            for r, upper, sign in (
                (0, system.upper[held] - u[held], -1.0),
                (m, u[held] - system.lower[held], 1.0),
            ):
                rows.append(2 * m * side + r + held)
                g[e, 2 * m * side + r + held] = upper
                W.append(sign * du)
        if node < K:
            free = limited & (np.abs(arcs.signs[node - 1]) != 2) & (np.abs(arcs.signs[node]) != 2)
            js = np.flatnonzero(free)
            for r, sign in ((4 * m, -1.0), (5 * m, 1.0)):
                rows.append(r + js)
                g[e, r + js] = limit[js] + sign * x[state[js]]
                grad = np.zeros((js.size, n))
                grad[np.arange(js.size), state[js]] = sign
                W.append(grad)
        if rows:
            G[e, np.concatenate(rows)] = state_rows(sim, node, np.vstack(W))
    return g.ravel(), G.reshape(-1, p)
