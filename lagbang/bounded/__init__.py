"""Arcs that hold state bounds (joint velocity limits): simulation, search, certificate.

:class:`StateBounds` says which state components are bounded and which control
holds each; :func:`minimum_time_bounded` finds a minimum-time schedule whose
arcs are at a control bound or hold a state bound; :func:`certify_bounded`
checks it against the minimum principle with state constraints.
"""

from .bounds import StateBounds, velocity_bounds
from .certificate import BoundedCertificate, certify_bounded
from .search import minimum_time_bounded

__all__ = [
    "BoundedCertificate",
    "StateBounds",
    "certify_bounded",
    "minimum_time_bounded",
    "velocity_bounds",
]
