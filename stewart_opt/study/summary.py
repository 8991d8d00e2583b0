"""Per-cost summary of a run's records: best objective, its design, how many starts reach it."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from ..model.design import DESIGN_NAMES
from ..nlp.costs import get_cost

#: Two objectives within this relative gap count as the same optimum.
SAME_VALUE_RTOL = 1e-6


@dataclass(frozen=True)
class CostSummary:
    cost: str
    best: dict | None  # the best successful record (or best of all if none succeeded)
    reached: int  # successful solves within SAME_VALUE_RTOL of the best
    solves: int
    statuses: dict[str, int]


def same_value(a: float, b: float, rtol: float = SAME_VALUE_RTOL) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


def summarise(records: list[dict], costs: list[str]) -> list[CostSummary]:
    """One CostSummary per cost, in the given order."""
    summaries = []
    for name in costs:
        cost = get_cost(name)
        mine = [r for r in records if r["cost"] == name]
        valued = [r for r in mine if r["objective"] is not None]
        pool = [r for r in valued if r["success"]] or valued
        best = None
        for record in pool:
            if best is None or cost.better(record["objective"], best["objective"]):
                best = record
        reached = (
            0
            if best is None
            else sum(1 for r in valued if r["success"] and same_value(r["objective"], best["objective"]))
        )
        summaries.append(CostSummary(name, best, reached, len(mine), dict(Counter(r["status"] for r in mine))))
    return summaries


def format_table(summaries: list[CostSummary]) -> str:
    """A readable table: one line per cost, then its statuses."""
    header = f"{'cost':<20} {'best':>12} {'reached':>9}  " + " ".join(f"{n:>7}" for n in DESIGN_NAMES)
    lines = [header, "-" * len(header)]
    for s in summaries:
        if s.best is None:
            lines.append(f"{s.cost:<20} {'n/a':>12} {0:>4}/{s.solves:<4}")
        else:
            design = " ".join(f"{s.best['design'][n]:7.4f}" for n in DESIGN_NAMES)
            lines.append(f"{s.cost:<20} {s.best['objective']:12.8g} {s.reached:>4}/{s.solves:<4}  {design}")
        lines.append("    " + ", ".join(f"{status}: {n}" for status, n in sorted(s.statuses.items())))
    return "\n".join(lines)
