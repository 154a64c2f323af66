"""Certified minimum times on the nonlinear thesis systems against an independent peer.

The peer is a direct transcription in CasADi + IPOPT (``benchmarks/_casadi_models.py``,
the baseline of ``bench_minimum_time.py``): the same dynamics written out in CasADi
(checked here against lagbang's at random states), multiple shooting on
:data:`INTERVALS` equal intervals of piecewise-constant controls anywhere inside the
box, RK4 steps, IPOPT minimising t_f, started from the thesis guess's states and
controls on the grid (what lagbang starts from too).

What can fail, and why the tolerances are what they are:

* **lagbang is not beaten.** Piecewise-constant controls are admissible controls, so
  with exact integration the transcription's minimum is at or above the continuous one;
  it is above by its grid cost (the switches fall inside intervals), and it can only
  fall below through RK4's integration error. That error is measured: the peer takes
  two RK4 steps per interval, and is solved once more with one step (the same controls,
  16 times the integration error), so the difference of the two t_f is 15 times the
  peer's RK4 effect on t_f (to leading order; measured 2e-12 to 9e-10 s). lagbang's
  certified t_f must be at most the peer's plus that difference plus
  :data:`SOLVER_SLACK`. A lagbang t_f above the optimum by more than the peer's grid
  cost fails here: that cost is 5e-6 s (Ex. 5.4 b) to 2e-4 s (Ex. 5.3 b), 4e-6 to
  2.6e-5 of t_f (a t_f 1e-4 longer fails on every row, 2e-5 longer on Ex. 5.2).
* **The peer found the same optimum.** Its t_f is at most :data:`GRID_COST` (relative)
  above lagbang's, and its controls are at lagbang's bound, control by control, away
  from lagbang's switches, with the same sequence of bangs. Otherwise the peer stopped
  at another local minimum (or lagbang did), and the first check would say nothing.

The UR5 rows of ``test_minimum_time.py`` (six joints) are not compared here: an IPOPT
iteration of the arm's transcription takes 1-3 s on this machine (``_velocity_peers``).
"""

from pathlib import Path

import numpy as np
import pytest

from lagbang import minimum_time, thesis

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"
#: Shooting intervals of the peer.
INTERVALS = 200
#: RK4 steps per interval of the peer; the comparison solve takes one.
SUBSTEPS = 2
#: Accuracy [s] of the two solvers' t_f besides RK4's: IPOPT's tol (1e-8) and
#: lagbang's terminal error (below 1e-9 on these rows) both move t_f by ~1e-8 s.
SOLVER_SLACK = 1e-7
#: Largest relative grid cost accepted, (t_peer - t_lagbang) / t_lagbang: measured
#: 4e-6 (Ex. 5.2) to 2.6e-5 (Ex. 5.4 a).
GRID_COST = 1e-3
#: Intervals of the peer within this many interval lengths of a lagbang switch (at the
#: peer's time scale) are not compared: IPOPT puts the switch inside one of them.
NEAR_SWITCH = 2.0
#: Away from switches the peer's control is at lagbang's bound to this fraction of the
#: control's range (measured: at most 3.5e-4, Ex. 5.4 b).
AT_BOUND = 1e-2
#: An interval of the peer counts as a bang where its control is this fraction of the
#: range away from the middle of the box (within 10 % of the range of a bound).
BANG = 0.4

pytest.importorskip("casadi")


@pytest.fixture(scope="module", autouse=True)
def benchmarks_on_path():
    with pytest.MonkeyPatch.context() as patch:
        patch.syspath_prepend(str(BENCHMARKS))
        yield


def peer_solves(ex, system, substeps):
    """The transcription of ``ex`` with ``substeps`` RK4 steps per interval, solved from
    the thesis guess."""
    from _casadi_models import DirectTranscription, guess_trajectory, model_for

    transcription = DirectTranscription(model_for(ex.key), INTERVALS, substeps=substeps)
    states, controls = guess_trajectory(system, ex, INTERVALS)
    return transcription.solve(ex.x0, ex.target, ex.guess.final_time, states, controls)


def bangs(signs):
    """``"+-+"``: the sequence of signs with repeats merged."""
    merged = [s for k, s in enumerate(signs) if k == 0 or s != signs[k - 1]]
    return "".join("+" if s > 0 else "-" for s in merged)


@pytest.mark.parametrize(
    "key",
    [
        "5.2",
        "5.2-urdf",
        "5.3a",
        "5.3b",
        pytest.param("5.4a-1", marks=pytest.mark.slow),  # IPOPT: 56 + 87 iterations, ~6 s
        "5.4a-2-urdf",
        "5.4b",
        "5.4b-urdf",
    ],
)
def test_certified_minimum_time_is_not_beaten_by_a_direct_transcription(key):
    from _casadi_models import model_check, model_for

    ex = thesis.example(key)
    system = ex.system()
    assert model_check(model_for(key), system, ex.x0) < 1e-9  # the peer's dynamics are ours
    result = minimum_time(system, ex.x0, ex.target, ex.guess)
    assert result.success, result.message
    peer = peer_solves(ex, system, SUBSTEPS)
    coarse = peer_solves(ex, system, 1)
    assert peer.success and coarse.success, (peer.status, coarse.status)

    rk4_effect = abs(coarse.final_time - peer.final_time)  # >= 15x the peer's own
    assert result.final_time <= peer.final_time + rk4_effect + SOLVER_SLACK, (
        result.final_time,
        peer.final_time,
        rk4_effect,
    )
    assert peer.final_time - result.final_time <= GRID_COST * result.final_time

    # The peer's controls: lagbang's bang-bang schedule, away from its switches.
    h = peer.final_time / INTERVALS
    mids = (np.arange(INTERVALS) + 0.5) * h
    scale = result.final_time / peer.final_time
    ours = result.schedule.controls(mids * scale, system.lower, system.upper)
    span = system.upper - system.lower
    centre = 0.5 * (system.upper + system.lower)
    for j, switches in enumerate(result.schedule.switch_times):
        far = np.all(
            np.abs(mids[:, None] - np.asarray(switches)[None, :] / scale) > NEAR_SWITCH * h, axis=1
        )
        deviation = np.abs(peer.controls[far, j] - ours[far, j]) / span[j]
        assert deviation.max() <= AT_BOUND, (j, deviation.max())
        # the peer's own sequence of bangs, over every interval where it is near a bound
        offset = peer.controls[:, j] - centre[j]
        theirs = bangs(np.sign(offset[np.abs(offset) >= BANG * span[j]]))
        assert theirs == bangs(np.sign(ours[:, j] - centre[j])), (j, theirs)
