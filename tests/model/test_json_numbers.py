"""The one convention for numbers JSON has no literal for: null in the file, the path and kind named
under "non_finite", the text strict JSON; parts made strict on their own fold into the whole; the
records of the model, the solvers and the config follow it."""

import dataclasses
import json
import math

import numpy as np
import pytest

from stewart_opt.model.indices import evaluate_design
from stewart_opt.model.json_numbers import strict, strict_json
from stewart_opt.model.workspace_indices import evaluate_over_poses


def _strict_load(text: str):
    def refuse(constant):
        raise ValueError(f"not strict JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


RECORD = {
    "cost": "worst_condition_number",
    "objective": math.inf,
    "n": 3,
    "flag": True,
    "workspace": {"worst_cond_M": -math.inf, "legs": [1.0, math.nan, 2.5], "pose": {"x": 0.1}},
    "rows": [[0.5, -math.inf], (math.nan, 1.0)],
    "note": None,
}


def test_inf_minus_inf_and_nan_are_null_in_the_file_and_named_with_their_kind():
    text = strict_json(RECORD)
    assert "Infinity" not in text and "NaN" not in text
    assert _strict_load(text) == {
        "cost": "worst_condition_number",
        "objective": None,
        "n": 3,
        "flag": True,
        "workspace": {"worst_cond_M": None, "legs": [1.0, None, 2.5], "pose": {"x": 0.1}},
        "rows": [[0.5, None], [None, 1.0]],
        "note": None,
        "non_finite": {
            "objective": "inf",
            "workspace.worst_cond_M": "-inf",
            "workspace.legs[1]": "nan",
            "rows[0][1]": "-inf",
            "rows[1][0]": "nan",
        },
    }


def test_every_named_path_holds_a_null_and_gives_the_number_back():
    loaded = _strict_load(strict_json(RECORD))
    numbers = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
    for path, kind in loaded["non_finite"].items():
        parent, key = _walk(loaded, path)
        assert parent[key] is None
        parent[key] = numbers[kind]
    del loaded["non_finite"]
    assert json.dumps(loaded, sort_keys=True) == json.dumps(
        {**RECORD, "rows": [[0.5, -math.inf], [math.nan, 1.0]]}, sort_keys=True
    )


def _walk(record, path: str):
    """(container, key) that `path` ('a.b[2][0]') names in `record`."""
    steps = []
    for part in path.split("."):
        name, *indices = part.replace("]", "").split("[")
        steps += [name, *map(int, indices)]
    for step in steps[:-1]:
        record = record[step]
    return record, steps[-1]


def test_a_part_made_strict_on_its_own_folds_into_the_whole():
    part = strict({"cond": math.inf, "sigma": np.array([1.0, np.nan])})
    assert part == {"cond": None, "sigma": [1.0, None], "non_finite": {"cond": "inf", "sigma[1]": "nan"}}
    whole = strict({"objective": -math.inf, "workspace": part} | strict({"worst": math.nan}))
    assert whole["non_finite"] == {
        "worst": "nan",
        "objective": "-inf",
        "workspace.cond": "inf",
        "workspace.sigma[1]": "nan",
    }
    assert whole["workspace"] == {"cond": None, "sigma": [1.0, None]}
    assert strict(whole) == whole
    assert "non_finite" not in strict({"a": 1.0, "b": [np.float64(2.0)], "c": np.int64(3)})
    assert json.dumps(strict({"b": np.float32(0.5), "c": np.int64(3)})) == '{"b": 0.5, "c": 3}'


def test_a_singular_designs_indices_name_their_infinite_condition_numbers():
    indices = evaluate_design([0.0, 0.0, 0.0, 0.0, 1.0])  # a point base and platform: singular
    record = _strict_load(json.dumps(indices.to_json(), allow_nan=False))
    assert record["singular"] is True and record["cond_M"] is None
    assert record["non_finite"]["cond_M"] == "inf"


def test_workspace_indices_name_what_is_not_finite():
    over = evaluate_over_poses([2.0, 0.5, 1.0, 1.0, 1.2], np.zeros((2, 6)), clearance=False)
    record = _strict_load(json.dumps(over.to_json(per_pose=True), allow_nan=False))
    assert record["min_clearance"] is None and record["non_finite"]["min_clearance"] == "inf"
    assert record["per_pose"]["clearance"] == [None, None]
    assert record["non_finite"]["per_pose.clearance[1]"] == "inf"
    assert record["worst_cond_M"] == pytest.approx(over.worst_cond_M)


def test_a_config_with_an_unbounded_variable_names_its_upper_bound():
    from stewart_opt.nlp.problems.problem import Variable
    from stewart_opt.study.config.run_config import load_config

    config = load_config("configs/workspace_demo.yaml")
    assert "non_finite" not in config.to_dict()
    variables = dict(config.variables) | {"zp": Variable(0.5, math.inf)}
    unbounded = dataclasses.replace(config, variables=variables)
    resolved = _strict_load(json.dumps(unbounded.to_dict(), allow_nan=False))
    assert resolved["variables"]["zp"] == {"lower": 0.5, "upper": None}
    assert resolved["non_finite"] == {"variables.zp.upper": "inf"}


def test_a_solve_record_names_what_is_not_finite_and_stays_readable():
    from stewart_opt.nlp.workspace.records import WorkspaceSolveResult
    from stewart_opt.study.records.results_file import readable_record

    design = dict(zip(("a1", "a2", "b1", "b2", "zp"), (0.0, 0.0, 0.0, 0.0, 1.0)))
    over = evaluate_over_poses([2.0, 0.5, 1.0, 1.0, 1.2], np.zeros((1, 6)), clearance=False)
    result = WorkspaceSolveResult(
        cost="worst_condition_number",
        start="s0",
        design=design,
        objective=math.inf,
        success=False,
        status="Maximum_Iterations_Exceeded",
        message="",
        iterations=3,
        wall_time_s=0.1,
        nlp_objective=-math.inf,
        objective_mismatch=True,
        indices=evaluate_design(list(design.values())),
        start_design=design,
        failure="IPOPT did not converge",
        verified_objective=math.nan,
        workspace=over.to_json(),
    )
    record = _strict_load(json.dumps(result.to_json(), allow_nan=False))
    assert {k: record[k] for k in ("objective", "nlp_objective", "verified_objective", "cond_M")} == dict.fromkeys(
        ("objective", "nlp_objective", "verified_objective", "cond_M")
    )
    assert record["non_finite"] == {
        "objective": "inf",
        "cond_M": "inf",
        "cond_J": "inf",
        "nlp_objective": "-inf",
        "verified_objective": "nan",
        "workspace.min_clearance": "inf",
    }
    assert record["workspace"]["min_clearance"] is None and "non_finite" not in record["workspace"]
    assert readable_record(record)  # the reader of results.json takes it, as a record without the list
    assert readable_record({k: v for k, v in record.items() if k != "non_finite"})
