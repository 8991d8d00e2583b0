"""Benchmark: the trade-off front between worst cond(M) and the actuator stroke ratio over a fixed
workspace, by the epsilon-constraint method (the workspace solver) against pymoo's NSGA-II.

Epsilon-constraint: for each bound rho on the stroke ratio (every leg's max / min length over
the workspace), minimise the worst cond(M) subject to it (the workspace solver, exchange method),
bounds loosest first: the first from a few seeded starts, each next one from the optimum of the
looser bound before (continuation), and from the seeded starts too where that fails; each bound
gives one point of the front. NSGA-II: the same two
objectives over the same sample poses and the same bounds on the design, with the gauge
(platform radius 1) applied by scaling each candidate, for the same wall time. Both fronts are
judged alike: every design is re-evaluated by SVD over the samples and the verify grid, and the
hypervolume of the non-dominated points (pymoo's HV, against REFERENCE) is compared, with the
time each method needs to reach 99% of the better final hypervolume. Speed is reported, never
asserted.
"""

from __future__ import annotations

import time

import numpy as np

from ..model.design import DESIGN_NAMES, hexagon_radius
from ..model.workspace import sample_offsets, verify_offsets
from ..model.workspace_indices import evaluate_over_poses
from ..study.config.run_config import RunConfig, parse_config
from ..study.execution.backends import Progress
from ..study.records.sweep_tables import non_dominated

#: The fixed workspace: offsets from the neutral pose (platform radius 1), its corners sampled.
WORKSPACE = {
    "translation": {"x": [-0.2, 0.2], "z": [-0.2, 0.2]},
    "rotation_deg": {"yaw": [-10, 10]},
    "samples": "corners",
    "verify": {"grid": 3},
}
#: Bounds on the design (platform radius 1): the short sides kept >= 0.2 so that the joints of a
#: pair stay apart (configs/workspace_demo.yaml).
VARIABLES = {
    "a1": {"lower": 0.5, "upper": 4.0},
    "a2": {"lower": 0.2, "upper": 4.0},
    "b1": {"lower": 0.5, "upper": 4.0},
    "b2": {"lower": 0.2, "upper": 4.0},
    "zp": {"lower": 0.5, "upper": 4.0},
}
#: The stroke-ratio bounds of the epsilon-constraint method, loosest first: the front grows from
#: the unconstrained end (1.5: the optimum's own ratio, 1.48), and each bound starts from the
#: optimum of the one before (continuation), a point just outside its feasible set. Spaced more
#: closely where worst cond(M) climbs fast: 3.0 at 1.5, 4.9 at 1.16, 8.7 at 1.14, 21 at 1.12
#: (past the reference point's 20, so the front's hypervolume ends there).
RATIOS = (1.5, 1.45, 1.4, 1.35, 1.3, 1.26, 1.22, 1.19, 1.17, 1.16, 1.15, 1.145, 1.14, 1.135, 1.13, 1.125)
#: Hypervolume reference point (worst cond(M), stroke ratio), both minimised: the front runs from
#: stroke ratio about 1.04 (long legs, cond(M) over 100) to about 1.48 (the unconstrained optimum).
REFERENCE = (20.0, 1.6)
#: Share of the best hypervolume that counts as reached.
REACHED = 0.99
COST = "worst_condition_number"
#: An objective value standing for a singular or invalid design.
INVALID = 1e6


def front_config(ratio: float | None, starts: int, seed: int) -> RunConfig:
    """The run config of one epsilon-constraint point (ratio None: no stroke constraint)."""
    raw = {
        "name": "front",
        "variables": VARIABLES,
        "costs": [COST],
        "workspace": WORKSPACE,
        "random_starts": {"count": starts, "seed": seed},
    }
    if ratio is not None:
        raw["constraints"] = {"stroke_ratio": ratio}
    return parse_config(raw, "front benchmark")


def judge(design, config: RunConfig) -> tuple[float, float]:
    """(worst cond(M), stroke ratio) of a design (5,) by SVD over the samples and the verify grid."""
    offsets = np.vstack([sample_offsets(config.workspace), verify_offsets(config.workspace)])
    indices = evaluate_over_poses(np.asarray(design, dtype=float), offsets, config.three_points)
    cond, stroke = indices.worst_cond_M, float(np.max(indices.stroke_ratio))
    return (cond if np.isfinite(cond) else INVALID), (stroke if np.isfinite(stroke) else INVALID)


