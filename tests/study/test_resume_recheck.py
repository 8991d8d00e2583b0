"""`run --resume` checks every line of runs.jsonl before it enters a table: an edited objective,
design or certified bound is refuted (solved or certified again, counted on the summary line),
a line that does not parse is skipped and counted, and none of it is an internal error (70).
Expected values are recomputed here with the reference model (numpy), not by stewart_opt."""

import json

import numpy as np
import pytest
import reference
import yaml
from cli_driver import cli_many

#: end-to-end multistarts in a subprocess: left out of the quick loop
pytestmark = pytest.mark.slow

NEUTRAL = {"name": "neutral", "costs": ["condition_number"], "random_starts": {"count": 3, "seed": 2}}
BOUNDS = {name: {"lower": 0.2 if name in ("a2", "b2") else 0.5, "upper": 4} for name in ("a1", "a2", "b1", "b2", "zp")}
#: a one-axis workspace (yaw 0 to 20 deg): its verify grid is yaw 0, 10 and 20 deg
WORKSPACE = {
    "name": "yaw",
    "variables": BOUNDS,
    "gauge": {"platform_radius": 1.0},
    "workspace": {"rotation_deg": {"yaw": [0, 20]}, "samples": "corners", "verify": {"grid": 3}},
    "constraints": {"stroke_ratio": 3.0, "joint_angle_deg": {"base": 80, "platform": 80}},
    "costs": ["worst_condition_number"],
    "initial_guesses": [
        {"name": "wide", "a1": 2.0, "a2": 0.5, "b1": 1.5, "b2": 0.5, "zp": 1.2},
        {"name": "narrow", "a1": 1.5, "a2": 0.4, "b1": 1.2, "b2": 0.4, "zp": 1.0},
        {"name": "tall", "a1": 1.8, "a2": 0.6, "b1": 1.4, "b2": 0.3, "zp": 1.5},
    ],
}
CERTIFIED = WORKSPACE | {"name": "certified", "certify": {"gap": 0.02, "max_boxes": 2000}}


def _worst_cond(design: dict, yaw_deg) -> float:
    """The largest cond(M) of the design over yaw angles (deg), T = joints 1, 3, 5 (reference model)."""
    vector = [design[n] for n in ("a1", "a2", "b1", "b2", "zp")]
    base, platform = reference.joints(vector)
    points = platform[[0, 2, 4], :2]
    return max(
        np.linalg.cond(reference.pose_M(base, platform, points, [0, 0, vector[4], 0, 0, np.radians(y)]))
        for y in yaw_deg
    )


def _runs(out):
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]


def _edited(tmp_path, document, edit):
    """Run the config, edit runs.jsonl's first line with `edit` (or replace it by the string it
    returns), resume; (exit status, stdout, stderr) of the resume and the out folder."""
    path, out = tmp_path / "config.yaml", tmp_path / "out"
    path.write_text(yaml.safe_dump(document))
    command = ["run", str(path), "--out", str(out), "--quiet"]
    ((first, _, first_err),) = cli_many([command])
    assert first == 0, first_err
    records = _runs(out)
    edited = edit(records[0])
    lines = [edited if isinstance(edited, str) else json.dumps(edited)] + [json.dumps(r) for r in records[1:]]
    (out / "runs.jsonl").write_text("\n".join(lines) + "\n")
    ((code, stdout, stderr),) = cli_many([command + ["--resume"]])
    assert code != 70, stderr
    return code, stdout, stderr, out


def _best(out, cost):
    results = json.loads((out / "results.json").read_text())
    return results["best"][cost], results["runs"]


def test_an_edited_neutral_objective_is_refuted_and_solved_again(tmp_path):
    code, stdout, _, out = _edited(tmp_path, NEUTRAL, lambda r: r | {"objective": 1.0})
    assert code == 0
    best, runs = _best(out, "condition_number")
    design = [best["design"][n] for n in ("a1", "a2", "b1", "b2", "zp")]
    assert best["objective"] == pytest.approx(np.linalg.cond(reference.neutral_M(design)), rel=1e-9)
    assert best["objective"] > 2.0  # cond(M) of any design here is far from the edited 1.0
    assert all(r["objective"] != 1.0 for r in runs) and len(runs) == 3
    assert "(2 resumed, 1 refuted and redone)" in stdout  # counted on the summary line


