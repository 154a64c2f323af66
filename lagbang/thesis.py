r"""The thesis's examples (Ch. II, III and V), defined once for tests, examples and benchmarks.

Each :class:`ThesisExample` holds the system with its equations as printed
(errata from ``shared/seed/NOTES.md`` applied and flagged), the initial and
target states, the thesis's own initial guess, and the thesis's reported
result. State orders follow the thesis: ``x = [x1, x2, ...]``. The nonlinear
systems (eqs. 5.4-5.6) are :mod:`lagbang.thesis_systems`'s, re-exported here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .exceptions import RobotModelError
from .schedule import Schedule
from .system import ControlAffineSystem
from .thesis_systems import (
    PENDULUM,
    PENDULUM_GRAVITIES,
    SATELLITE_GAIN,
    SATELLITE_INERTIA,
    double_integrator,
    double_pendulum,
    harmonic_oscillator,
    pendulum_mass_and_bias,
    pendulum_partials,
    r_theta,
    satellite,
)

__all__ = [
    "EXAMPLES",
    "NOTES",
    "PENDULUM",
    "PENDULUM_GRAVITIES",
    "SATELLITE_GAIN",
    "SATELLITE_INERTIA",
    "URDF_EXAMPLES",
    "ThesisExample",
    "double_integrator",
    "double_pendulum",
    "example",
    "harmonic_oscillator",
    "pendulum_mass_and_bias",
    "pendulum_partials",
    "r_theta",
    "robots_dir",
    "satellite",
]

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]


@dataclass(frozen=True)
class ThesisExample:
    """One run of a thesis example: problem, thesis guess and thesis result.

    Attributes
    ----------
    key : str
        Short identifier, e.g. ``"5.2"`` or ``"5.1a-3"``.
    title : str
        What the thesis calls it.
    system_factory : callable
        Builds the system (built lazily: robot rows need Pinocchio).
    x0, target : ndarray, shape (n,)
    guess : Schedule
        The thesis's initial guess.
    thesis_T : ndarray or None
        The thesis's converged T vector (eq. 3.1), as printed.
    thesis_iterations : int or None
        The thesis's iteration count, where it gives one.
    method : str
        The method the thesis used for this run (``"seed"`` or ``"steepest"``).
    note : str
        Caveats (errata, disagreements).
    """

    key: str
    title: str
    system_factory: Callable[[], ControlAffineSystem]
    x0: Vector
    target: Vector
    guess: Schedule
    thesis_T: Vector | None
    thesis_iterations: int | None
    method: str = "seed"
    note: str = ""
    controls_from_thesis: tuple[int, ...] | None = None

    @property
    def notes(self) -> str:
        """Why our numbers differ from the thesis's, where they do."""
        return " ".join(filter(None, [self.note, NOTES.get(self.key.removesuffix("-urdf"), "")]))

    def system(self) -> ControlAffineSystem:
        """A fresh system instance."""
        return self.system_factory()

    def to_thesis_order(self, schedule: Schedule) -> Schedule:
        """``schedule`` with its controls in the thesis's order (URDF rows reorder them)."""
        if self.controls_from_thesis is None:
            return schedule
        order = np.argsort(self.controls_from_thesis)
        return Schedule(
            schedule.initial[order],
            [schedule.switch_times[j] for j in order],
            schedule.final_time,
        )


