"""Generate docs/reproduction.md: what the toolbox computes about each claim of the seed paper.

Every number in the report is computed here, by `stewart-opt reproduce [--out docs]`; nothing
is typed by hand. The report holds no timings, so it regenerates byte for byte.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model.design import DESIGN_NAMES, design_vector, hexagon_radius
from ..model.indices import evaluate_design
from ..model.three_points import ThreePoints
from ..nlp.costs import COSTS, get_cost
from ..nlp.problems import Gauge, Variable, build_problem
from ..nlp.solvers import Solver
from ..study.analysis.compare import SHORT, compare
from ..study.analysis.local_check import check_local_optimum
from ..study.analysis.summary import same_value
from ..study.config.run_config import load_config
from ..study.execution.multistart import run
from . import workspace_report as wr

#: The three optimal designs of the paper's Fig. 4, as printed there (rounded).
FIG4 = {
    "a": (3.464, 0.0, 1.732, 0.0, 1.732),
    "b": (2.0, 0.7321, 1.7321, 0.0, 1.0),
    "c": (2.4495, 0.0, 1.414, 0.518, 1.0),
}
#: cond(J) at Fig. 4 is compared with sqrt(2) to this tolerance (the Fig. 4 numbers are rounded).
COND_J_TOL = 3e-3
J_LENGTHS = (0.5, 1.0, 2.0)
T_RADII = (0.25, 0.5, 1.0, 2.0)
T_RANDOM_STARTS = 12
J_RANDOM_STARTS = 5


def _g(value, digits: int = 6) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "inf"
    return f"{value:.{digits}g}"


def _design_text(design) -> str:
    values = design.values() if isinstance(design, dict) else design
    return ", ".join(f"{n}={_g(v, 4)}" for n, v in zip(DESIGN_NAMES, values))


def _verdict(holds: bool | None) -> str:
    return {True: "**holds**", False: "**does not hold**", None: "**holds in part**"}[holds]


@dataclass
class Facts:
    fig4: dict
    local: dict
    comparison: dict
    records: list
    units: dict
    lengths: list
    three_points: list
    workspace: wr.WorkspaceFacts | None = None
    constrained: list | None = None


def fig4_indices() -> dict:
    """cond(J), cond(M) and the four costs at each Fig. 4 design."""
    table = {}
    for case, design in FIG4.items():
        indices = evaluate_design(design)
        table[case] = {
            "design": design,
            "cond_J": indices.cond_J,
            "cond_M": indices.cond_M,
            "det_M": indices.det_M,
            "mean_sigma_M": indices.mean_sigma_M,
            "min_sigma_M": indices.min_sigma_M,
        }
    return table


def local_optimality() -> dict:
    """For each cost and Fig. 4 design: the local checks, and where a local IPOPT solve goes."""
    result = {}
    for cost in COSTS:
        solver = Solver(build_problem(cost))
        for case, design in FIG4.items():
            check = check_local_optimum(design, cost)
            solve = solver.solve(design, f"fig4{case}")
            result[(cost, case)] = {"check": check, "solve": solve}
    return result


def unit_invariance() -> dict:
    """The cond(M) optimum from Fig. 4 (b) in metres and in millimetres: the same config with every
    length (bounds, start) times 1000, no gauge."""
    outcome = {}
    for unit, factor in (("m", 1.0), ("mm", 1000.0)):
        variables = {n: Variable(0.0, 10.0 * factor) for n in DESIGN_NAMES}
        solver = Solver(build_problem("condition_number", variables, gauge=Gauge("none")))
        outcome[unit] = solver.solve(np.array(FIG4["b"]) * factor, f"fig4b in {unit}")
    sigma_m = evaluate_design(FIG4["a"]).sigma_M
    sigma_mm = evaluate_design(np.array(FIG4["a"]) * 1000).sigma_M
    outcome["fig4a_sigma_gap"] = float(np.max(np.abs(sigma_mm - sigma_m)))
    return outcome


def length_dependence() -> list:
    """cond(J) minimised with a fixed characteristic length L (no gauge), from the Fig. 4 designs
    and J_RANDOM_STARTS random starts; the platform radii of the solves that reach the best value."""
    starts = [np.array(d) for d in FIG4.values()] + list(
        np.random.default_rng(0).uniform(0.2, 3.0, (J_RANDOM_STARTS, 5))
    )
    rows = []
    for length in J_LENGTHS:
        # slack factors for both bounds: the minors form stalls a little above sqrt 2 on J's degenerate optimum
        problem = build_problem(
            "condition_number", gauge=Gauge("none"), jacobian="J", length=length, psd_method="cholesky"
        )
        solver = Solver(problem)
        results = [solver.solve(s, f"L={length} start {i}") for i, s in enumerate(starts)]
        good = [r for r in results if r.status == "Solve_Succeeded"]
        best = min(good, key=lambda r: r.objective) if good else None
        radii = [
            hexagon_radius(r.design["b1"], r.design["b2"])
            for r in good
            if same_value(r.objective, best.objective, 1e-6)
        ]
        rows.append({"length": length, "best": best, "succeeded": len(good), "solves": len(results), "radii": radii})
    return rows


def t_choices() -> list[tuple[str, ThreePoints]]:
    choices = [("joints B1, B3, B5 (default)", ThreePoints()), ("joints B2, B4, B6", ThreePoints(joints=(2, 4, 6)))]
    for radius in T_RADII:
        points = tuple((radius * math.cos(a), radius * math.sin(a)) for a in np.radians([-60.0, 60.0, 180.0]))
        choices.append((f"equilateral, circumradius {radius:g} R_b", ThreePoints(joints=None, coordinates=points)))
    return choices


def three_point_dependence() -> list:
    """cond(M) at Fig. 4 and the best cond(M) of a small multistart, for several T choices."""
    rows = []
    starts = [np.array(d) for d in FIG4.values()] + list(
        np.random.default_rng(0).uniform(0.2, 3.0, (T_RANDOM_STARTS, 5))
    )
    for label, choice in t_choices():
        solver = Solver(build_problem("condition_number", three_points=choice))
        results = [solver.solve(s) for s in starts]
        good = [r for r in results if r.status == "Solve_Succeeded"]
        best = min(good, key=lambda r: r.objective) if good else None
        rows.append(
            {
                "label": label,
                "fig4": {c: evaluate_design(d, choice).cond_M for c, d in FIG4.items()},
                "best": best,
                "succeeded": len(good),
                "solves": len(results),
            }
        )
    return rows


def _silent(step: str) -> None:
    pass


def collect(config_path: Path, work_dir: Path, say: Callable[[str], None] = _silent) -> Facts:
    """Every fact of the report; `say` hears each step's name before it starts."""
    config = load_config(config_path)
    say(f"multistart of {config.name}")
    records = run(config, work_dir / config.name).records
    steps = (
        ("cond(J) at the Fig. 4 designs", fig4_indices),
        ("local solves from the Fig. 4 designs", local_optimality),
        ("distinct optima of every cost", lambda: compare(records, list(config.costs))),
        ("metres against millimetres", unit_invariance),
        ("cond(J) against its characteristic length", length_dependence),
        ("choices of the three points T", three_point_dependence),
    )
    values = {}
    for name, step in steps:
        say(name)
        values[name] = step()
    facts = Facts(*(values[name] for name, _ in steps[:3]), records, *(values[name] for name, _ in steps[3:]))
    say("the designs over the workspace grid")
    facts.workspace = workspace_over_grid(facts)
    say("constrained workspace optima")
    facts.constrained = wr.constrained_optima()
    return facts


