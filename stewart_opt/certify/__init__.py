"""Certified bounds over a continuous workspace box: interval models, singular-value bounds, branch and bound.

Two interval models: numpy intervals for M and J (float_model.py, the default for cond(M) and
cond(J)) and arb balls (interval_model.py: M, J, legs, for the physical indices). Depends on `model`
only; needs python-flint (the `certify` extra) for arb, used by both.
"""

from .arb import MISSING, available
from .branch_and_bound import certify_box, certify_boxes, certify_workspace
from .float_model import FloatIntervalModel
from .interval_model import Geometry, IntervalModel, design_geometry
from .result import CertifiedBounds

__all__ = [
    "MISSING",
    "CertifiedBounds",
    "FloatIntervalModel",
    "Geometry",
    "IntervalModel",
    "available",
    "certify_box",
    "certify_boxes",
    "certify_workspace",
    "design_geometry",
]
