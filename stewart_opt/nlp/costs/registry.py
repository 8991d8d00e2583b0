"""The one cost registry: every cost, neutral-pose or over a workspace, as a `Cost` that declares
what it is; `COSTS`, `WORKSPACE_COSTS` and `WORKSPACE_COST_FORMS` are views of it.

A cost module defines its form (a neutral_costs.Cost or a workspace_costs.WorkspaceCost: the value
by SVD or physics and the NLP rows) and calls `register(Cost(...))` once at import; the engines
decide by the declared attributes, never by the name. The recipe: docs/architecture.md, "A new cost".
"""

from __future__ import annotations

from dataclasses import dataclass

#: what a cost is: its value at the neutral pose; a worst case over the poses, written on the extreme
#: eigenvalues of M^T M per pose; a mean over the poses; a worst case on its own per-pose blocks
#: (the physical indices: leg forces, frequencies)
KINDS = ("neutral", "worst_case_extremes", "mean_over_poses", "physical_blocks")
SENSES = ("minimise", "maximise")
#: what a cost needs of a config beyond the design
NEEDS = frozenset({"workspace", "physics"})
#: the physical index a cost of kind "physical_blocks" is on
INDICES = ("leg_force", "natural_frequency")


@dataclass(frozen=True)
class Cost:
    """One registered cost: what it is (kind, sense, needs) and its form, which builds its NLP rows
    and evaluates it (neutral_costs.Cost for the neutral kind, else workspace_costs.WorkspaceCost)."""

    name: str
    sense: str | None  # "minimise" or "maximise"
    kind: str | None  # one of KINDS
    form: object
    needs: frozenset = frozenset()  # of NEEDS
    #: a singular design can never be its optimum: a design singular at a verified pose fails the solve
    rejects_singular: bool = True
    #: the physical limit (a PhysicalLimits field) that is a level set of the cost, which the NLP leaves out
    own_limit: str | None = None
    #: whether the numpy active-rows engine (nlp/active) has its form
    active: bool = False
    #: the physical index (INDICES) of a "physical_blocks" cost, else None
    index: str | None = None

    @classmethod
    def of(cls, form, kind: str, needs: frozenset = frozenset(), **declarations) -> Cost:
        """The registry's description of `form` (its name and sense are the form's own)."""
        return cls(form.name, form.sense, kind, form, frozenset(needs), **declarations)

    @property
    def worst_case(self) -> bool:
        """Whether the cost is its worst value over the poses (else a mean, or the neutral pose's)."""
        return self.kind in ("worst_case_extremes", "physical_blocks")

    @property
    def physical(self) -> bool:
        """Whether the cost is on the physical indices (its own per-pose blocks and values)."""
        return self.kind == "physical_blocks"


#: name -> Cost, in registration order
REGISTRY: dict[str, Cost] = {}
#: views: name -> neutral_costs.Cost; name -> "min" / "max" of the workspace costs; name -> WorkspaceCost
COSTS: dict = {}
WORKSPACE_COSTS: dict[str, str] = {}
WORKSPACE_COST_FORMS: dict = {}


def _refusal(cost: Cost) -> str | None:
    """Why `cost` cannot be registered, in one line, or None."""
    if not isinstance(cost.name, str) or not cost.name:
        return f"a cost needs a name, got {cost.name!r}"
    if cost.name in REGISTRY:
        return f"cost '{cost.name}' is registered already"
    if cost.sense not in SENSES:
        return f"cost '{cost.name}': sense must be 'minimise' or 'maximise', got {cost.sense!r}"
    if cost.kind not in KINDS:
        return f"cost '{cost.name}': kind must be one of {', '.join(KINDS)}, got {cost.kind!r}"
    if not NEEDS.issuperset(cost.needs):
        return f"cost '{cost.name}': needs must be a subset of {sorted(NEEDS)}, got {sorted(cost.needs)}"
    if (cost.kind == "physical_blocks") != (cost.index is not None) or cost.index not in (None, *INDICES):
        return f"cost '{cost.name}': index must be one of {', '.join(INDICES)} for a physical cost, else None"
    if getattr(cost.form, "name", None) != cost.name or getattr(cost.form, "sense", None) != cost.sense:
        return f"cost '{cost.name}': its form must carry the same name and sense"
    return None


def register(cost: Cost) -> Cost:
    """Add `cost` to the registry and its views; ValueError (one line) for a missing or
    inconsistent declaration or a name registered already."""
    refusal = _refusal(cost)
    if refusal is not None:
        raise ValueError(refusal)
    REGISTRY[cost.name] = cost
    if cost.kind == "neutral":
        COSTS[cost.name] = cost.form
    else:
        WORKSPACE_COSTS[cost.name] = "min" if cost.sense == "minimise" else "max"
        WORKSPACE_COST_FORMS[cost.name] = cost.form
    return cost


def unregister(name: str) -> None:
    """Remove the cost `name` from the registry and its views (a cost registered for a while)."""
    REGISTRY.pop(name)
    for view in (COSTS, WORKSPACE_COSTS, WORKSPACE_COST_FORMS):
        view.pop(name, None)


def declared(name: str) -> Cost:
    """The registered cost called `name`; ValueError listing the valid names otherwise."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown cost '{name}'; valid costs: {', '.join(REGISTRY)}") from None