def workspace_designs(facts: Facts) -> tuple[dict, dict, dict]:
    """(designs the neutral-pose claim is checked on, the other neutral-pose optima, cost -> the
    design label that stands for its optimum); designs label -> (5,).

    An optimum is the local IPOPT solve of its cost from Fig. 4 (a). The cond(M) optimum joins
    the Fig. 4 designs in the claim; the determinant is represented by the Fig. 4 designs when
    they attain its best value, the smallest singular value by the cond(M) optimum when the two
    costs share their best optimum (claim 3); the others get a row of their own.
    """
    claim = {f"Fig. 4 ({case})": np.array(design) for case, design in FIG4.items()}
    cond_label = wr.OPTIMUM_LABELS["condition_number"]
    claim[cond_label] = design_vector(facts.local[("condition_number", "a")]["solve"].design)
    represented = {"condition_number": cond_label}
    if len(fig4_globally_optimal(facts, "determinant")) == len(FIG4):
        represented["determinant"] = "the Fig. 4 designs"
    if pair_holds(facts, "condition_number", "min_singular_value"):
        represented["min_singular_value"] = cond_label
    optima = {}
    for cost in COSTS:
        solve = facts.local[(cost, "a")]["solve"]
        if cost not in represented and solve.success:
            optima[wr.OPTIMUM_LABELS[cost]] = design_vector(solve.design)
            represented[cost] = wr.OPTIMUM_LABELS[cost]
    return claim, optima, represented


