"""`stewart-opt run`: the results.json contract, the table, plots, exit statuses, degenerate starts."""

import json

import pytest
import reference

from stewart_opt.cli import main
from stewart_opt.model.design import DESIGN_NAMES

BASE = """
name: small
costs: [condition_number, determinant]
initial_guesses:
  - {name: fig4b, a1: 2.0, a2: 0.7321, b1: 1.7321, b2: 0.0, zp: 1.0}
  - {name: other, a1: 1.3, a2: 0.4, b1: 0.7, b2: 0.9, zp: 1.1}
"""
CONTRACT = {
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
}


def _run(tmp_path, capsys, text, *extra):
    path = tmp_path / "config.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--quiet", *extra])
    return code, capsys.readouterr(), out


def test_results_json_follows_the_contract(tmp_path, capsys):
    code, captured, out = _run(tmp_path, capsys, BASE)
    assert code == 0, captured.err
    results = json.loads((out / "results.json").read_text())
    assert results["config"]["name"] == "small" and results["config"]["costs"] == ["condition_number", "determinant"]
    assert len(results["runs"]) == 4
    for record in results["runs"]:
        assert CONTRACT <= set(record)
        assert set(record["design"]) == set(DESIGN_NAMES)
        sigma = reference.singular_values([record["design"][n] for n in DESIGN_NAMES])
        assert record["sigma_M"] == pytest.approx(list(sigma), rel=1e-10)
        assert record["objective"] == pytest.approx(reference.COST_VALUES[record["cost"]](sigma), rel=1e-10)
    assert "condition_number" in captured.out and "Solve_Succeeded" in captured.out
    assert (out / "best_designs.png").stat().st_size > 0
    assert len((out / "runs.jsonl").read_text().splitlines()) == 4


def test_exit_status_says_none_succeeded(tmp_path, capsys):
    code, _, out = _run(tmp_path, capsys, BASE + "ipopt: {max_iter: 1}\n")
    assert code == 3
    runs = json.loads((out / "results.json").read_text())["runs"]
    assert all(r["status"] == "Maximum_Iterations_Exceeded" and not r["success"] for r in runs)


def test_singular_start_is_recorded_and_the_run_goes_on(tmp_path, capsys):
    text = BASE + "  - {name: flat, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.2, zp: 0.0}\n"
    code, _, out = _run(tmp_path, capsys, text)
    assert code == 1  # some solves did not succeed
    runs = {(r["cost"], r["start"]): r for r in json.loads((out / "results.json").read_text())["runs"]}
    flat = runs[("condition_number", "flat")]
    assert flat["status"] == "Invalid_Start" and not flat["success"]
    assert flat["cond_M"] is None and "zp = 0" in flat["reason"]
    assert runs[("condition_number", "fig4b")]["success"]
    assert len(runs) == 6
