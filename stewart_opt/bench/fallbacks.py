"""Which attempt of a solve gives its verified result: the fallbacks of the workspace and the
neutral solves, counted over the benchmark configs' starts and wide random starts.

A workspace solve tries the attempts of `workspace.attempts_for` in order (the active rows with
SLSQP, then IPOPT on the rows form with the exact and with a limited-memory Hessian, then the
slack-factor form); a neutral solve (`solve.Solver`) retries IPOPT with other settings and, where
IPOPT converged to a value the SVD refutes, the slack-factor NLP. Each solve is recorded by the
attempt that ended it: the one verified, or the last one tried and why it failed. Nothing here
changes a solve: the counters are subclasses that note each attempt and call the solvers' own.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..nlp.costs import COSTS, WORKSPACE_COSTS
from ..nlp.problems import build_problem
from ..nlp.solvers import Solver
from ..nlp.workspace import DEFAULT_SOLVER, SOLVERS, WorkspaceSolver
from ..study.config.run_config import RunConfig, load_config
from .neutral import bench_starts
from .stamp import measured_now

#: The source tree, whose configs are measured (as `bench --certify`'s default config).
ROOT = Path(__file__).resolve().parents[2]
#: The configs of the workspace benchmarks (docs/bench_*.json) and the seed paper's example.
CONFIGS = (
    "configs/workspace_demo.yaml",
    "configs/workspace_box.yaml",
    "configs/workspace_designer.yaml",
    "configs/datasheet_demo.yaml",
    "configs/datasheet_h840.yaml",
    "configs/paper_fig4.yaml",
)
#: Wide random starts per config and cost, after the config's own: bench.neutral.bench_starts
#: without the paper's guesses, those equal to one of the config's left out (the paper example's
#: random starts are the same draws).
WIDE_STARTS, WIDE_SEED = 20, 0
#: The case the physical costs' slack form is kept for: the H-840-like sheet with 25 mm between
#: legs, which the active rows verify but do not impose (config, leg clearance, cost; its own starts).
CLEARANCE_CASE = ("configs/datasheet_h840.yaml", 25.0, "worst_leg_force")


class _CountingWorkspaceSolver(WorkspaceSolver):
    """A WorkspaceSolver that notes each attempt it makes ((form, solver), verified, status)."""

    def _solve_attempt(self, start_design, start_name, attempt):
        result = super()._solve_attempt(start_design, start_name, attempt)
        self.tried.append((attempt, result.success, result.status, result.failure))
        return result


class _CountingSolver(Solver):
    """A neutral Solver that notes each IPOPT setting it solves with (0 the first, i the i-th
    retry of `_fallback_options`) and whether the slack-factor NLP was reached."""

    def _solve_with(self, solver, initial, start_name, start):
        result = super()._solve_with(solver, initial, start_name, start)
        setting = 0 if solver is self._solver else 1 + self._fallbacks.index(solver)
        self.tried.append(("alternative" if self.alternative else "minors", setting, result.success))
        return result

    def _alternative_solver(self):
        alternative = super()._alternative_solver()
        if not isinstance(alternative, _CountingSolver):
            alternative.__class__ = _CountingSolver
            alternative.alternative, alternative.tried = True, self.tried
        return alternative


def _ended(tried, success: bool, failure: str | None) -> dict:
    """One solve's record: its attempts in order, the one that ended it and the failure, if any."""
    return {"attempts": len(tried), "ended_on": tried[-1], "success": success, "failure": failure}


def _starts(config: RunConfig, wide: int, seed: int) -> list[tuple[str, np.ndarray]]:
    own = [(s.name, np.array(s.design)) for s in config.starts]
    wide = [(f"wide{i:02d}", design) for i, design in enumerate(bench_starts(wide, seed)[3:])]
    return own + [(name, d) for name, d in wide if not any(np.array_equal(d, o) for _, o in own)]


def workspace_fallbacks(
    config: RunConfig, costs=None, wide: int = WIDE_STARTS, seed: int = WIDE_SEED, solver_name: str = DEFAULT_SOLVER
) -> dict:
    """Per workspace cost of `config` with the workspace solver `solver_name`: the attempt list
    and each start's record (_ended, with `attempt` the 1-based position of the one that ended it)."""
    report = {}
    config = replace(config, workspace_solver=solver_name)
    for cost_name in costs or [c for c in config.costs if c in WORKSPACE_COSTS]:
        solver = _CountingWorkspaceSolver.from_config(config, cost_name)
        attempts = [list(a) for a in solver.attempts]
        records = []
        for name, design in _starts(config, wide, seed):
            solver.tried = []
            try:
                result = solver.solve(design, name)
            except ValueError as error:  # a wide start outside a config's bounds
                records.append({"start": name, "rejected": str(error)})
                continue
            record = _ended(solver.tried, result.success, result.failure)
            last = record.pop("ended_on")
            record |= {"start": name, "attempt": attempts.index(list(last[0])) + 1, "status": result.status}
            record["tried"] = [list(a) for a, *_ in solver.tried]
            records.append(record)
        report[cost_name] = {"attempts": attempts, "solves": records}
    return report


def neutral_fallbacks(config: RunConfig, wide: int = WIDE_STARTS, seed: int = WIDE_SEED) -> dict:
    """Per neutral cost of `config`: each start's IPOPT settings in order (form "minors" or the
    slack-factor "alternative", setting index), the one that ended it and the failure."""
    report = {}
    for cost_name in [c for c in config.costs if c in COSTS]:
        problem = build_problem(cost_name, config.variables, config.three_points, config.gauge)
        solver = _CountingSolver(problem, config.ipopt)
        solver.alternative = False
        records = []
        for name, design in _starts(config, wide, seed):
            solver.tried = []
            result = solver.solve(design, name)
            chosen = next((t for t in solver.tried if t[2]), solver.tried[0])
            record = _ended(solver.tried, result.success, result.failure)
            record |= {"start": name, "ended_on": list(chosen[:2]), "tried": [list(t[:2]) for t in solver.tried]}
            records.append(record)
        report[cost_name] = {"settings": len(solver._fallback_options) + 1, "solves": records}
    return report


