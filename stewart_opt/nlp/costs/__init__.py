"""The costs: each cost's value (from an SVD or the physics model) and its NLP forms, in one registry.

- `registry.py`: `Cost` (what a cost declares: sense, kind, needs, own limit, active form) and `register`,
  the one registration; `COSTS` and `WORKSPACE_COSTS` are its views.
- `neutral_costs.py`: the four neutral-pose costs (in the registry's view `COSTS`) and `Assembly`, the slacks
  and rows every cost's NLP form collects.
- `workspace_costs.py`: the workspace costs (`WORKSPACE_COSTS`): SVD values and smooth NLP forms per pose.
- `physics_costs.py`: `worst_leg_force` and `lowest_natural_frequency`, registered among the workspace costs.
"""

from . import registry, workspace_costs
from .neutral_costs import COSTS, get_cost
from .physics_costs import PHYSICAL_COST_FORMS
from .registry import REGISTRY, declared, register
from .workspace_costs import WORKSPACE_COSTS, get_workspace_cost, lookup_cost

__all__ = [
    "COSTS",
    "PHYSICAL_COST_FORMS",
    "REGISTRY",
    "WORKSPACE_COSTS",
    "declared",
    "get_cost",
    "get_workspace_cost",
    "lookup_cost",
    "register",
    "registry",
    "workspace_costs",
]