def hypervolume(points) -> float:
    """Hypervolume (pymoo) of the non-dominated points (n, 2) against REFERENCE; 0 for none."""
    from pymoo.indicators.hv import HV

    points = np.asarray(points, dtype=float).reshape(-1, 2)
    inside = points[np.all(points < np.array(REFERENCE), axis=1)]
    if not len(inside):
        return 0.0
    front = inside[non_dominated(inside, ("min", "min"))]
    return float(HV(ref_point=np.array(REFERENCE))(front))


def epsilon_constraint(starts: int, seed: int, progress: bool = True) -> dict:
    """Every bound of RATIOS, the first from `starts` seeded starts, each next one from the
    previous bound's optimum and, where that fails, from the seeded starts; the best verified
    success per bound.

    Returns points [(cond, stroke)] as judged, the designs, per-bound statuses, the history
    [(elapsed s, hypervolume of the points so far)] and solve_s, the method's wall time.
    """
    from ..nlp.workspace import WorkspaceSolver

    began, judging = time.perf_counter(), 0.0  # the judging is the benchmark's, not the method's
    points, designs, history, bounds = [], [], [], []
    bar = Progress(len(RATIOS) + starts - 1, "epsilon-constraint", progress)
    for ratio in RATIOS:
        config = front_config(ratio, starts, seed)
        solver = WorkspaceSolver.from_config(config, COST)
        records = []
        raised = 0
        seeded = [(start.name, start.design) for start in config.starts]
        queue = [("previous bound's optimum", designs[-1])] if designs else seeded
        while queue:
            name, design = queue.pop(0)
            try:
                record = solver.solve(design, name).to_json()
            except (ArithmeticError, ValueError, RuntimeError):
                # the solver should return a failed result instead: counted, reported, not hidden
                raised += 1
                record = {"success": False}
            bar.step(bool(record["success"]))
            records.append(record)
            if not queue and not record["success"] and len(records) == 1 and designs:
                queue = list(seeded)  # the continuation failed: the seeded starts too
        good = [r for r in records if r["success"] and r.get("verified_objective") is not None]
        bounds.append({"stroke_ratio_bound": ratio, "succeeded": len(good), "solves": len(records), "raised": raised})
        if good:
            best = min(good, key=lambda r: r["verified_objective"])
            design = [best["design"][n] for n in DESIGN_NAMES]
            elapsed = time.perf_counter() - began - judging
            judged = time.perf_counter()
            designs.append(design)
            points.append(judge(design, config))  # the same check NSGA-II's designs get
            bounds[-1] |= {"worst_cond_M": points[-1][0], "stroke_ratio": points[-1][1]}
            history.append((elapsed, hypervolume(points)))
            judging += time.perf_counter() - judged
    bar.close()
    solve_s = time.perf_counter() - began - judging
    return {"points": points, "designs": designs, "bounds": bounds, "history": history, "solve_s": solve_s}


