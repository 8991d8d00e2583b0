"""`stewart-opt evaluate --design D --workspace CONFIG --certify`: the JSON record, bad input, the missing extra."""

import json
import math

import numpy as np
import reference
import yaml
from cli_driver import cli_many

from stewart_opt.certify import arb as arb_support
from stewart_opt.cli import main

FIG4B = "a1=2,a2=0.7321,b1=1.7321,b2=0,zp=1"


def _workspace(tmp_path, rotation, translation=None):
    path = tmp_path / "workspace.yaml"
    workspace = {"rotation_deg": rotation, "samples": "corners", "verify": {"grid": 3}}
    if translation:
        workspace["translation"] = translation
    path.write_text(yaml.safe_dump({"workspace": workspace}))
    return path


def test_certified_json_bounds_a_yaw_range(tmp_path, capsys):
    path = _workspace(tmp_path, {"yaw": [0, 30]})
    code = main(["evaluate", "--design", FIG4B, "--workspace", str(path), "--certify", "--gap", "0.02", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    certified = json.loads(out)["certified"]
    base, platform = reference.joints([2, 0.7321, 1.7321, 0, 1])
    cond = [
        np.linalg.cond(reference.pose_M(base, platform, platform[[0, 2, 4], :2], [0, 0, 1, 0, 0, math.radians(y)]))
        for y in np.linspace(0, 30, 301)
    ]
    assert certified["status"] == "certified"
    assert max(cond) * (1 - 1e-12) <= certified["cond_M"]["upper"] <= max(cond) * 1.02 + 1e-12
    assert certified["gap"] == 0.02 and certified["boxes"] >= 1


def test_singular_yaw_range_gives_a_null_bound(tmp_path, capsys):
    path = _workspace(tmp_path, {"yaw": [80, 95]})
    code = main(["evaluate", "--design", FIG4B, "--workspace", str(path), "--certify"])
    out, _ = capsys.readouterr()
    assert code == 7
    assert "null (not certified)" in out and "singular pose cannot be excluded" in out


def test_bad_gap_and_certify_without_workspace_exit_2(tmp_path, capsys):
    path = _workspace(tmp_path, {"yaw": [0, 10]})
    assert main(["evaluate", "--design", FIG4B, "--workspace", str(path), "--certify", "--gap", "-1"]) == 2
    assert "--gap" in capsys.readouterr().err
    assert main(["evaluate", "--design", FIG4B, "--certify"]) == 2
    assert "--certify" in capsys.readouterr().err


def test_missing_python_flint_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(arb_support, "arb", None)
    path = _workspace(tmp_path, {"yaw": [0, 10]})
    assert main(["evaluate", "--design", FIG4B, "--workspace", str(path), "--certify"]) == 2
    err = capsys.readouterr().err
    assert "[certify]" in err and "flint" in err and len(err.strip().splitlines()) == 1


def test_exit_status_tells_certified_singular_and_budget_apart(tmp_path):
    """Through a subprocess: 0 the gap reached, 7 a singular pose not excluded, 8 the budget short of the gap."""
    certified, singular = _workspace(tmp_path, {"yaw": [0, 10]}), tmp_path / "singular.yaml"
    singular.write_text(yaml.safe_dump({"workspace": {"rotation_deg": {"yaw": [80, 95]}, "samples": "corners"}}))
    base = ["evaluate", "--design", FIG4B, "--certify", "--json", "--workspace"]
    runs = cli_many(
        [
            base + [str(certified), "--gap", "0.05"],
            base + [str(singular)],
            base + [str(certified), "--gap", "1e-6", "--max-boxes", "3"],
        ]
    )
    statuses = [status for status, _, _ in runs]
    assert statuses == [0, 7, 8], [err for _, _, err in runs]
    records = [json.loads(out)["certified"] for _, out, _ in runs]
    assert records[0]["status"] == "certified"
    assert records[1]["cond_M"]["upper"] is None and records[1]["status"] == "singular"
    assert records[2]["status"] == "budget" and records[2]["cond_M"]["upper"] is not None