#: Why our results differ from the thesis's, per example (checked by the tests).
NOTES = {
    "2.1a": "Steepest descent with exact golden-section line search zig-zags down a "
    "narrow valley from (10, 20) and ends at the degenerate point T = 0 (cost 1), "
    "where the gradient is orthogonal to the only admissible direction; the thesis "
    "reports 512 iterations to the optimum, so its line search differed. From nearer "
    "guesses it converges (tests/test_optimize.py).",
    "3.1-1": "Chattering: with 4 switches the zero-error set is 3-dimensional and the T "
    "reached depends on the path; minimum_time removes the extra switches.",
    "3.1-2": "Chattering, as 3.1-1.",
    "5.1a-1": "The zero-error set is a manifold: T depends on the path. True optimum "
    "(semicircle feedback, eqs. 5.2-5.3, tests/reference_oscillator.py): switches "
    "0.373914, 3.515507, t_f 4.992415. The thesis's 'analytic' T = [.3739 3.5155] "
    "lists the two switch times and omits t_f.",
    "5.1a-2": "As 5.1a-1.",
    "5.1a-3": "As 5.1a-1; the thesis's 4.997713 is not optimal.",
    "5.1b-1": "True optimum: switches 0.822520, 3.964113, 7.105706, t_f 9.016339; the "
    "thesis's analytic t_f 8.93 is wrong (its switch times agree).",
    "5.1b-2": "As 5.1b-1.",
    "5.1b-3": "As 5.1b-1.",
    "5.2": "The default method stops at another zero-error point (the set is "
    "3-dimensional); minimum_time gives the thesis's 1.9644.",
    "5.3a": "Certified minimum 7.15999 s is below the thesis's 7.2224 s. The seed method "
    "stalls short of the goal (its line search finds no decrease; error 1.9e-3 after 70 "
    "iterations): where it stops moves with the round-off of the equations and the "
    "integrator (102 iterations on the hand-written closed forms; 18, error 5e-3, on an "
    "earlier build; it converged in 63 only at rtol exactly 1e-10).",
    "5.3b": "Certified minimum 22.4114 s is below the thesis's 23.2743 s; the seed "
    "method drifts to a degenerate corner (all switches at t_f) and creeps there until "
    "its 200-iteration limit (error 0.07; 0.15 on the hand-written closed forms).",
    "5.4a-1": "H moved to the left-hand side of eq. (5.6) (NOTES.md).",
    "5.4a-2": "H moved to the left-hand side of eq. (5.6) (NOTES.md).",
    "5.4b": "The thesis's printed T (3 digits) misses the goal by 2.4 rad/s; from the "
    "thesis guess both methods end at a constrained stationary point (error 0.055, "
    "where the seed method creeps until its 200-iteration limit): that structure "
    "cannot reach the goal. Certified optimum 0.385237 s with "
    "u1: -+- | u2: +-.",
}


# -- the runs -------------------------------------------------------------
def _sched(initial: list[int], T: list[float], S: list[int]) -> Schedule:
    return Schedule.from_vector(initial, T, S)


_ORIGIN2 = np.zeros(2)
_PENDULUM_TARGET = np.array([-np.pi / 3, 0.0, 2.0 * np.pi / 3, 0.0])

