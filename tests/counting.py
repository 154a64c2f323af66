"""Counting the simulations a solve runs (monkeypatching SwitchingTimeProblem)."""

from lagbang.optimize._problem import SwitchingTimeProblem


def count_jacobians(monkeypatch, rtol: float | None = None) -> list[int]:
    """A one-item list counting the simulations with sensitivities from now on (at
    ``rtol`` only, when given); reset it by assigning item 0."""
    counted = SwitchingTimeProblem.residual_and_jacobian
    calls = [0]

    def simulation(problem, T):
        calls[0] += rtol is None or problem.rtol == rtol
        return counted(problem, T)

    monkeypatch.setattr(SwitchingTimeProblem, "residual_and_jacobian", simulation)
    return calls
