"""The switching-time problem of a schedule that holds state bounds.

Its residual stacks the terminal error and one junction condition
:math:`x_i(t_e) - s c_i` per entry into a held arc; the unknowns (switch and
junction instants, then :math:`t_f`) and their ordering constraints (eq. 3.3)
are those of the bang-bang problem, so Gauss-Newton and SLSQP run on it
unchanged; :meth:`BoundedProblem.margins` adds the path constraints at the
events as inequalities of the SLSQP stage.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..optimize._problem import STATE_ONLY_TIGHTENING, SwitchingTimeProblem
from ..simulate import Arcs
from .bounds import StateBounds
from .flow import ArcField, BoundedSimulation, arc_fields, simulate_bounded
from .margins import event_margins

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass
class BoundedProblem(SwitchingTimeProblem):
    """:class:`SwitchingTimeProblem` with held arcs: residual ``(n + J,)``, Jacobian
    ``(n + J, p)`` (``J`` junctions of the template's structure)."""

    bounds: StateBounds = field(default_factory=lambda: StateBounds([], [], []))
    #: whether :meth:`margins` gives the SLSQP stage the event margins (else None)
    with_margins: bool = False

    def __post_init__(self) -> None:
        super().__post_init__()
        self._fields: dict[bytes, list[ArcField]] = {}
        self._simulated: tuple[bytes, BoundedSimulation | None] = (b"", None)
        self._margins: tuple[bytes, tuple[Vector, Matrix]] = (b"", (np.empty(0), np.empty(0)))

    def residual(self, T: Vector) -> Vector:
        """Terminal and junction errors, state only (see the base class)."""
        self._count()
        arcs, fields = self._bounded_arcs(T)
        try:
            sim = simulate_bounded(
                self.system,
                self.bounds,
                self.x0,
                arcs,
                False,
                STATE_ONLY_TIGHTENING * self.rtol,
                STATE_ONLY_TIGHTENING * self.atol,
                fields,
            )
        except (FloatingPointError, np.linalg.LinAlgError):
            return np.full(self.target.size + self.n_junctions, np.inf)
        r = np.concatenate([sim.terminal_state - self.target, sim.junction_error])
        return self._record(T, r)

    def residual_and_jacobian(self, T: Vector) -> tuple[Vector, Matrix]:
        """Terminal and junction errors and their Jacobian with respect to T."""
        self._count()
        self.jacobians += 1
        arcs, fields = self._bounded_arcs(T)
        try:
            sim = simulate_bounded(
                self.system, self.bounds, self.x0, arcs, True, self.rtol, self.atol, fields
            )
        except np.linalg.LinAlgError as exc:
            raise FloatingPointError(f"a held arc cannot be held: {exc}") from exc
        assert sim.jacobian is not None and sim.junction_jacobian is not None
        self._simulated = (T.tobytes(), sim)
        r = np.concatenate([sim.terminal_state - self.target, sim.junction_error])
        return self._record(T, r), np.vstack([sim.jacobian, sim.junction_jacobian])

    def margins(self, T: Vector) -> tuple[Vector, Matrix] | None:
        """The event margins g(T) >= 0 (r,) and their gradients (r, p)
        (:func:`lagbang.bounded.margins.event_margins`), if :attr:`with_margins`."""
        if not self.with_margins:
            return None
        key = T.tobytes()
        if self._margins[0] != key:
            if self._simulated[0] != key:
                self.residual_and_jacobian(T)
            sim = self._simulated[1]
            assert sim is not None
            self._margins = (key, event_margins(self.system, self.bounds, sim))
        return self._margins[1]

    @property
    def n_junctions(self) -> int:
        """Number of junction conditions of the template's structure."""
        kinds = self.template.kinds
        if kinds is None:
            return 0
        entries = sum(int(((np.abs(k[1:]) == 2) & (k[1:] != k[:-1])).sum()) for k in kinds)
        exits = sum(int(((np.abs(k[:-1]) == 2) & (k[1:] == np.sign(k[:-1]))).sum()) for k in kinds)
        return entries + exits

    def _bounded_arcs(self, T: Vector) -> tuple[Arcs, list[ArcField]]:
        """The arcs of T and their fields (kept per order of the switch times)."""
        T = self.feasible(T)
        order = np.argsort(T[:-1], kind="stable")
        key = order.tobytes()
        nodes = np.empty(T.size + 1)
        nodes[0], nodes[1:-1], nodes[-1] = 0.0, T[:-1][order], T[-1]
        fields = self._fields.get(key)
        if fields is None:
            arcs = Arcs.of_vector(self.template.initial, self._controls, T, self.template.kinds)
            fields = self._fields[key] = arc_fields(self.system, self.bounds, arcs)
            self._orders[key] = (arcs, np.empty(0))
            return arcs, fields
        known = self._orders[key][0]
        return Arcs(nodes, known.signs, known.switch_node, known.switch_control), fields
