"""The data-sheet section (report/datasheet_report.py, `reproduce --datasheet`): its numbers against
an independent evaluation, and the limit it says binds holds on the verify grid.

Each row's design (as printed) is re-evaluated over the samples and the verify grid by the numpy
reference (tests/reference.py: SVD of M, equilibrium leg forces, eig(M_rb^-1 K)); the table's
worst cond(M), max |f_i| and first frequency must be those values at the printed precision.
"""

import math

import numpy as np
import pytest
import reference
import yaml

from stewart_opt.cli import main
from stewart_opt.model.workspace import sample_offsets, verify_offsets
from stewart_opt.report import datasheet_report
from stewart_opt.study.config.run_config import load_config

PHYSICS = reference.PHYSICS_BLOCK
CONFIG = {
    "name": "datasheet_tiny",
    "variables": {name: {"lower": 0.2, "upper": 4.0} for name in ("a1", "a2", "b1", "b2", "zp")},
    "gauge": {"platform_radius": 1.0},
    "physics": PHYSICS,
    "workspace": {
        "translation": {"x": [-0.05, 0.05], "z": [-0.05, 0.05]},
        "rotation_deg": {"roll": [-3, 3]},
        "samples": "corners",
        "verify": {"grid": 3},
    },
    "constraints": {"stroke_ratio": 1.5, "joint_angle_deg": {"base": 60, "platform": 60}, "base_radius": {"max": 2.0}},
    "costs": ["worst_condition_number"],
    "initial_guesses": [{"name": "wide_base", "a1": 2.0, "a2": 0.5, "b1": 1.5, "b2": 0.5, "zp": 1.2}],
}


def _reference_over(design, config):
    """(worst cond(M), max |f_i|, least first frequency) over samples and verify grid, by the reference."""
    offsets = np.unique(np.vstack([sample_offsets(config.workspace), verify_offsets(config.workspace)]), axis=0)
    base, platform = reference.joints(design)
    physics = config.physics
    conds, forces, frequencies = [], [], []
    for offset in offsets:
        pose = offset + np.array([0, 0, design[4], 0, 0, 0])
        sigma = np.linalg.svd(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose), compute_uv=False)
        conds.append(sigma[0] / sigma[-1])
        f, _, _, freq = reference.physics_of(base, platform, pose, physics)
        forces.append(np.max(np.abs(f)))
        frequencies.append(freq[0])
    return max(conds), max(forces), min(frequencies)


def _rows(text):
    """Table rows of the section as lists of cells."""
    lines = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| max")]
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in lines]


def _number(cell):
    return float(cell.split()[0])


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    folder = tmp_path_factory.mktemp("datasheet")
    path = folder / "config.yaml"
    path.write_text(yaml.safe_dump(CONFIG))
    config = load_config(path)
    loose = datasheet_report.solve_point(config, None, None)
    # a force limit 3 % below the unconstrained optimum's largest force: it must bind
    limit = round(0.97 * _reference_over(loose.design, config)[1], 3)
    code = main(
        [
            "reproduce",
            "--datasheet",
            str(path),
            "--out",
            str(folder / "out"),
            "--force-levels",
            f"none,{limit}",
            "--frequency-levels",
            "none",
        ]
    )
    assert code == 0
    return config, limit, (folder / "out" / "datasheet.md").read_text(), folder / "out"


def test_section_and_figure_are_written(section):
    _, _, text, out = section
    assert text.startswith("# ") and "do not edit by hand" in text.splitlines()[2]
    assert "\n## How the optimum moves when the force and frequency limits tighten\n" in text
    assert (out / "datasheet_limits.png").stat().st_size > 1000
    assert "datasheet_limits.png" in text
    assert len(_rows(text)) == 2


def test_each_row_is_its_design_re_evaluated(section):
    config, _, text, _ = section
    for row in _rows(text):
        design = np.array([float(v) for v in row[7:12]])
        cond, force, frequency = _reference_over(design, config)
        # the printed design is rounded to 4 decimals: the indices agree to that order
        assert math.isclose(_number(row[3]), cond, rel_tol=2e-3), (row, cond)
        assert math.isclose(_number(row[4]), force, rel_tol=2e-3), (row, force)
        assert math.isclose(_number(row[5]), frequency, rel_tol=2e-3), (row, frequency)


def test_the_binding_force_limit_holds_and_binds_on_the_verify_grid(section):
    config, limit, text, _ = section
    unlimited, limited = _rows(text)
    assert unlimited[0] == "none" and unlimited[6] == "none"
    assert limited[0] == f"{limit:g} N" and limited[6] == "force"
    config_point = datasheet_report.solve_point(config, limit, None)
    _, force, _ = _reference_over(config_point.design, config)
    assert force <= limit * (1 + 1e-6)
    assert force >= limit * (1 - 1e-3)
    # tightening costs conditioning
    assert _number(limited[3]) >= _number(unlimited[3])


def test_bad_levels_and_configs_without_physics_exit_2(tmp_path, capsys):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(CONFIG))
    code = main(["reproduce", "--datasheet", str(path), "--out", str(tmp_path), "--force-levels", "none,-3"])
    assert code == 2 and "--force-levels" in capsys.readouterr().err
    bare = {key: value for key, value in CONFIG.items() if key != "physics"}
    path.write_text(yaml.safe_dump(bare))
    code = main(["reproduce", "--datasheet", str(path), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "physics" in err and len(err.strip().splitlines()) == 1