def summary(records: list[dict], key: str = "attempt") -> dict:
    """Counts of one cost's solves: starts, verified, ended on each attempt (verified ones), the
    failures' reasons."""
    solved = [r for r in records if "rejected" not in r]
    # a neutral solve's (form, setting) as "form setting"
    verified = Counter(
        " ".join(map(str, r[key])) if isinstance(r[key], list) else str(r[key]) for r in solved if r["success"]
    )
    return {
        "starts": len(solved),
        "rejected": len(records) - len(solved),
        "verified": sum(verified.values()),
        "verified_on": dict(sorted(verified.items())),
        "failures": dict(Counter(r["failure"] for r in solved if not r["success"])),
    }


def fallbacks(configs=CONFIGS, wide: int = WIDE_STARTS, seed: int = WIDE_SEED, clearance=CLEARANCE_CASE) -> dict:
    """The measurement: per config (paths under ROOT) and solver ("slsqp", "ipopt" or "neutral")
    and cost, the records and their summary; `clearance` (CLEARANCE_CASE, or None) from its
    config's own starts; with the date and the time it took."""
    began, cpu = time.perf_counter(), time.process_time()
    report = {"date": measured_now(), "wide_starts": wide, "seed": seed}
    results = {}
    for path in configs:
        config = load_config(ROOT / path)
        if config.workspace is None:
            entries = {"neutral": neutral_fallbacks(config, wide, seed)}
        else:
            # IPOPT alone is not run on a data sheet (seconds to minutes a solve, as in bench --workspace)
            solvers = [s for s in SOLVERS if s == DEFAULT_SOLVER or config.physics is None]
            entries = {s: workspace_fallbacks(config, wide=wide, seed=seed, solver_name=s) for s in solvers}
        for solver_entries in entries.values():
            for entry in solver_entries.values():
                entry["summary"] = summary(entry["solves"], "attempt" if "attempts" in entry else "ended_on")
        results[str(path)] = entries
    if clearance is not None:
        path, distance, cost_name = clearance
        config = load_config(ROOT / path)
        config = replace(config, constraints=replace(config.constraints, leg_clearance=distance))
        entry = workspace_fallbacks(config, [cost_name], wide=0)
        entry[cost_name]["summary"] = summary(entry[cost_name]["solves"])
        results[f"{path}, leg_clearance {distance:g}"] = {DEFAULT_SOLVER: entry}
    report["configs"] = results
    report["wall_s"], report["cpu_s"] = time.perf_counter() - began, time.process_time() - cpu
    return report


def format_fallbacks(report: dict) -> str:
    """The measurement as a table: per config, solver and cost, the starts, the verified solves by
    the attempt that ended them, and the failures."""
    lines = [f"fallbacks measured {report['date']} ({report['cpu_s']:.0f} s CPU)"]
    for path, entries in report["configs"].items():
        for solver_name, costs in entries.items():
            for cost_name, entry in costs.items():
                counts = entry["summary"]
                ended = ", ".join(f"{n}: {c}" for n, c in counts["verified_on"].items())
                failed = counts["starts"] - counts["verified"]
                lines.append(
                    f"{path} {solver_name} {cost_name}: {counts['verified']}/{counts['starts']} verified, "
                    f"ended on {ended}" + (f"; {failed} failed" if failed else "")
                )
    return "\n".join(lines)


def _label(attempt) -> str:
    """An attempt's name in the table: a workspace (form, solver) or a neutral (form, setting)."""
    form, how = attempt
    if form == "minors":
        return "IPOPT" if how == 0 else f"IPOPT retry {how}"
    if form == "alternative":
        return "slack factors" if how == 0 else f"slack factors, retry {how}"
    return f"{form}, {'SLSQP' if how == 'slsqp' else 'IPOPT'}"


def fallbacks_table(report: dict) -> str:
    """docs/formulation.md's table of the measurement (Markdown): per config, solver and cost, the
    starts, the verified solves and the attempt each ended on, and the attempts in order."""
    lines = [
        f"Measured {report['date']}, {report['cpu_s']:.0f} s of CPU (`stewart-opt bench --fallbacks --json "
        "docs/bench_fallbacks.json`):",
        "",
        "| config | solver | cost | starts | verified | verified on | attempts in order |",
        "|---|---|---|---|---|---|---|",
    ]
    for path, entries in report["configs"].items():
        for solver_name, costs in entries.items():
            for cost_name, entry in costs.items():
                counts = entry["summary"]
                if "attempts" in entry:
                    order = [_label(a) for a in entry["attempts"]]
                    ended = [f"{n} ({order[int(n) - 1]}): {c}" for n, c in counts["verified_on"].items()]
                else:
                    order = [f"IPOPT ({entry['settings']} settings)", "slack factors where refuted"]
                    pairs = [(n.split(), c) for n, c in counts["verified_on"].items()]
                    ended = [f"{_label((form, int(setting)))}: {c}" for (form, setting), c in pairs]
                name = path.removeprefix("configs/")
                lines.append(
                    f"| {name} | {solver_name} | {cost_name} | {counts['starts']} | {counts['verified']} | "
                    f"{', '.join(ended)} | {' > '.join(order)} |"
                )
    return "\n".join(lines) + "\n"
