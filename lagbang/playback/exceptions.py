"""Exceptions raised by the meshcat playback.

They derive from :class:`lagbang.exceptions.LagbangError`, like every lagbang error.
"""

from __future__ import annotations

from ..exceptions import LagbangError


class MeshcatServerError(LagbangError):
    """The meshcat server subprocess failed to start, died, or stopped answering."""