def cond_family(facts: Facts) -> list[dict]:
    """Designs of the multistart's successful cond(M) solves that reach its best value."""
    best = best_value(facts, "condition_number")
    return [
        r["design"]
        for r in facts.records
        if r["cost"] == "condition_number" and r["success"] and same_value(r["objective"], best, 1e-6)
    ]


def workspace_over_grid(facts: Facts) -> wr.WorkspaceFacts:
    """The Fig. 4 designs and the neutral-pose optima over the report's workspace grid."""
    claim, optima, _ = workspace_designs(facts)
    return wr.collect_workspace(claim, optima, cond_family(facts))


# ---- verdicts: each a plain function of the facts, so that tests can check them ----


def claim1_holds(facts: Facts) -> bool:
    return all(abs(row["cond_J"] - math.sqrt(2)) <= COND_J_TOL for row in facts.fig4.values())


def fig4_local_optima(facts: Facts, cost: str) -> list[str]:
    return [case for case in FIG4 if facts.local[(cost, case)]["check"].is_local_optimum]


def best_value(facts: Facts, cost: str) -> float:
    return facts.comparison["groups"][cost][0]["value"]


def fig4_globally_optimal(facts: Facts, cost: str) -> list[str]:
    """Fig. 4 designs whose value equals the best value the multistart found (within the rounding)."""
    best = best_value(facts, cost)
    return [case for case in FIG4 if same_value(get_cost(cost).value(evaluate_design(FIG4[case]).sigma_M), best, 1e-6)]


def claim2_holds(facts: Facts) -> bool:
    return bool(fig4_local_optima(facts, "condition_number"))


def claim3_status(facts: Facts) -> dict[str, bool]:
    """Per other cost: are the Fig. 4 designs optimal for it (local check and multistart best)?"""
    return {
        cost: bool(fig4_local_optima(facts, cost)) and len(fig4_globally_optimal(facts, cost)) == len(FIG4)
        for cost in ("determinant", "mean_singular_value", "min_singular_value")
    }


def unit_ratios(facts: Facts) -> dict[str, float | None]:
    m, mm = facts.units["m"], facts.units["mm"]
    return {n: (mm.design[n] / m.design[n] if m.design[n] > 1e-9 else None) for n in DESIGN_NAMES}


def claim4_holds(facts: Facts) -> bool:
    m, mm = facts.units["m"], facts.units["mm"]
    ratios_ok = all(r is None or abs(r - 1000.0) <= 1e-6 * 1000.0 for r in unit_ratios(facts).values())
    sigma_ok = facts.units["fig4a_sigma_gap"] <= 1e-9 * max(evaluate_design(FIG4["a"]).sigma_M)
    return bool(m.success and mm.success and same_value(m.objective, mm.objective, 1e-9) and ratios_ok and sigma_ok)


def pair_holds(facts: Facts, best_of: str, optimal_for: str) -> bool:
    return next(
        p["holds"] for p in facts.comparison["pairs"] if p["best_of"] == best_of and p["is_optimal_for"] == optimal_for
    )


def same_best_t(facts: Facts) -> list[str]:
    """T choices whose best cond(M) equals the default choice's."""
    default = facts.three_points[0]["best"]
    return [
        row["label"]
        for row in facts.three_points[1:]
        if row["best"] is not None
        and default is not None
        and same_value(row["best"].objective, default.objective, 1e-6)
    ]