EXAMPLES: tuple[ThesisExample, ...] = (
    ThesisExample(
        "2.1a",
        "double integrator, steepest descent",
        double_integrator,
        np.array([1.0, 1.0]),
        _ORIGIN2,
        _sched([-1], [10, 20], [1, 0]),
        np.array([2.22474, 3.44948]),
        512,
        method="steepest",
    ),
    ThesisExample(
        "2.1b",
        "double integrator, DFP",
        double_integrator,
        np.array([1.0, 1.0]),
        _ORIGIN2,
        _sched([-1], [10, 20], [1, 0]),
        np.array([2.22474, 3.44948]),
        12,
    ),
    ThesisExample(
        "3.1-1",
        "double integrator, wrong sign, 4 switches",
        double_integrator,
        np.array([1.0, 1.0]),
        _ORIGIN2,
        _sched([1], [0.3, 0.6, 1.0, 1.5, 2.0], [1, 1, 1, 1, 0]),
        np.array([0.0, 0.84023, 0.86103, 2.26923, 3.49687]),
        9,
    ),
    ThesisExample(
        "3.1-2",
        "double integrator, severe chatter",
        double_integrator,
        np.array([1.0, 1.0]),
        _ORIGIN2,
        _sched([1], [1, 2, 3, 4, 5], [1, 1, 1, 1, 0]),
        np.array([0.25533, 2.52073, 2.99064, 3.61124, 4.77202]),
        8,
    ),
    ThesisExample(
        "5.1a-1",
        "harmonic oscillator (3, 0.5), 5 switches",
        harmonic_oscillator,
        np.array([3.0, 0.5]),
        _ORIGIN2,
        _sched([1], [0.5, 1, 2, 3, 4, 4], [1, 1, 1, 1, 1, 0]),
        np.array([0.624423, 0.662762, 2.672467, 2.672467, 3.844459, 5.259266]),
        None,
    ),
    ThesisExample(
        "5.1a-2",
        "harmonic oscillator (3, 0.5), 3 switches",
        harmonic_oscillator,
        np.array([3.0, 0.5]),
        _ORIGIN2,
        _sched([1], [0.5, 1, 4, 4], [1, 1, 1, 0]),
        np.array([0.725320, 0.725320, 3.883204, 5.265403]),
        None,
    ),
    ThesisExample(
        "5.1a-3",
        "harmonic oscillator (3, 0.5), u(0) = -1",
        harmonic_oscillator,
        np.array([3.0, 0.5]),
        _ORIGIN2,
        _sched([-1], [0.5, 2.5, 4.0], [1, 1, 0]),
        np.array([0.322683, 3.566979, 4.997713]),
        6,
    ),
    ThesisExample(
        "5.1b-1",
        "harmonic oscillator (4, 4)",
        harmonic_oscillator,
        np.array([4.0, 4.0]),
        _ORIGIN2,
        _sched([-1], [2, 4, 6, 8], [1, 1, 1, 0]),
        np.array([0.911926, 3.94743, 7.03059, 9.031150]),
        None,
    ),
    ThesisExample(
        "5.1b-2",
        "harmonic oscillator (4, 4), second guess",
        harmonic_oscillator,
        np.array([4.0, 4.0]),
        _ORIGIN2,
        _sched([-1], [0.5, 2, 6, 8], [1, 1, 1, 0]),
        np.array([1.011, 3.358, 7.330, 9.566]),
        None,
    ),
    ThesisExample(
        "5.1b-3",
        "harmonic oscillator (4, 4), perturbed",
        harmonic_oscillator,
        np.array([4.0, 4.0]),
        _ORIGIN2,
        _sched([-1], [0.95, 4.0, 6.5, 8.5], [1, 1, 1, 0]),
        np.array([0.81309, 4.01257, 7.0659, 9.02061]),
        6,
    ),
    ThesisExample(
        "5.2",
        "r-theta manipulator, eq. (5.4)",
        r_theta,
        np.array([1.0, 0.0, 0.0, 0.0]),
        np.array([1.0, 0.0, np.pi / 2, 0.0]),
        _sched([1, 1], [0, 0.5, 1, 0, 0.5, 1, 1], [1, 1, 1, 2, 2, 2, 0]),
        np.array([0, 0.8657122, 1.098707, 0.335025, 0.335025, 0.982207, 1.964415]),
        19,
    ),
    ThesisExample(
        "5.3a",
        "satellite from 0.1 rad",
        satellite,
        np.array([0.1, 0.1, 0.1, 0, 0, 0]),
        np.zeros(6),
        _sched([1, 1, 1], [0, 0.5, 1, 0, 0.5, 1, 0, 0.5, 1, 1], [1, 1, 1, 2, 2, 2, 3, 3, 3, 0]),
        np.array([0, 3.153295, 6.791658, 0, 3.486751, 7.052664, 0, 3.580353, 7.222408, 7.222408]),
        None,
    ),
    ThesisExample(
        "5.3b",
        "satellite from 1 rad",
        satellite,
        np.array([1.0, 1.0, 1.0, 0, 0, 0]),
        np.zeros(6),
        _sched([-1, -1, -1], [4, 8, 4, 8, 4, 8, 8], [1, 1, 2, 2, 3, 3, 0]),
        np.array([6.341065, 18.610118, 12.147811, 23.274307, 9.097048, 20.953685, 23.274317]),
        None,
    ),
    ThesisExample(
        "5.4a-1",
        "double pendulum, gravity, eq. (5.6)",
        double_pendulum,
        np.zeros(4),
        _PENDULUM_TARGET,
        _sched([1, 1], [0.1, 0.2, 0.1, 0.2, 0.3], [1, 1, 2, 2, 0]),
        np.array([0.00043, 0.05456, 0.31850, 0.45317, 0.46030]),
        161,
    ),
    ThesisExample(
        "5.4a-2",
        "double pendulum, gravity, u1(0) = -350",
        double_pendulum,
        np.zeros(4),
        _PENDULUM_TARGET,
        _sched([-1, 1], [0.05, 0.32, 0.45, 0.46], [1, 2, 2, 0]),
        np.array([0.054107, 0.318956, 0.452966, 0.459974]),
        None,
    ),
    ThesisExample(
        "5.4b",
        "double pendulum, no gravity",
        lambda: double_pendulum(0.0),
        np.zeros(4),
        _PENDULUM_TARGET,
        _sched([-1, 1], [0.1, 0.15, 0.2, 0.3], [1, 2, 2, 0]),
        np.array([0.126, 0.182, 0.368, 0.368]),
        18,
    ),
)


