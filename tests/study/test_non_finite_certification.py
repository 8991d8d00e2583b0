"""The certification's records, a comparison and a data sheet follow the one convention for
numbers JSON has no literal for (model/json_numbers.py): null in place, the path and kind named
under the record's `non_finite`, the text strict JSON; `run --resume` takes a line written
either way. The singular case: the Fig. 4 (b) design over yaw 80..95 deg, singular at yaw 90 deg
(the reference model's SVD says so here), off the verify grid (80, 87.5, 95 deg)."""

import json
import math

import numpy as np
import pytest
import reference
import yaml

from stewart_opt.study.analysis.compare import OptimumGroup
from stewart_opt.study.config.run_config import load_config
from stewart_opt.study.execution.multistart import run

#: the Fig. 4 (b) design with its platform radius exactly 1 (the default gauge)
FIG4B = dict(zip(("a1", "a2", "b1", "b2", "zp"), (2.0, 0.7321, math.sqrt(3.0), 0.0, 1.0)))
WORKSPACE = {"rotation_deg": {"yaw": [80, 95]}, "samples": "corners", "verify": {"grid": 3}}
#: bounds that hold the solve at FIG4B: a success on the grid whose box holds a singular pose
CONFIG = {
    "name": "singular_box",
    "variables": {name: {"lower": max(value - 1e-6, 0.0), "upper": value + 1e-6} for name, value in FIG4B.items()},
    "workspace": WORKSPACE,
    "costs": ["worst_condition_number"],
    "initial_guesses": [{"name": "fig4b", **FIG4B}],
    "certify": {"gap": 0.02, "max_boxes": 200},
}


def _strict_load(text: str):
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def _cond_at_yaw(design: dict, yaw_deg: float) -> float:
    """cond(M) of the design at yaw `yaw_deg` (reference model, T = joints 1, 3, 5)."""
    vector = [design[n] for n in ("a1", "a2", "b1", "b2", "zp")]
    base, platform = reference.joints(vector)
    pose = [0, 0, vector[4], 0, 0, np.radians(yaw_deg)]
    return np.linalg.cond(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose))


def test_the_box_holds_a_singular_pose_off_the_verify_grid():
    assert _cond_at_yaw(FIG4B, 90.0) > 1e12
    assert max(_cond_at_yaw(FIG4B, yaw) for yaw in (80.0, 87.5, 95.0)) < 1e3


def test_certified_bounds_name_their_infinite_cond_and_open_gap(tmp_path):
    pytest.importorskip("flint")
    from stewart_opt.certify import certify_workspace

    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(CONFIG))
    workspace = load_config(path).workspace
    bounds = certify_workspace(list(FIG4B.values()), workspace, max_boxes=200)
    record = _strict_load(json.dumps(bounds.to_json(), allow_nan=False))
    assert record["status"] == "singular" and record["cond_M"]["lower"] is None
    assert record["non_finite"]["cond_M.lower"] == "inf"  # the cond found at the singular pose
    assert record["achieved_gap"] is None and "achieved_gap" in record["non_finite"]
    assert record["cond_M"]["upper"] is None and "cond_M.upper" not in record["non_finite"]  # not proven: null


def test_physics_bounds_name_what_is_not_finite():
    pytest.importorskip("flint")
    from stewart_opt.certify.physics_bound import PhysicsBounds

    bounds = PhysicsBounds(
        leg_force_upper_N=None,
        leg_force_found_N=math.inf,
        leg_force_pose=np.zeros(6),
        frequency_lower_hz=0.0,
        frequency_found_hz=math.nan,
        frequency_pose=np.zeros(6),
        gap=0.01,
        achieved_gap=math.inf,
        boxes=1,
        seconds=0.1,
        status="singular",
    )
    record = _strict_load(json.dumps(bounds.to_json(), allow_nan=False))
    assert record["non_finite"] == {
        "leg_force_N.found": "inf",
        "natural_frequency_hz.found": "nan",
        "achieved_gap": "inf",
    }
    assert record["leg_force_N"]["upper"] is None and record["achieved_gap"] is None


def _run(tmp_path, resume: bool = False):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(CONFIG))
    return run(load_config(path), tmp_path / "out", resume=resume, progress=False)


def _lines(tmp_path) -> list[dict]:
    return [_strict_load(line) for line in (tmp_path / "out" / "runs.jsonl").read_text().splitlines()]


@pytest.fixture
def certified_run(tmp_path):
    pytest.importorskip("flint")
    _run(tmp_path)
    return tmp_path


def test_a_solve_record_names_its_certifications_non_finite_numbers(certified_run):
    (record,) = _lines(certified_run)
    assert record["success"] and record["certified"]["status"] == "singular"
    assert record["certified"]["cond_M"]["lower"] is None and record["certified"]["achieved_gap"] is None
    assert record["non_finite"]["certified.cond_M.lower"] == "inf"
    assert "certified.achieved_gap" in record["non_finite"]
    assert "non_finite" not in record["certified"]  # one list, at the record's top