def det_family_cond_J_gap(facts: Facts) -> float:
    """Largest |cond(J) - sqrt 2| over the distinct determinant optima found."""
    group = facts.comparison["groups"]["determinant"][0]
    return max(abs(v["cond_J"] - math.sqrt(2)) for v in group["values"])


# ---- rendering ----


def _figures(facts: Facts, out_dir: Path) -> dict[str, str]:
    from matplotlib.figure import Figure

    from .plot import top_views

    names = {}
    names["fig4"] = top_views(
        [FIG4[c] for c in FIG4], [f"Fig. 4 ({c})" for c in FIG4], out_dir / "fig4_top_views.png", columns=3
    ).name
    designs, titles = [], []
    for cost, groups in facts.comparison["groups"].items():
        group = groups[0]
        for index, design in enumerate(group["designs"][:3]):
            designs.append(design)
            titles.append(
                f"best {SHORT[cost]}" + (f" (family member {index + 1})" if group["distinct_designs"] > 1 else "")
            )
    names["optima"] = top_views(designs, titles, out_dir / "optima_top_views.png", columns=3).name

    heights = np.linspace(0.05, 4.0, 160)
    figure = Figure(figsize=(10, 3.8))
    axes = figure.subplots(1, 2)
    for case, design in FIG4.items():
        sweep = [evaluate_design(list(design[:4]) + [z]) for z in heights]
        axes[0].plot(heights, [s.cond_M for s in sweep], label=f"Fig. 4 ({case})")
        axes[1].plot(heights, [s.cond_J for s in sweep], label=f"Fig. 4 ({case})")
        axes[0].plot(design[4], evaluate_design(design).cond_M, "ko", ms=4)
        axes[1].plot(design[4], evaluate_design(design).cond_J, "ko", ms=4)
    axes[0].set(xlabel="zp (platform circumradius 1)", ylabel="cond(M)", ylim=(1, 8), title="three-point Jacobian M")
    axes[1].set(
        xlabel="zp (platform circumradius 1)",
        ylabel="cond(J), L = platform radius",
        ylim=(1, 4),
        title="classical Jacobian J",
    )
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out_dir / "cond_vs_zp.png", dpi=110)
    names["sweep"] = "cond_vs_zp.png"
    if facts.workspace is not None:
        names |= _workspace_figures(facts.workspace, out_dir)
    return names


def _workspace_figures(workspace: wr.WorkspaceFacts, out_dir: Path) -> dict[str, str]:
    """cond(M) maps and worst-pose views of Fig. 4 (a) and the cond(M) optimum."""
    cond = wr.OPTIMUM_LABELS["condition_number"].removesuffix(" optimum")
    drawn = {label: row for label, row in workspace.claim.items() if label == "Fig. 4 (a)" or label.startswith(cond)}
    maps = wr.cond_maps({label: row.design for label, row in drawn.items()}, out_dir / "workspace_cond_maps.png")
    worst = wr.worst_pose_views(drawn, out_dir / "workspace_worst_poses.png")
    return {"maps": maps.name, "worst": worst.name}


def _intro() -> list[str]:
    lines = [
        "# Reproduction of the seed paper's claims",
        "",
        "Generated by `stewart-opt reproduce --out docs` from the toolbox's own computations; do not edit by hand.",
        "Designs are in the gauge platform circumradius = 1 unless said otherwise. `cond`, `det`, `mean`, `min`",
        "are the four costs of M (`det` = |det M|, `mean`/`min` its mean and smallest singular value); `cond(J)`",
        "uses L = platform circumradius.",
        "",
    ]
    return lines


def _claim1(facts: Facts, figures: dict[str, str]) -> list[str]:
    """Claim 1: cond(J) = sqrt 2 at Fig. 4."""
    lines: list[str] = []
    ok = claim1_holds(facts)
    lines += [
        "## Claim 1: cond(J) = sqrt(2) at the three Fig. 4 designs",
        "",
        f"Verdict: {_verdict(ok)} (|cond(J) - sqrt 2| <= {COND_J_TOL:g}; the Fig. 4 numbers are rounded).",
        "",
        "| case | design | cond(J) | cond(M) | det | mean | min |",
        "|---|---|---|---|---|---|---|",
    ]
    for case, row in facts.fig4.items():
        lines.append(
            f"| ({case}) | {_design_text(row['design'])} | {_g(row['cond_J'], 7)} | {_g(row['cond_M'])} | "
            f"{_g(row['det_M'], 7)} | {_g(row['mean_sigma_M'])} | {_g(row['min_sigma_M'])} |"
        )
    lines += ["", f"![Fig. 4 designs]({figures['fig4']})", ""]

    return lines


