"""Per-cost summary of a run's records: best objective, its design, how many starts reach it.

Only verified successes (the solver converged, the SVD value agrees with the NLP's, the design is
not singular) count: the best design is the best of those, or none.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass

from ...model.design import DESIGN_NAMES
from ...nlp.active import INFEASIBLE
from ...nlp.solvers import not_converged
from ..records.run_records import best_records, minimised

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
    #: a workspace cost's value at the best design over the samples and the verify grid
    verified: float | None = None
    #: design_warnings of the best record
    warnings: tuple[str, ...] = ()

    @property
    def succeeded(self) -> int:
        return self.solves - sum(self.failures.values())


def same_value(a: float, b: float, rtol: float = SAME_VALUE_RTOL) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


def _failure(record: dict) -> str | None:
    if record.get("success"):
        return None
    failure = record.get("failure") or not_converged(record.get("status"))
    if record.get("status") == INFEASIBLE:
        # a limit's reach without its pose: symmetric optima reach one value at mirrored poses,
        # and the summary says it once (each record names its pose)
        failure = re.sub(r" \(pose [^)]*\)", "", failure)
    return failure


#: A short side below this share of its long side makes the joints of a pair one joint.
COINCIDENT_RTOL = 1e-6


def design_warnings(record: dict) -> list[str]:
    """What a best design hides behind its success: joints of a pair that coincide (a2 or b2 at 0,
    a 3-3 platform) and legs that touch somewhere in the workspace, each with what prevents it."""
    design, warnings = record.get("design") or {}, []
    for short, long, where in (("a2", "a1", "base"), ("b2", "b1", "platform")):
        if short in design and long in design and design[short] <= COINCIDENT_RTOL * max(design[long], 1e-300):
            warnings.append(
                f"the {where} joints of each pair coincide ({short} = {design[short]:.3g}): "
                f"a lower bound (variables: {short}: {{lower: ...}}) keeps them apart"
            )
    clearance = (record.get("workspace") or {}).get("min_clearance")
    scale = max(design.get("a1", 0.0), design.get("b1", 0.0), 1e-300)
    if clearance is not None and clearance <= COINCIDENT_RTOL * scale:
        warnings.append(
            f"legs touch in the workspace (least clearance {clearance:.3g}): "
            "constraints: {leg_clearance: ...} keeps them apart"
        )
    return warnings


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
        record = None if top is None else _record_of(mine, top)
        summaries.append(
            CostSummary(
                name,
                top,
                reached,
                len(mine),
                dict(Counter(r["status"] for r in mine)),
                dict(failures.most_common()),
                "minimise" if minimised(name) else "maximise",
                None if record is None or "workspace" not in record else record.get("verified_objective"),
                () if record is None else tuple(design_warnings(record)),
            )
        )
    return summaries


def _record_of(records: list[dict], top: dict) -> dict:
    """The record behind a best entry {start, objective, design}, among one cost's records."""
    for record in records:
        if (
            record.get("success")
            and record.get("start") == top.get("start")
            and record.get("design") == top.get("design")
        ):
            return record
    return top


def certified_line(best: dict) -> str:
    """The certified worst value beside the sampled one, for a best record with a `certified` key."""
    certified = best["certified"]
    name = "cond_J" if "cond_J" in certified else "cond_M"
    upper = certified[name]["upper"]
    bound = "not certified (singular pose not excluded)" if upper is None else f"<= {upper:.6g}"
    feasible = {True: "all constraints proven", False: "constraints not all proven", None: "no constraints"}
    return (
        f"certified {certified.get('covers', 'over the box')}: {name.replace('_', '(')}) {bound}, "
        f"sampled worst {best.get('sampled_worst')}, "
        f"{feasible[best.get('certified_feasible')]} ({certified['boxes']} boxes, {certified['status']})"
    )


def format_table(summaries: list[CostSummary]) -> str:
    """A readable table: one line per cost (best value, min or max), then its failures by reason."""
    labels = [f"{s.cost} ({'min' if s.sense == 'minimise' else 'max'})" for s in summaries]
    width = max([26] + [len(label) for label in labels])
    header = f"{'cost':<{width}} {'best':>12} {'reached':>9}  " + " ".join(f"{n:>7}" for n in DESIGN_NAMES)
    lines = [header, "-" * len(header)]
    for label, s in zip(labels, summaries):
        if s.best is None:
            lines.append(f"{label:<{width}} {'n/a':>12} {0:>4}/{s.solves:<4}  no solve succeeded")
        else:
            design = " ".join(f"{s.best['design'][n]:7.4f}" for n in DESIGN_NAMES)
            lines.append(f"{label:<{width}} {s.best['objective']:12.8g} {s.reached:>4}/{s.solves:<4}  {design}")
            if s.verified is not None:
                lines.append(
                    f"    best on the samples {s.best['objective']:.8g}; over samples and verify grid "
                    f"{s.verified:.8g} (verified_objective)"
                )
            lines.extend(f"    warning: {w}" for w in s.warnings)
        lines.append("    solver status: " + ", ".join(f"{status} {n}" for status, n in sorted(s.statuses.items())))
        if s.best is not None and s.best.get("certified") is not None:
            lines.append("    " + certified_line(s.best))
        for reason, count in s.failures.items():
            lines.append(f"    {count} not a success: {reason[:160]}")
    lines.append(
        f"reached: solves that succeeded (verified by SVD) and end within a relative {SAME_VALUE_RTOL:g} "
        "of the best value; min / max: the cost is minimised / maximised"
    )
    if any(s.verified is not None for s in summaries):
        lines.append(
            "a workspace cost's best is its value over the samples (the NLP's poses); verified_objective "
            "is over the samples and the verify grid"
        )
    return "\n".join(lines)