def robots_dir() -> Path:
    """Our URDFs of the thesis's robots: ``robots/`` of the source tree, else of the
    working directory (a non-editable install has no source tree)."""
    for candidate in (Path(__file__).resolve().parents[1] / "robots", Path.cwd() / "robots"):
        if (candidate / "double_pendulum.urdf").is_file():
            return candidate
    raise RobotModelError(
        "no robots/ folder with double_pendulum.urdf and r_theta.urdf: run from the "
        "lagbang repository root, or install it editable (pip install -e .)"
    )


def _urdf_robot(name: str, gravity: float | None = None) -> ControlAffineSystem:
    from .robot import Robot  # Pinocchio is only needed for these rows

    return Robot.from_urdf(robots_dir() / f"{name}.urdf", gravity=gravity)


def _urdf_rows() -> tuple[ThesisExample, ...]:
    """Ex. 5.2 and 5.4 again, through ``robots/*.urdf`` and Pinocchio.

    Robot states are ``[q, v]`` in joint order: r-theta's ``[theta, r, thetadot,
    rdot]`` is eq. (5.4)'s ``[x3, x1, x4, x2]`` and its controls are ``[u2, u1]``;
    the pendulum's ``[q1, q2, q1dot, q2dot]`` is eq. (5.6)'s ``[x1, x3, x2, x4]``.
    """
    base = {e.key: e for e in EXAMPLES}
    rows = []
    for ex, states, controls, factory in (
        (base["5.2"], [2, 0, 3, 1], (1, 0), lambda: _urdf_robot("r_theta")),
        (base["5.4a-1"], [0, 2, 1, 3], (0, 1), lambda: _urdf_robot("double_pendulum")),
        (base["5.4a-2"], [0, 2, 1, 3], (0, 1), lambda: _urdf_robot("double_pendulum")),
        (base["5.4b"], [0, 2, 1, 3], (0, 1), lambda: _urdf_robot("double_pendulum", 0.0)),
    ):
        guess = Schedule(
            ex.guess.initial[list(controls)],
            [ex.guess.switch_times[j] for j in controls],
            ex.guess.final_time,
        )
        rows.append(
            ThesisExample(
                ex.key + "-urdf",
                ex.title.split(",")[0] + ", URDF + Pinocchio",
                factory,
                ex.x0[states],
                ex.target[states],
                guess,
                ex.thesis_T,
                ex.thesis_iterations,
                ex.method,
                ex.note,
                controls,
            )
        )
    return tuple(rows)


URDF_EXAMPLES: tuple[ThesisExample, ...] = _urdf_rows()


def example(key: str) -> ThesisExample:
    """The example with this ``key``; raises ``KeyError`` listing the valid keys."""
    for item in EXAMPLES + URDF_EXAMPLES:
        if item.key == key:
            return item
    valid = [e.key for e in EXAMPLES + URDF_EXAMPLES]
    raise KeyError(f"unknown example {key!r}; valid keys: {valid}")