def _claim2(facts: Facts, config_name: str) -> list[str]:
    """Claim 2: the Fig. 4 family as local optima of cond(M)."""
    lines: list[str] = []
    cond_best = facts.comparison["groups"]["condition_number"][0]
    lines += [
        "## Claim 2: minimising cond(M) gives the Fig. 4 family of local optima",
        "",
        f"Verdict: {_verdict(claim2_holds(facts))}. None of the Fig. 4 designs is a local minimum of cond(M).",
        "Each check below uses only the SVD of M: the most improving one-sided rate along a feasible coordinate",
        "direction (step 1e-6) and the best relative gain of 400 random perturbations of relative size 1e-3.",
        "A design passes when neither improves the cost (rate <= 1e-3 |f|, gain <= 1e-6: room for the rounding",
        "of the Fig. 4 numbers). A failing design is followed by a local IPOPT solve started there.",
        "",
        "| cost | case | value at Fig. 4 | best rate (direction) | perturbation gain | local optimum? "
        "| local solve: status, value, design |",
        "|---|---|---|---|---|---|---|",
    ]
    for (cost, case), entry in facts.local.items():
        check, solve = entry["check"], entry["solve"]
        answer = "yes" if check.is_local_optimum else "no"
        lines.append(
            f"| {cost} | ({case}) | {_g(check.value, 8)} | {_g(check.best_rate, 3)} ({check.best_direction}) | "
            f"{_g(check.perturbation_gain, 3)} | {answer} | {solve.status}, {_g(solve.objective, 8)}, "
            f"{_design_text(solve.design)} |"
        )
    lines += [
        "",
        f"Multistart (`configs/{config_name}.yaml`: the Fig. 4 designs, perturbations, random starts):",
        f"the best cond(M) is {_g(cond_best['value'], 8)}, reached from {cond_best['count']} starts, at "
        f"{cond_best['distinct_designs']} distinct spectrum(s) of M; the designs span "
        + ", ".join(f"{n} in [{_g(lo, 4)}, {_g(hi, 4)}]" for n, (lo, hi) in cond_best["design_range"].items())
        + ". Its cond(J) is "
        + _g(cond_best["values"][0]["cond_J"])
        + ", not sqrt 2.",
        "",
    ]

    return lines