def _resumed(tmp_path, edit=None) -> tuple[dict, list[dict]]:
    """Resume over runs.jsonl's line (edited by `edit`): (results.json's record, runs.jsonl's lines)."""
    out = tmp_path / "out"
    if edit is not None:
        (line,) = _lines(tmp_path)
        (out / "runs.jsonl").write_text(json.dumps(edit(line), allow_nan=False) + "\n")
    outcome = _run(tmp_path, resume=True)
    assert outcome.skipped == 1 and not outcome.refuted
    (record,) = _strict_load((out / "results.json").read_text())["runs"]
    return record, _lines(tmp_path)


def _old_style(record: dict) -> dict:
    """The line as written before the certification's numbers were named: its nulls alone."""
    names = {path: kind for path, kind in record.get("non_finite", {}).items() if not path.startswith("certified")}
    return {key: value for key, value in record.items() if key != "non_finite"} | (
        {"non_finite": names} if names else {}
    )


def test_resume_keeps_a_line_written_with_the_names(certified_run):
    (written,) = _lines(certified_run)
    record, lines = _resumed(certified_run)
    assert len(lines) == 1  # nothing refuted, nothing logged again
    assert record["non_finite"] == written["non_finite"]


def test_resume_keeps_a_line_written_before_the_names_and_names_them(certified_run):
    (written,) = _lines(certified_run)
    old = _old_style(written)
    assert not any(path.startswith("certified") for path in old.get("non_finite", {}))
    record, lines = _resumed(certified_run, lambda _: old)
    assert len(lines) == 1  # the old line is accepted as it is: not refuted, not logged again
    assert record["certified"]["cond_M"]["lower"] is None
    assert record["non_finite"]["certified.cond_M.lower"] == "inf"


def test_resume_refutes_a_line_whose_names_are_wrong(certified_run):
    def edit(record):
        record["non_finite"]["certified.cond_M.lower"] = "-inf"
        return record

    out = certified_run / "out"
    (line,) = _lines(certified_run)
    (out / "runs.jsonl").write_text(json.dumps(edit(line), allow_nan=False) + "\n")
    outcome = _run(certified_run, resume=True)
    assert outcome.refuted == 1
    assert _lines(certified_run)[-1]["non_finite"]["certified.cond_M.lower"] == "inf"


def test_a_comparison_names_an_infinite_cond_J_and_keeps_it_null():
    group = OptimumGroup(
        cost="condition_number",
        value=2.0,
        starts=["s0"],
        designs=[FIG4B],
        values=[{"condition_number": 2.0, "cond_J": math.inf}],
        design_range={name: [value, value] for name, value in FIG4B.items()},
    )
    record = _strict_load(json.dumps(group.to_json(), allow_nan=False))
    assert record["values"] == [{"condition_number": 2.0, "cond_J": None}]
    assert record["non_finite"] == {"values[0].cond_J": "inf"}


def test_a_certified_data_sheet_names_its_open_gaps(tmp_path, capsys):
    pytest.importorskip("flint")
    from stewart_opt.cli import main

    document = {
        "name": "singular_sheet",
        "physics": {
            "unit_m": 0.1,
            "payload": {"mass_kg": 40, "com": [0, 0, 0.3], "inertia_kgm2": [0.4, 0.4, 0.6]},
            "leg_stiffness_N_per_m": 2.0e7,
        },
        "workspace": WORKSPACE,
    }
    path = tmp_path / "sheet.yaml"
    path.write_text(yaml.safe_dump(document))
    design = ",".join(f"{name}={value!r}" for name, value in FIG4B.items())
    capsys.readouterr()
    main(["datasheet", "--design", design, "--config", str(path), "--certify", "--max-boxes", "200", "--json"])
    sheet = _strict_load(capsys.readouterr().out)
    assert sheet["certified"]["status"] == "singular"
    assert sheet["certified"]["achieved_gap"] is None and sheet["certified"]["figures"]["achieved_gap"] is None
    assert {"certified.achieved_gap", "certified.figures.achieved_gap"} <= set(sheet["non_finite"])


def test_a_certification_merged_into_a_solve_record_keeps_one_true_list():
    from stewart_opt.study.records.certification import merged

    solve = {
        "objective": None,
        "certified": {"cond_M": {"lower": None}},
        "non_finite": {"objective": "inf", "certified.cond_M.lower": "inf"},
    }
    fresh = {
        "certified": {"cond_M": {"lower": 3.0}, "achieved_gap": None},
        "non_finite": {"certified.achieved_gap": "nan"},
    }
    assert merged(solve, fresh) == {
        "objective": None,
        "certified": {"cond_M": {"lower": 3.0}, "achieved_gap": None},
        "non_finite": {"objective": "inf", "certified.achieved_gap": "nan"},
    }
    finite = merged({"objective": 1.0}, {"certified": {"boxes": 1}})
    assert finite == {"objective": 1.0, "certified": {"boxes": 1}}  # no list where nothing is named
