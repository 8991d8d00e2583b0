"""Per-cost summary of a run's records: best objective, its design, how many starts reach it.

Only verified successes (IPOPT converged, the SVD value agrees with the NLP's, the design is
not singular) count: the best design is the best of those, or none.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from ..model.design import DESIGN_NAMES
from .records import best_records, minimised

#: Two objectives within this relative gap count as the same optimum.
SAME_VALUE_RTOL = 1e-6


@dataclass(frozen=True)
class CostSummary:
    cost: str
    best: dict | None  # the best verified success {start, objective, design}, None if none succeeded
    reached: int  # verified successes within SAME_VALUE_RTOL of the best
    solves: int
    statuses: dict[str, int]
    #: why solves are not successes, by count (the records' `failure`)
    failures: dict[str, int]
    sense: str = "minimise"

    @property
    def succeeded(self) -> int:
        return self.solves - sum(self.failures.values())


def same_value(a: float, b: float, rtol: float = SAME_VALUE_RTOL) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


def _failure(record: dict) -> str | None:
    if record.get("success"):
        return None
    return record.get("failure") or f"IPOPT did not converge ({record.get('status')})"


def summarise(records: list[dict], costs: list[str]) -> list[CostSummary]:
    """One CostSummary per cost, in the given order."""
    best = best_records(records, costs)
    summaries = []
    for name in costs:
        mine = [r for r in records if r["cost"] == name]
        top = best[name]
        reached = (
            0 if top is None else sum(1 for r in mine if r["success"] and same_value(r["objective"], top["objective"]))
        )
        failures = Counter(reason for reason in map(_failure, mine) if reason is not None)
        summaries.append(
            CostSummary(
                name,
                top,
                reached,
                len(mine),
                dict(Counter(r["status"] for r in mine)),
                dict(failures.most_common()),
                "minimise" if minimised(name) else "maximise",
            )
        )
    return summaries


def certified_line(best: dict) -> str:
    """The certified worst value beside the sampled one, for a best record with a `certified` key."""
    certified = best["certified"]
    name = next(key for key in certified if key.startswith("cond_"))
    upper = certified[name]["upper"]
    bound = "not certified (singular pose not excluded)" if upper is None else f"<= {upper:.6g}"
    feasible = {True: "all constraints proven", False: "constraints not all proven", None: "no constraints"}
    return (
        f"certified over the box: {name.replace('_', '(')}) {bound}, sampled worst {best.get('sampled_worst')}, "
        f"{feasible[best.get('certified_feasible')]} ({certified['boxes']} boxes, {certified['status']})"
    )


def format_table(summaries: list[CostSummary]) -> str:
    """A readable table: one line per cost (best value, min or max), then its failures by reason."""
    header = f"{'cost':<26} {'best':>12} {'reached':>9}  " + " ".join(f"{n:>7}" for n in DESIGN_NAMES)
    lines = [header, "-" * len(header)]
    for s in summaries:
        label = f"{s.cost} ({'min' if s.sense == 'minimise' else 'max'})"
        if s.best is None:
            lines.append(f"{label:<26} {'n/a':>12} {0:>4}/{s.solves:<4}  no solve succeeded")
        else:
            design = " ".join(f"{s.best['design'][n]:7.4f}" for n in DESIGN_NAMES)
            lines.append(f"{label:<26} {s.best['objective']:12.8g} {s.reached:>4}/{s.solves:<4}  {design}")
        lines.append("    IPOPT: " + ", ".join(f"{status} {n}" for status, n in sorted(s.statuses.items())))
        if s.best is not None and s.best.get("certified") is not None:
            lines.append("    " + certified_line(s.best))
        for reason, count in s.failures.items():
            lines.append(f"    {count} not a success: {reason[:160]}")
    lines.append(
        f"reached: solves that succeeded (verified by SVD) and end within a relative {SAME_VALUE_RTOL:g} "
        "of the best value; min / max: the cost is minimised / maximised"
    )
    return "\n".join(lines)