def nsga2(seconds: float, seed: int, population: int = 40) -> dict:
    """NSGA-II (pymoo) on (worst cond(M), stroke ratio) over the samples for `seconds` of wall time.

    Returns the final points and designs as judged, the history [(elapsed s, hypervolume)] of
    each generation's non-dominated designs (judged after the run) and the generation count.
    """
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize
    from pymoo.termination.max_time import TimeBasedTermination

    config = front_config(None, 1, seed)
    samples = sample_offsets(config.workspace)
    lower = np.array([config.variables[n].lower for n in DESIGN_NAMES])
    upper = np.array([config.variables[n].upper for n in DESIGN_NAMES])

    def gauged(x):
        radius = hexagon_radius(x[2], x[3])
        return x / radius if radius > 0 else x

    class FrontProblem(Problem):
        def __init__(self):
            super().__init__(n_var=5, n_obj=2, n_ieq_constr=1, xl=lower, xu=upper)

        def _evaluate(self, X, out, *args, **kwargs):
            F, G = np.empty((len(X), 2)), np.empty((len(X), 1))
            for row, x in enumerate(X):
                design = gauged(x)
                # the gauge may push a scaled design out of the bounds: that is infeasible
                G[row, 0] = float(np.max(np.maximum(design - upper, lower - design)))
                indices = evaluate_over_poses(design, samples, config.three_points)
                cond, stroke = indices.worst_cond_M, float(np.max(indices.stroke_ratio))
                F[row] = [cond if np.isfinite(cond) else INVALID, stroke if np.isfinite(stroke) else INVALID]
            out["F"], out["G"] = F, G

    class Record(Callback):
        def __init__(self):
            super().__init__()
            self.began, self.generations = time.perf_counter(), []

        def notify(self, algorithm):
            designs = [gauged(x) for x in algorithm.opt.get("X")]
            self.generations.append((time.perf_counter() - self.began, designs))

    record = Record()
    minimize(
        FrontProblem(),
        NSGA2(pop_size=population),
        TimeBasedTermination(max_time=seconds),
        seed=seed,
        callback=record,
        verbose=False,
    )
    judged: dict[tuple, tuple[float, float]] = {}

    def judge_all(designs):
        for design in designs:
            key = tuple(np.round(design, 12))
            if key not in judged:
                judged[key] = judge(design, config)
        return [judged[tuple(np.round(d, 12))] for d in designs]

    history = [(elapsed, hypervolume(judge_all(designs))) for elapsed, designs in record.generations]
    final = record.generations[-1][1] if record.generations else []
    return {
        "points": judge_all(final),
        "designs": [list(map(float, d)) for d in final],
        "history": history,
        "generations": len(record.generations),
    }


def _time_to(history, target: float) -> float | None:
    return next((elapsed for elapsed, volume in history if volume >= target), None)


def front_benchmark(starts: int = 2, seed: int = 0, progress: bool = True) -> dict:
    """Both methods at the same wall time; the JSON-ready entry (hypervolumes, times, fronts)."""
    import pymoo  # noqa: F401  (the hypervolume and NSGA-II: missing, it is named before any solve)

    epsilon = epsilon_constraint(starts, seed, progress)
    epsilon_s = epsilon["solve_s"]
    genetic = nsga2(epsilon_s, seed)
    volumes = {"epsilon_constraint": hypervolume(epsilon["points"]), "nsga2": hypervolume(genetic["points"])}
    best = max(volumes.values())
    target = REACHED * best
    return {
        "workspace": WORKSPACE,
        "variables": VARIABLES,
        "reference_point": list(REFERENCE),
        "wall_time_s": epsilon_s,
        "epsilon_constraint": {
            "stroke_ratio_bounds": list(RATIOS),
            "seeded_starts": starts,
            "bounds": epsilon["bounds"],
            "hypervolume": volumes["epsilon_constraint"],
            "time_to_99_percent_s": _time_to(epsilon["history"], target) if best > 0 else None,
            "front": [list(p) for p in epsilon["points"]],
        },
        "nsga2": {
            "population": 40,
            "generations": genetic["generations"],
            "hypervolume": volumes["nsga2"],
            "time_to_99_percent_s": _time_to(genetic["history"], target) if best > 0 else None,
            "front": [list(p) for p in np.asarray(genetic["points"])[non_dominated(genetic["points"], ("min", "min"))]]
            if genetic["points"]
            else [],
        },
    }


def format_front(entry: dict) -> str:
    def when(value):
        return "not reached" if value is None else f"{value:.1f} s"

    eps, ga = entry["epsilon_constraint"], entry["nsga2"]
    return "\n".join(
        [
            f"trade-off front, worst cond(M) against stroke ratio, {entry['wall_time_s']:.1f} s each"
            f" (hypervolume against {tuple(entry['reference_point'])}):",
            f"  epsilon-constraint (ours, {len(eps['stroke_ratio_bounds'])} bounds, each from the looser bound's"
            f" optimum; the first, and any whose start fails, from {eps['seeded_starts']} seeded starts;"
            f" {sum(b['solves'] for b in eps['bounds'])} solves): hypervolume {eps['hypervolume']:.4f},"
            f" 99% of the best at {when(eps['time_to_99_percent_s'])}",
            f"  NSGA-II (pymoo, population {ga['population']}, {ga['generations']} generations):"
            f" hypervolume {ga['hypervolume']:.4f}, 99% of the best at {when(ga['time_to_99_percent_s'])}",
        ]
    )