def test_an_edited_workspace_design_is_refuted(tmp_path):
    ones = {n: 1.0 for n in ("a1", "a2", "b1", "b2", "zp")}
    code, stdout, _, out = _edited(tmp_path, WORKSPACE, lambda r: r | {"design": ones})
    assert code == 0
    best, runs = _best(out, "worst_condition_number")
    assert all(r["design"] != ones for r in runs)
    record = next(r for r in runs if r["start"] == best["start"])
    assert record["verified_objective"] == pytest.approx(_worst_cond(best["design"], [0, 10, 20]), rel=1e-9)
    assert "1 refuted and redone" in stdout and "3/3" in stdout  # counted on the summary line


def test_an_edited_workspace_value_is_refuted(tmp_path):
    code, stdout, _, out = _edited(tmp_path, WORKSPACE, lambda r: r | {"objective": 1.0, "verified_objective": 1.0})
    assert code == 0
    assert "best on the samples 1;" not in stdout and "verify grid 1 (" not in stdout
    best, runs = _best(out, "worst_condition_number")
    assert best["objective"] == pytest.approx(_worst_cond(best["design"], [0, 20]), rel=1e-9)  # the samples
    assert all(r["objective"] != 1.0 and r["verified_objective"] != 1.0 for r in runs)
    assert "1 refuted and redone" in stdout  # counted on the summary line


def test_a_failure_that_does_not_parse_is_skipped_and_counted(tmp_path):
    code, stdout, stderr, out = _edited(tmp_path, NEUTRAL, lambda r: r | {"success": False, "failure": 5})
    assert code == 0, stderr
    assert "(2 resumed, 1 invalid lines skipped)" in stdout
    assert "skipped 1 invalid or foreign records" in stderr
    _, runs = _best(out, "condition_number")
    assert len(runs) == 3 and all(r["success"] and r.get("failure") is None for r in runs)


@pytest.mark.parametrize(
    "edit",
    [
        lambda r: '{"cost": "condition_number", "start": ',  # torn
        lambda r: "[" * 100_000 + "]" * 100_000,  # nested beyond what the JSON reader recurses
        lambda r: json.dumps(r).replace(json.dumps(r["design"]["a1"]), "1" + "0" * 400, 1),  # beyond the floats
    ],
    ids=["torn", "nested", "huge number"],
)
def test_a_line_that_does_not_parse_is_skipped_and_counted(tmp_path, edit):
    code, stdout, _, out = _edited(tmp_path, NEUTRAL, edit)
    assert code == 0 and "(2 resumed, 1 invalid lines skipped)" in stdout
    assert len(_best(out, "condition_number")[1]) == 3


def test_a_certified_bound_that_does_not_parse_is_skipped(tmp_path):
    pytest.importorskip("flint")

    def edit(record):
        record["certified"]["cond_M"]["upper"] = "x"
        return record

    code, stdout, stderr, out = _edited(tmp_path, CERTIFIED, edit)
    assert code == 0, stderr
    assert "1 invalid lines skipped" in stdout and "certified over the box: cond(M) <=" in stdout
    _, runs = _best(out, "worst_condition_number")
    assert all(isinstance(r["certified"]["cond_M"]["upper"], float) for r in runs)


def test_an_edited_certified_bound_is_certified_again(tmp_path):
    pytest.importorskip("flint")

    def edit(record):
        record["certified"]["cond_M"]["upper"] = 1.5  # below the cond(M) found at the poses: not a bound
        return record

    code, stdout, stderr, out = _edited(tmp_path, CERTIFIED, edit)
    assert code == 0, stderr
    assert "(3 resumed, 1 refuted and redone)" in stdout
    best, runs = _best(out, "worst_condition_number")
    for record in runs:
        # a proven bound over the whole yaw range: above cond(M) at 201 yaw angles
        upper = record["certified"]["cond_M"]["upper"]
        assert upper >= _worst_cond(record["design"], np.linspace(0, 20, 201)) * (1 - 1e-12)
    assert f"cond(M) <= {best['certified']['cond_M']['upper']:.6g}" in stdout
    # the corrected record is logged again: a later resume keeps it and refutes nothing
    last = {r["start"]: r for r in _runs(out)}
    assert all(r["certified"]["cond_M"]["upper"] != 1.5 for r in last.values())
