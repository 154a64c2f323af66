"""Fixed-base robots from a URDF, with dynamics from Pinocchio (Ch. IV).

``model.py`` holds :class:`Robot`; ``files.py`` finds and reads URDFs (and
example-robot-data's, :data:`EXAMPLE_ROBOTS`), ``_urdf_checks.py`` checks their
elements; ``joints.py`` checks the joints and reads their limits; ``_arc_flow.py``
hands the model to the compiled arcs; ``fingerprint.py`` hashes the dynamics.
"""

from .files import EXAMPLE_ROBOTS
from .model import Robot

__all__ = ["EXAMPLE_ROBOTS", "Robot"]
