"""The options of one method of :func:`~lagbang.solve_switching_times`, grouped by method."""

from __future__ import annotations

from dataclasses import dataclass

from numpy.typing import ArrayLike


@dataclass(frozen=True)
class GaussNewtonOptions:
    """Options of ``method="gauss-newton"``.

    Attributes
    ----------
    final_jacobian : bool
        Whether a converged result carries ``terminal_jacobian``. With False, a last
        step that the linearisation predicts to converge is checked by a simulation
        without sensitivities (cheaper), and the result's ``terminal_jacobian`` may be
        None.
    step_memory : bool
        Start each iteration's backtracking at the step length accepted in the
        previous iteration (doubled when that was a full trial), not at the full step.
        From a start far from the target, where full steps are rejected iteration
        after iteration, it spares a simulation with sensitivities each time
        (:func:`lagbang.minimum_time` uses it for its starts).
    jacobian : array_like, shape (n, p), optional
        The terminal Jacobian at the guess (unweighted; ``p`` the length of
        ``guess.to_vector()``), e.g. from a simulation at looser tolerances, for the
        first step; the guess is then simulated without sensitivities. Near the target
        a Jacobian accurate to ``1e-7`` (relative) gives the same step to round-off:
        :func:`lagbang.minimum_time` polishes with its search's last Jacobian.
    """

    final_jacobian: bool = True
    step_memory: bool = False
    jacobian: ArrayLike | None = None


@dataclass(frozen=True)
class ProjectionOptions:
    """Options of the thesis's gradient-projection methods, ``"seed"`` and ``"steepest"``.

    Attributes
    ----------
    active_tol : float
        Slack [s] below which a constraint counts as active.
    """

    active_tol: float = 1e-10