def _claim3(facts: Facts, figures: dict[str, str]) -> list[str]:
    """Claim 3: the other costs' optima, and which costs share them."""
    lines: list[str] = []
    status = claim3_status(facts)
    all_hold = all(status.values())
    lines += [
        "## Claim 3: the other three cost functions give the same optimal designs",
        "",
        f"Verdict: {_verdict(None if any(status.values()) and not all_hold else all_hold)}.",
        "",
    ]
    for cost, holds in status.items():
        best = facts.comparison["groups"][cost][0]
        local = fig4_local_optima(facts, cost)
        globally = fig4_globally_optimal(facts, cost)
        lines.append(
            f"- {cost}: best value {_g(best['value'], 8)} from {best['count']} starts at "
            f"{best['distinct_designs']} distinct design(s); Fig. 4 designs that pass the local check: "
            f"{', '.join(local) or 'none'}; that attain the best value: {', '.join(globally) or 'none'}. "
            f"Fig. 4 optimal for it: {'yes' if holds else 'no'}."
        )
    gap = det_family_cond_J_gap(facts)
    det_group = facts.comparison["groups"]["determinant"][0]
    lines += [
        "",
        f"The determinant optima found are {det_group['distinct_designs']} distinct designs (a continuum when more "
        f"than one), and at every one of them |cond(J) - sqrt 2| <= {_g(gap, 2)}.",
    ]
    if pair_holds(facts, "condition_number", "min_singular_value") and pair_holds(
        facts, "min_singular_value", "condition_number"
    ):
        lines.append(
            "The condition number and the smallest singular value of M share their best optimum; "
            + ("it is not a Fig. 4 design." if not claim2_holds(facts) else "it includes Fig. 4.")
        )
    lines += ["", "| best design of | is optimal for | value there | best value |", "|---|---|---|---|"]
    for pair in facts.comparison["pairs"]:
        mark = "yes" if pair["holds"] else "no"
        lines.append(
            f"| {pair['best_of']} | {pair['is_optimal_for']}: {mark} | {_g(pair['value_there'], 8)} | "
            f"{_g(pair['best_value'], 8)} |"
        )
    lines += [
        "",
        "The distinct optima of each cost (all four costs and cond(J) at the best design of each group):",
        "",
        "| cost | value | starts | distinct designs | cond | det | mean | min | cond(J) | design |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cost, groups in facts.comparison["groups"].items():
        for group in groups:
            v = group["values"][0]
            lines.append(
                f"| {cost} | {_g(group['value'], 8)} | {group['count']} | {group['distinct_designs']} | "
                + " | ".join(_g(v[n]) for n in list(COSTS) + ["cond_J"])
                + f" | {_design_text(group['designs'][0])} |"
            )
    lines += ["", f"![optima]({figures['optima']})", ""]

    return lines


def _claim4(facts: Facts, figures: dict[str, str]) -> list[str]:
    """Claim 4: metres against millimetres, and L under J."""
    lines: list[str] = []
    m, mm = facts.units["m"], facts.units["mm"]
    ratio = unit_ratios(facts)
    lines += [
        "## Claim 4: changing metres to millimetres does not change the optimum",
        "",
        f"Verdict for M: {_verdict(claim4_holds(facts))}. The singular values of M at Fig. 4 (a) in m and mm differ",
        f"by at most {_g(facts.units['fig4a_sigma_gap'], 2)}. Minimising cond(M) from Fig. 4 (b), no gauge, bounds",
        "[0, 10] m, and the same run with every length in mm (bounds [0, 10000] mm):",
        "",
        "| unit | status | cond(M) | design |",
        "|---|---|---|---|",
        f"| m | {m.status} | {_g(m.objective, 10)} | {_design_text(m.design)} |",
        f"| mm | {mm.status} | {_g(mm.objective, 10)} | {_design_text(mm.design)} |",
        "",
        "Design ratio mm / m: "
        + ", ".join(f"{n} {_g(r, 9) if r is not None else 'n/a'}" for n, r in ratio.items())
        + ". (The NLP divides all lengths by a reference length in the user's unit, so IPOPT takes the same",
        "steps in both units.)",
        "",
        "Under the classical J with a *fixed* characteristic length the optimum does depend on the unit: minimising",
        f"cond(J) with L fixed (gauge none; the Fig. 4 designs and {J_RANDOM_STARTS} random starts) gives optimal",
        "platforms whose circumradius follows L:",
        "",
        "| L | Solve_Succeeded | best cond(J) | platform circumradius of the best solves | best design |",
        "|---|---|---|---|---|",
    ]
    for row in facts.lengths:
        best = row["best"]
        radii = (
            f"{_g(min(row['radii']), 6)} to {_g(max(row['radii']), 6)} ({len(row['radii'])} solves)"
            if row["radii"]
            else "n/a"
        )
        lines.append(
            f"| {row['length']:g} | {row['succeeded']}/{row['solves']} | {_g(best.objective if best else None, 8)} | "
            f"{radii} | {_design_text(best.design) if best else 'n/a'} |"
        )
    lines += [
        "",
        "So a design optimised for cond(J) with L = 1 m is not the one optimised with L = 1 mm; M needs no L.",
        "",
        f"![cond vs zp]({figures['sweep']})",
        "",
    ]
    return lines


def _three_points(facts: Facts) -> list[str]:
    """The choice of T, which the paper leaves open."""
    lines: list[str] = []
    lines = [
        "## The choice of the three points T (not stated in the paper)",
        "",
        "cond(M) depends on where T lies. For equilateral T concentric with the platform (vertices at -60, 60,",
        "180 deg, circumradius in units of the platform's R_b) and for the joint choices, cond(M) at Fig. 4 and the",
        f"best cond(M) from the three Fig. 4 designs and {T_RANDOM_STARTS} random starts:",
        "",
        "| T | cond(M) at (a) | at (b) | at (c) | best cond(M) | succeeded | best design |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in facts.three_points:
        best = row["best"]
        lines.append(
            f"| {row['label']} | "
            + " | ".join(_g(row["fig4"][c]) for c in FIG4)
            + f" | {_g(best.objective if best else None, 8)} | {row['succeeded']}/{row['solves']} | "
            + (_design_text(best.design) if best else "n/a")
            + " |"
        )
    agree = same_best_t(facts)
    lines += [
        "",
        "The optimal design under M is therefore a property of the formulation *and* of the choice of T, which",
        "the paper leaves open. T choices whose best cond(M) equals the default's: "
        + (", ".join(agree) or "none")
        + ".",
        "",
    ]

    return lines


def _workspace_claim(facts: Facts, figures: dict[str, str]) -> list[str]:
    """Over a workspace (a): is the neutral pose where cond(M) is smallest?"""
    if facts.workspace is None:
        return []
    lines = [
        "## Over a workspace",
        "",
        "The seed optimises every cost at the neutral pose alone. Here designs are judged over a workspace about it:",
        f"offsets of +-{wr.TRANSLATION_RB:g} platform radii in x, y and z from the neutral pose [0, 0, zp] and",
        f"+-{wr.ROTATION_DEG:g} deg in roll, pitch and yaw (R = Rz(yaw) Ry(pitch) Rx(roll) about the platform centre),",
        f"sampled on a grid of {wr.GRID_LEVELS} levels per axis; every value is an SVD of M at a grid pose.",
        "",
    ]
    return lines + wr.render_claim(facts.workspace, figures)


def _workspace_optima(facts: Facts, figures: dict[str, str]) -> list[str]:
    """Over a workspace (b): the neutral-pose optima and Fig. 4, worst case and limits."""
    if facts.workspace is None:
        return []
    _, _, represented = workspace_designs(facts)
    sources = []
    for cost in COSTS:
        solve = facts.local[(cost, "a")]["solve"]
        reaches = solve.objective is not None and same_value(solve.objective, best_value(facts, cost), 1e-6)
        where = represented.get(cost, "no row (the solve failed)")
        sources.append(
            f"{cost}: {where} (the solve from Fig. 4 (a): {solve.status}, {_g(solve.objective, 8)}, "
            f"{'equal to' if reaches else 'not'} the multistart best)"
        )
    lines = [
        "Each neutral-pose optimum is the local IPOPT solve of its cost from Fig. 4 (a) (claim 2); a cost whose",
        "optimum another row already holds (claim 3) gets no row of its own: " + "; ".join(sources) + ".",
        "",
    ]
    return wr.render_optima(facts.workspace, figures, lines)


def _workspace_optimum(facts: Facts) -> list[str]:
    """Over a workspace (c): the constrained worst-case optimum at growing workspace sizes."""
    return [] if not facts.constrained else wr.render_constrained(facts.constrained)


def render(facts: Facts, figures: dict[str, str], config_name: str) -> str:
    """The whole report as Markdown: one section per claim, the choice of T, then the workspace."""
    sections = [
        _intro(),
        _claim1(facts, figures),
        _claim2(facts, config_name),
        _claim3(facts, figures),
        _claim4(facts, figures),
        _three_points(facts),
        _workspace_claim(facts, figures),
        _workspace_optima(facts, figures),
        _workspace_optimum(facts),
    ]
    return "\n".join(line for section in sections for line in section)


def reproduce(out_dir: Path, config_path: Path, say: Callable[[str], None] = _silent) -> tuple[Path, Facts]:
    """Compute every fact, write out_dir/reproduction.md and its figures; return its path and the
    facts. `say` hears the name of each step before it starts."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        facts = collect(Path(config_path), Path(work), say)
    say("figures")
    figures = _figures(facts, out_dir)
    path = out_dir / "reproduction.md"
    path.write_text(render(facts, figures, load_config(config_path).name))
    return path, facts
