"""Compare the cost functions: the distinct optima each one reaches, and which they share.

The optima of one cost are grouped by optimal value (relative SAME_VALUE_RTOL). Within a
group, designs count as distinct when M has different singular values at them: equal
spectra identify designs up to the scale gauge and the platform's symmetries (swapping the
long and short base sides, for one, turns the base by 60 deg). A group with many distinct
designs is a family of optima (a continuum), reported with the range it spans.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...model.design import DESIGN_NAMES
from ...model.indices import evaluate_design
from ...model.json_numbers import strict
from ...nlp.costs import COSTS, lookup_cost
from ..records.run_records import best_records
from .summary import SAME_VALUE_RTOL, same_value

SPECTRUM_RTOL = 1e-5
#: Two designs (in the gauge) are one geometry when no variable differs by more than this, relative.
GEOMETRY_RTOL = 1e-4


@dataclass(frozen=True)
class OptimumGroup:
    """Successful solves of one cost that end at the same optimal value."""

    cost: str
    value: float
    starts: list[str]
    designs: list[dict[str, float]]  # one per distinct spectrum, best first (in the gauge)
    values: list[dict[str, float | None]]  # all four costs and cond_J at each of `designs` (inf: singular)
    design_range: dict[str, list[float]]  # [min, max] of each variable over the group's solves
    geometries: int = 1  # distinct design vectors among the group's solves (GEOMETRY_RTOL)

    def to_json(self) -> dict:
        """Strict JSON values: an infinite cond_J null, named under non_finite (values[i].cond_J)."""
        return strict(
            {
                "cost": self.cost,
                "value": self.value,
                "starts": self.starts,
                "count": len(self.starts),
                "distinct_designs": len(self.designs),  # distinct spectra, as below (the report's name)
                "distinct_spectra": len(self.designs),
                "distinct_geometries": self.geometries,
                "designs": self.designs,
                "values": self.values,
                "design_range": self.design_range,
            }
        )


def same_spectrum(a, b, rtol: float = SPECTRUM_RTOL) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return bool(np.max(np.abs(a - b)) <= rtol * max(a[0], b[0]))


def all_values(design: dict[str, float]) -> dict[str, float | None]:
    """The four costs of M (None: no spectrum) and cond(J) (inf where J is singular) at a design."""
    indices = evaluate_design([design[n] for n in DESIGN_NAMES])
    values = {name: (None if indices.sigma_M is None else cost.value(indices.sigma_M)) for name, cost in COSTS.items()}
    values["cond_J"] = float(indices.cond_J)
    return values


def same_geometry(a: dict, b: dict, rtol: float = GEOMETRY_RTOL) -> bool:
    """Whether two designs (in the gauge) have the same variables to within rtol of the largest."""
    u, v = (np.array([d[n] for n in DESIGN_NAMES]) for d in (a, b))
    return bool(np.max(np.abs(u - v)) <= rtol * max(np.max(np.abs(u)), np.max(np.abs(v)), 1e-300))


def _clusters(records: list[dict], same) -> list[list[dict]]:
    clusters: list[list[dict]] = []
    for record in records:
        home = next((c for c in clusters if same(c[0], record)), None)
        if home is None:
            clusters.append([record])
        else:
            home.append(record)
    return clusters


def group_optima(records: list[dict], cost: str) -> list[OptimumGroup]:
    """Distinct optima of `cost` among its successful records, best value first."""
    rule = lookup_cost(cost)
    mine = [r for r in records if r["cost"] == cost and r["success"] and r["sigma_M"] is not None]
    mine.sort(key=lambda r: r["objective"], reverse=rule.sense == "maximise")
    groups = []
    for cluster in _clusters(mine, lambda a, b: same_value(a["objective"], b["objective"])):
        distinct = [c[0] for c in _clusters(cluster, lambda a, b: same_spectrum(a["sigma_M"], b["sigma_M"]))]
        designs = np.array([[r["design"][n] for n in DESIGN_NAMES] for r in cluster])
        groups.append(
            OptimumGroup(
                cost=cost,
                value=cluster[0]["objective"],
                starts=[r["start"] for r in cluster],
                designs=[r["design"] for r in distinct],
                values=[all_values(r["design"]) for r in distinct],
                design_range={
                    n: [float(designs[:, i].min()), float(designs[:, i].max())] for i, n in enumerate(DESIGN_NAMES)
                },
                geometries=len(_clusters(cluster, lambda a, b: same_geometry(a["design"], b["design"]))),
            )
        )
    return groups


def compare(records: list[dict], costs: list[str]) -> dict:
    """The best verified success per cost, the groups of optima per cost, and for every ordered
    pair (A, B) whether A's best design is optimal for B (not where A's value is null). Only
    verified successes count. Strict JSON values: a non-finite number null, named under non_finite."""
    groups = {cost: group_optima(records, cost) for cost in costs}
    pairs = []
    for first in costs:
        for second in costs:
            if first == second or not groups[first] or not groups[second]:
                continue
            if second not in groups[first][0].values[0]:
                continue  # a workspace cost: its value at another design needs the workspace's poses
            best_of_second = groups[second][0].value
            value_there = groups[first][0].values[0][second]
            pairs.append(
                {
                    "best_of": first,
                    "is_optimal_for": second,
                    "holds": value_there is not None
                    and (
                        same_value(value_there, best_of_second, SAME_VALUE_RTOL)
                        or lookup_cost(second).better(value_there, best_of_second)
                    ),
                    "value_there": value_there,
                    "best_value": best_of_second,
                }
            )
    # strict: the groups' non_finite names (and an infinite value_there) under the comparison's one list
    return strict(
        {
            "best": best_records(records, costs),
            "groups": {c: [g.to_json() for g in gs] for c, gs in groups.items()},
            "pairs": pairs,
        }
    )


SHORT = {
    "condition_number": "cond_M",
    "determinant": "det_M",
    "mean_singular_value": "mean_s",
    "min_singular_value": "min_s",
    "cond_J": "cond_J",
}


def format_comparison(comparison: dict) -> str:
    """A readable table: each optimum of each cost, its own value, how many designs and spectra
    reach it, and the four neutral-pose costs and cond(J) at its best design."""
    names = list(COSTS) + ["cond_J"]
    width = max([24] + [len(cost) for cost in comparison["groups"]])
    header = (
        f"{'cost':<{width}} {'#':>2} {'value':>12} {'starts':>6} {'designs':>7} {'spectra':>7}  "
        + " ".join(f"{SHORT[n]:>9}" for n in names)
        + "  "
        + " ".join(f"{n:>7}" for n in DESIGN_NAMES)
    )
    lines = [header, "-" * len(header)]
    for cost, groups in comparison["groups"].items():
        for index, group in enumerate(groups, 1):
            first = group["values"][0]
            values = " ".join("      n/a" if first[n] is None else f"{first[n]:9.6f}" for n in names)
            design = " ".join(f"{group['designs'][0][n]:7.4f}" for n in DESIGN_NAMES)
            lines.append(
                f"{cost if index == 1 else '':<{width}} {index:>2} {group['value']:12.8g} {group['count']:>6} "
                f"{group['distinct_geometries']:>7} {group['distinct_spectra']:>7}  {values}  {design}"
            )
    columns = ", ".join(SHORT[n] for n in names)
    lines.append(
        f"value: the cost's own optimal value (a workspace cost's over its samples); designs: distinct design "
        f"vectors among its starts (relative {GEOMETRY_RTOL:g}; many = a family); spectra: distinct singular-value "
        f"spectra of M at the neutral pose (equal for designs alike up to symmetry); {columns}: the neutral-pose "
        "costs and cond(J) at the group's first design"
    )
    lines.append("")
    for pair in comparison["pairs"]:
        verdict = "is" if pair["holds"] else "is not"
        lines.append(f"the best {pair['best_of']} design {verdict} optimal for {pair['is_optimal_for']}")
    return "\n".join(lines)
