"""`stewart-opt run` on configs/workspace_demo.yaml: success rate, records, summary, constraints."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
import reference

from stewart_opt import load_config, run
from stewart_opt.model.design import DESIGN_NAMES
from stewart_opt.nlp.solvers.solve import CONVERGED_STATUSES
from stewart_opt.study.analysis.compare import compare
from stewart_opt.study.analysis.summary import format_table, summarise

CONFIG = Path(__file__).parents[2] / "configs" / "workspace_demo.yaml"
NEUTRAL_KEYS = (
    "cost",
    "start",
    "status",
    "success",
    "iterations",
    "wall_time_s",
    "design",
    "objective",
    "cond_M",
    "cond_J",
    "sigma_M",
    "det_M",
    "mean_sigma_M",
    "min_sigma_M",
    "singular",
    "reason",
    "nlp_objective",
    "objective_mismatch",
    "message",
    "design_start_scale",
    "start_design",
    "evaluations",
)
#: the demo run takes tens of seconds on two cores
pytestmark = pytest.mark.slow
WORKSPACE_KEYS = ("verified_objective", "worst_pose", "exchange_rounds", "constraint_violation", "verify_time_s")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    config = load_config(CONFIG)
    out = tmp_path_factory.mktemp("workspace_demo")
    outcome = run(config, out, progress=False, workers=1)
    return config, outcome.records, out


def test_at_least_95_percent_solve_succeeded_from_feasible_starts(demo):
    config, records, _ = demo
    assert len(records) == len(config.costs) * len(config.starts)
    for cost in config.costs:
        mine = [r for r in records if r["cost"] == cost]
        succeeded = sum(r["status"] in CONVERGED_STATUSES and r["success"] for r in mine)
        assert succeeded >= 0.95 * len(mine), [(r["start"], r["status"], r["constraint_violation"]) for r in mine]


def test_records_keep_the_neutral_keys_and_add_the_workspace_ones(demo):
    _, records, out = demo
    for record in records:
        for key in NEUTRAL_KEYS + WORKSPACE_KEYS + ("workspace",):
            assert key in record, key
    stored = json.loads((out / "results.json").read_text())
    assert len(stored["runs"]) == len(records)


def test_successful_designs_satisfy_the_demo_constraints_by_the_reference_model(demo):
    config, records, _ = demo
    grid = np.array(
        [
            [x, y, z, r, p, 0.0]
            for x in (-0.2, 0.0, 0.2)
            for y in (-0.2, -0.1, 0.1, 0.2)
            for z in (-0.2, 0.2)
            for r in np.radians([-10, 10])
            for p in np.radians([-10, 0, 10])
        ]
    )
    for record in records:
        if not record["success"]:
            continue
        design = np.array([record["design"][n] for n in DESIGN_NAMES])
        assert design[1] >= 0.2 - 1e-12 and design[3] >= 0.2 - 1e-12
        assert reference.hexagon(design[2], design[3])[0] == pytest.approx(1.0, rel=1e-6)  # the gauge
        assert reference.hexagon(design[0], design[1])[0] <= 2.0 * (1 + 1e-6)
        base, platform = reference.joints(design)
        lengths, angles = [], []
        for offset in grid:
            pose = offset + np.array([0, 0, design[4], 0, 0, 0])
            lengths.append(np.linalg.norm(reference.leg_vectors(base, platform, pose), axis=1))
            angles.append(np.concatenate(reference.joint_angles_deg(base, platform, pose)))
        lengths = np.array(lengths)
        assert (lengths.max(axis=0) / lengths.min(axis=0)).max() <= 2.0 * (1 + 1e-6)
        assert np.max(angles) <= 60.0 + 1e-4
        assert record["constraint_violation"] <= 1e-6


def test_summary_reads_workspace_records(demo):
    config, records, _ = demo
    summaries = summarise(records, list(config.costs))
    table = format_table(summaries)
    for cost in config.costs:
        assert cost in table
    by_cost = {s.cost: s for s in summaries}
    worst = by_cost["worst_condition_number"].best
    index = by_cost["conditioning_index"].best
    assert worst is not None and index is not None
    # the worst cond over the samples is at least the mean, so 1 / worst <= mean of 1 / cond
    assert 1.0 / worst["objective"] <= index["objective"] + 1e-9
    assert math.isfinite(worst["objective"])


def test_compare_groups_workspace_optima(demo):
    config, records, _ = demo
    result = compare(records, list(config.costs))
    for cost in config.costs:
        groups = result["groups"][cost]
        assert groups, cost
        successes = [r["objective"] for r in records if r["cost"] == cost and r["success"]]
        best = min(successes) if cost == "worst_condition_number" else max(successes)
        assert groups[0]["value"] == best
