"""Independent peers of lagbang's velocity-limited planner (issue 18, item 6).

- :mod:`.toppra_`: :func:`~.toppra_.solve_toppra`, TOPP-RA on the straight
  joint-space path (needs ``toppra``);
- :mod:`.transcription`: :class:`~.transcription.VelocityTranscription` and
  :func:`~.transcription.solve_transcription`, a CasADi + IPOPT direct
  transcription (needs ``casadi``), on the symbolic dynamics of
  :mod:`.casadi_dynamics`, checked by :mod:`.resimulate`;
- :mod:`.result`: :class:`~.result.PeerResult` and :class:`~.result.TrajectoryCheck`.

Both extras come with ``pip install -e ".[bench]"``. This package imports neither:
import the submodule of the peer you use.
"""

from .result import PeerResult, TrajectoryCheck

__all__ = ["PeerResult", "TrajectoryCheck"]
