"""The benchmarks' figures over their committed versions: docs/bench_history.json.

Every committed version of each benchmark report (docs/bench.json, docs/bench_*.json) is read
back from git and reduced to its headline figures (box counts and seconds of the certification,
median times and ratios of the solvers, the cluster's speedup, ...), one entry per figure:
`{date, commit, subject, benchmark, key, value}`, the date being the commit's ("YYYY-MM-DD HH:MM UTC"). The
performance page renders its "before and after" tables from that file (performance_page.py), so
a past figure on the page is one a committed report held.

Run `python -m stewart_opt.bench.history [DIR]` (default docs) in the repository to write it anew;
it reads git, so the tests check only the rendering of the file kept.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

HISTORY = "bench_history.json"
COMMAND = "python -m stewart_opt.bench.history docs"


def _certify(report: dict):
    # per optimum, box and target gap: the boxes and seconds it took; then each named target's
    for entry in report.get("designs", []):
        for label, box in (entry.get("boxes") or {}).items():
            for run in box.get("runs", []):
                name = f"{entry['cost']} {label} {100 * run['target_gap']:g} %"
                yield f"{name} boxes", run.get("boxes")
                yield f"{name} s", run.get("seconds")
                yield f"{name} status", run.get("status")
    for name, run in (report.get("targets") or {}).items():
        yield f"target {name} boxes", run.get("boxes")
        yield f"target {name} s", run.get("seconds")


def _solvers(report: dict):
    # neutral pose: each method's median time per solve and the baselines' time over ours
    for cost, entry in report["solvers"].items():
        for method, stats in entry.get("methods", {}).items():
            yield f"{cost} {method} median_time_s", stats.get("median_time_s")
        for name, ratio in (entry.get("median_time_ratio_baseline_over_ours") or {}).items():
            yield f"{cost} {name} / ours", ratio


def _comparison(report: dict):
    # workspace configs: each method's median time per solve and every ratio over ours
    for cost, entry in report["comparison"].items():
        for key, value in entry.items():
            if isinstance(value, dict) and "median_time_s" in value:
                yield f"{cost} {key} median_time_s", value["median_time_s"]
            elif key.startswith("median_time_ratio") and not isinstance(value, dict):
                yield f"{cost} {key}", value
    for row in report.get("scaling") or []:
        for cost, stats in (row.get("costs") or {}).items():
            yield f"scaling {row.get('samples')} {cost} median_time_s", stats.get("median_time_s")


def _cluster(report: dict):
    c = report["cluster"]
    for key in ("solves", "serial_s", "cluster_s", "speedup", "median_solve_s"):
        yield key, c.get(key)


def _front(report: dict):
    f = report["front"]
    for method in ("epsilon_constraint", "nsga2"):
        yield f"{method} hypervolume", f.get(method, {}).get("hypervolume")
        yield f"{method} time_to_99_percent_s", f.get(method, {}).get("time_to_99_percent_s")
    yield "wall_time_s", f.get("wall_time_s")


def _scaling(report: dict):
    for row in report["rows"]:
        for cost, stats in (row.get("costs") or {}).items():
            yield f"{row.get('samples')} {cost} median_time_s", stats.get("median_time_s")


def _batch(report: dict):
    for part, stats in report["batch"].items():
        if isinstance(stats, dict):
            for key in ("speedup", "workers_speedup"):
                if key in stats:
                    yield f"{part} {key}", stats[key]


#: A report's top-level key -> the figures kept of it (the first key the report holds decides).
FIGURES = {
    "gap_scaling": _certify,
    "solvers": _solvers,
    "comparison": _comparison,
    "cluster": _cluster,
    "front": _front,
    "rows": _scaling,
    "batch": _batch,
}


def figures(report: dict) -> list[tuple[str, object]]:
    """(key, value) of a report's headline figures; values None are left out."""
    for key, extract in FIGURES.items():
        if key in report:
            return [(name, value) for name, value in extract(report) if value is not None]
    return []


def _git(root: Path, *args: str) -> str:
    # TZ=UTC: the commits' dates in UTC whatever the machine's zone
    env = {**os.environ, "TZ": "UTC"}
    return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True, env=env).stdout


def versions(root: Path, path: str) -> list[tuple[str, str, str, dict]]:
    """(commit, date, subject, report) of every committed version of `path`, oldest first;
    a version that is not JSON is skipped."""
    out = []
    log = _git(root, "log", "--format=%H%x09%ad%x09%s", "--date=format-local:%Y-%m-%d %H:%M UTC", "--", path)
    for line in reversed(log.splitlines()):
        commit, date, subject = line.split("\t", 2)
        try:
            report = json.loads(_git(root, "show", f"{commit}:{path}"))
        except (subprocess.CalledProcessError, json.JSONDecodeError):
            continue
        out.append((commit, date, subject, report))
    return out


def history(docs: Path) -> dict:
    """Every figure of every committed version of the benchmark reports in `docs`."""
    docs = Path(docs).resolve()
    root = Path(_git(docs, "rev-parse", "--show-toplevel").strip())
    entries = []
    for file in sorted(docs.glob("bench*.json")):
        if file.name == HISTORY:
            continue
        path = file.relative_to(root).as_posix()
        for commit, date, subject, report in versions(root, path):
            entries += [
                {"date": date, "commit": commit[:10], "subject": subject, "benchmark": file.name, "key": k, "value": v}
                for k, v in figures(report)
            ]
    return {"history": COMMAND, "entries": entries}


def main(argv: list[str]) -> int:
    docs = Path(argv[0] if argv else "docs")
    report = history(docs)
    # one entry a line: a rerun's diff shows the figures that changed
    lines = ",\n".join(json.dumps(entry) for entry in report["entries"])
    (docs / HISTORY).write_text(f'{{"history": {json.dumps(report["history"])}, "entries": [\n{lines}\n]}}\n')
    print(f"{docs / HISTORY}: {len(report['entries'])} figures")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
