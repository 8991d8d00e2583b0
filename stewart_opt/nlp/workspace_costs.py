"""Costs over a prescribed workspace: the worst case and the global conditioning of M (or J).

Names as used in YAML, with their sense.
"""

from __future__ import annotations

#: name -> "min" or "max"
WORKSPACE_COSTS = {
    "worst_condition_number": "min",  # max over the poses of cond(M)
    "worst_min_singular_value": "max",  # min over the poses of sigma_min(M)
    "conditioning_index": "max",  # mean over the poses of 1 / cond(M)
}
