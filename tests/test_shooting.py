"""RK4 single shooting and its exact derivative (lagbang/system/shooting.py, and the
compiled src/coarse_transcription.hpp): the coarse transcription's model."""

from __future__ import annotations

import numpy as np
import pytest

from lagbang import LinearSystem, thesis
from lagbang.system.shooting import Shooting

from .plans import pendulum_robot


def systems():
    """A robot (ArcFlow), compiled equations (GeneratedFlow), a linear system (Python)."""
    return {
        "robot": pendulum_robot(),
        "equations": thesis.example("5.3b").system(),
        "linear": LinearSystem([[0, 1], [0, 0]], [[0], [1]], [-1], [1]),
    }


@pytest.mark.parametrize("name", ["robot", "equations", "linear"])
def test_the_shooting_derivative_matches_central_differences(name) -> None:
    system = systems()[name]
    n, m, steps = system.n_states, system.n_controls, 6
    rng = np.random.default_rng(3)
    x0 = 0.3 * rng.standard_normal(n)
    controls = rng.uniform(system.lower, system.upper, size=(steps, m))
    h = 0.02
    x_end, by_controls, by_step = system.rk4_shooting(x0, controls, h)
    assert x_end.shape == (n,) and by_controls.shape == (steps, n, m)
    for k in (0, steps - 1):
        for j in range(m):
            e = 1e-6 * (system.upper[j] - system.lower[j])
            up, down = controls.copy(), controls.copy()
            up[k, j] += e
            down[k, j] -= e
            numeric = (system.rk4_shooting(x0, up, h)[0] - system.rk4_shooting(x0, down, h)[0]) / (
                2 * e
            )
            np.testing.assert_allclose(by_controls[k, :, j], numeric, rtol=1e-6, atol=1e-8)
    e = 1e-7
    numeric = (
        system.rk4_shooting(x0, controls, h + e)[0] - system.rk4_shooting(x0, controls, h - e)[0]
    ) / (2 * e)
    np.testing.assert_allclose(by_step, numeric, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("name", ["robot", "equations"])
def test_the_compiled_shooting_is_the_python_one(name) -> None:
    system = systems()[name]
    rng = np.random.default_rng(4)
    x0 = 0.3 * rng.standard_normal(system.n_states)
    controls = rng.uniform(system.lower, system.upper, size=(10, system.n_controls))
    compiled = system.rk4_shooting(x0, controls, 0.01)
    python = Shooting.rk4_shooting(system, x0, controls, 0.01)
    for a, b in zip(compiled, python):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_the_shooting_is_exact_on_a_double_integrator() -> None:
    """RK4 integrates the double integrator's quadratic motion exactly."""
    system = systems()["linear"]
    x_end, _, _ = system.rk4_shooting(np.array([0.0, 0.0]), np.ones((4, 1)), 0.5)
    np.testing.assert_allclose(x_end, [2.0, 2.0], atol=1e-14)  # x = t^2 / 2, v = t at t = 2
