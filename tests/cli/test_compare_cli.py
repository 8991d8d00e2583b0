"""`stewart-opt compare` reuses the solves in its out directory, says what it solves, and
fails when nothing succeeded; the run table says min/max, what "reached" means and why solves failed."""

import json

from stewart_opt.cli import main
from stewart_opt.study.analysis.summary import format_table, summarise

CONFIG = """
name: pair
costs: [determinant, min_singular_value]
random_starts: {count: 4, seed: 1}
"""


def _config(tmp_path, text=CONFIG):
    path = tmp_path / "pair.yaml"
    path.write_text(text)
    return path


def test_compare_reads_the_run_it_follows(tmp_path, capsys):
    path, out = _config(tmp_path), tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    runs = (out / "runs.jsonl").read_bytes()
    capsys.readouterr()
    assert main(["compare", str(path), "--out", str(out), "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "reading all 8 solves" in captured.err
    assert (out / "runs.jsonl").read_bytes() == runs  # nothing solved again
    comparison = json.loads((out / "comparison.json").read_text())
    results = json.loads((out / "results.json").read_text())
    assert comparison["best"] == results["best"]
    assert set(comparison["best"]) == {"determinant", "min_singular_value"}
    assert (out / "comparison.png").stat().st_size > 0


def test_compare_says_it_solves_what_is_missing(tmp_path, capsys):
    path, out = _config(tmp_path), tmp_path / "out"
    assert main(["compare", str(path), "--out", str(out), "--quiet"]) == 0
    assert "no solves of this config" in capsys.readouterr().err
    lines = (out / "runs.jsonl").read_text().splitlines()
    (out / "runs.jsonl").write_text("\n".join(lines[:5]) + "\n")
    assert main(["compare", str(path), "--out", str(out), "--quiet"]) == 0
    assert "5 of 8 solves found" in capsys.readouterr().err


def test_compare_fails_when_nothing_succeeded(tmp_path, capsys):
    failing = CONFIG + "ipopt: {max_iter: 1, mu_strategy: adaptive, hessian_approximation: exact}\n"
    path, out = _config(tmp_path, failing), tmp_path / "out"
    assert main(["compare", str(path), "--out", str(out), "--quiet"]) == 3
    captured = capsys.readouterr()
    assert "no solve succeeded" in captured.err
    assert json.loads((out / "comparison.json").read_text())["best"] == {
        "determinant": None,
        "min_singular_value": None,
    }


def _record(cost, start, objective, success, failure=None, status="Solve_Succeeded"):
    design = {"a1": 1.0, "a2": 0.5, "b1": 1.0, "b2": 0.5, "zp": 1.0}
    return {
        "cost": cost,
        "start": start,
        "status": status,
        "success": success,
        "objective": objective,
        "design": design,
        "failure": failure,
    }


def test_table_says_sense_reached_and_failure_reasons():
    records = [
        _record("condition_number", "a", 2.5, True),
        _record("condition_number", "b", 2.5 * (1 + 1e-9), True),
        _record("condition_number", "c", 3.0, True),
        _record("condition_number", "d", 1.0, False, "IPOPT did not converge (Maximum_Iterations_Exceeded)", "M"),
        _record("condition_number", "e", 1.5, False, "IPOPT did not converge (Maximum_Iterations_Exceeded)", "M"),
        _record("condition_number", "f", 0.5, False, "singular design: zp = 0"),
        _record("determinant", "a", 0.9, False, "IPOPT did not converge (Restoration_Failed)", "R"),
    ]
    summaries = summarise(records, ["condition_number", "determinant"])
    condition, determinant = summaries
    # the best is the best verified success, never a lower value from a failed solve
    assert condition.best["objective"] == 2.5 and condition.best["start"] == "a"
    assert condition.reached == 2 and condition.solves == 6
    assert condition.failures == {
        "IPOPT did not converge (Maximum_Iterations_Exceeded)": 2,
        "singular design: zp = 0": 1,
    }
    assert determinant.best is None
    table = format_table(summaries)
    assert "condition_number (min)" in table and "determinant (max)" in table
    assert "2 not a success: IPOPT did not converge (Maximum_Iterations_Exceeded)" in table
    assert "1 not a success: singular design: zp = 0" in table
    assert "no solve succeeded" in table
    assert "reached:" in table and "of the best value" in table
