"""Certified bounds over a continuous workspace box: interval model, singular-value bounds, branch and bound.

Depends on `model` only; needs python-flint (the `certify` extra).
"""

from .arb import MISSING, available
from .branch_and_bound import certify_box, certify_workspace
from .interval_model import Geometry, IntervalModel, design_geometry
from .result import CertifiedBounds

__all__ = [
    "MISSING",
    "CertifiedBounds",
    "Geometry",
    "IntervalModel",
    "available",
    "certify_box",
    "certify_workspace",
    "design_geometry",
]
