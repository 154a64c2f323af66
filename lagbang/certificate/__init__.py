"""The Pontryagin certificate of a bang-bang schedule: costate (``costate``), switching
functions checked control by control (``switching_function``), the verdict and its
message (``verdict``, ``_message``), and a singular optimum recognised
(``singular_arcs``)."""

from .switching_function import ControlCertificate
from .verdict import Certificate, certify

__all__ = ["Certificate", "ControlCertificate", "certify"]
