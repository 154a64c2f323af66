"""What a peer returns: its minimum time, how it ended, its timings and an independent check."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class TrajectoryCheck:
    """A peer's trajectory, sampled outside the peer, against the problem's limits.

    Attributes
    ----------
    samples : int
        Instants at which the trajectory was evaluated.
    goal_error : float
        ``max(|q(t_f) - goal|, |v(t_f)|)`` [rad or m, rad/s or m/s].
    max_velocity_ratio : float
        :math:`\\max_{t, j} |\\dot q_j(t)| / v^{max}_j` (1 is on the limit).
    max_torque_ratio : float
        :math:`\\max_{t, j} |\\tau_j(t)| / \\tau^{max}_j`.
    how : str
        What was sampled and how the torques were obtained.
    position_excess : tuple of float or None
        Per joint, how far the trajectory goes beyond the joint's position limits
        [rad or m] (0: inside); None when they were not checked.
    """

    samples: int
    goal_error: float
    max_velocity_ratio: float
    max_torque_ratio: float
    how: str
    position_excess: tuple[float, ...] | None = None

    def within(self, ratio_tol: float = 1e-3, goal_tol: float = 1e-3) -> bool:
        """Whether both ratios are at most ``1 + ratio_tol`` and the goal error at most
        ``goal_tol`` [rad or m, rad/s or m/s]."""
        return (
            self.max_velocity_ratio <= 1.0 + ratio_tol
            and self.max_torque_ratio <= 1.0 + ratio_tol
            and self.goal_error <= goal_tol
        )


@dataclass(frozen=True)
class PeerResult:
    """One solve of a peer.

    Attributes
    ----------
    method : str
        ``"toppra"`` or ``"direct_transcription"``.
    success, status, message
        The peer's own verdict; ``success`` is False for any failure status.
    final_time : float
        :math:`t_f` [s] (NaN when the peer returned none).
    wall_time, cpu_time : float
        :func:`time.perf_counter` and :func:`time.process_time` of the solve [s]
        (TOPP-RA: constraint evaluation, parametrisation and trajectory; the
        transcription: the IPOPT solves, not the NLP build).
    iterations : int
        IPOPT iterations (summed over the starts); 0 for TOPP-RA.
    check : TrajectoryCheck or None
        The independent check, None when there is no trajectory.
    details : dict
        Method-specific settings and figures (grid points, intervals, starts).
    """

    method: str
    success: bool
    status: str
    message: str
    final_time: float
    wall_time: float
    cpu_time: float
    iterations: int
    check: TrajectoryCheck | None
    details: dict[str, Any] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-ready fields (no arrays)."""
        out = {key: value for key, value in asdict(self).items() if key != "check"}
        out["check"] = None if self.check is None else asdict(self.check)
        return out
