"""Run configs with `certify: {gap, max_boxes}`: certified, certified_feasible, both values in the table."""

import numpy as np
import pytest
import reference
import yaml

from stewart_opt.study.analysis.summary import format_table, summarise
from stewart_opt.study.config.run_config import load_config
from stewart_opt.study.errors import ConfigError
from stewart_opt.study.execution.multistart import run

CONFIG = {
    "name": "certify_demo",
    "variables": {
        "a1": {"lower": 0.5, "upper": 4},
        "a2": {"lower": 0.2, "upper": 4},
        "b1": {"lower": 0.5, "upper": 4},
        "b2": {"lower": 0.2, "upper": 4},
        "zp": {"lower": 0.5, "upper": 4},
    },
    "gauge": {"platform_radius": 1.0},
    "workspace": {"rotation_deg": {"yaw": [0, 20]}, "samples": "corners", "verify": {"grid": 3}},
    "constraints": {"stroke_ratio": 3.0, "joint_angle_deg": {"base": 80, "platform": 80}},
    "costs": ["worst_condition_number"],
    "initial_guesses": [{"name": "wide", "a1": 2.0, "a2": 0.5, "b1": 1.5, "b2": 0.5, "zp": 1.2}],
    "certify": {"gap": 0.02, "max_boxes": 2000},
}


def _write(tmp_path, document):
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


@pytest.fixture(scope="module")
def outcome(tmp_path_factory):
    folder = tmp_path_factory.mktemp("certify_run")
    config = load_config(_write(folder, CONFIG))
    return run(config, folder / "out", progress=False)


def test_records_carry_certified_bounds_and_feasibility(outcome):
    (record,) = outcome.records
    assert record["success"], record.get("failure")
    certified = record["certified"]
    assert certified["status"] == "certified"
    design = [record["design"][n] for n in ("a1", "a2", "b1", "b2", "zp")]
    base, platform = reference.joints(design)
    cond = [
        np.linalg.cond(reference.pose_M(base, platform, platform[[0, 2, 4], :2], [0, 0, design[4], 0, 0, y]))
        for y in np.radians(np.linspace(0, 20, 201))
    ]
    assert certified["cond_M"]["upper"] >= max(cond) * (1 - 1e-12)
    assert certified["cond_M"]["upper"] >= record["workspace"]["worst_cond_M"] * (1 - 1e-12)
    # limits far from active here: every one is proven
    assert record["certified_feasible"] is True
    assert all(v <= 0 for v in record["certified_constraint_excess"].values())


def test_summary_table_shows_the_certified_worst_beside_the_sampled(outcome):
    table = format_table(summarise(outcome.records, ["worst_condition_number"]))
    assert "certified over the box: cond(M) <=" in table and "sampled worst" in table


@pytest.mark.parametrize(
    ("certify", "key"),
    [
        ({"gap": 0}, "certify.gap"),
        ({"gaps": 0.1}, "certify.gaps"),
        ({"max_boxes": 0}, "certify.max_boxes"),
        (3, "certify"),
    ],
)
def test_bad_certify_key_is_a_one_line_error(tmp_path, certify, key):
    with pytest.raises(ConfigError) as error:
        load_config(_write(tmp_path, CONFIG | {"certify": certify}))
    assert key in str(error.value) and "\n" not in str(error.value)


def test_certify_needs_a_workspace(tmp_path):
    document = {k: v for k, v in CONFIG.items() if k not in ("workspace", "constraints")} | {
        "costs": ["condition_number"]
    }
    with pytest.raises(ConfigError, match="certify"):
        load_config(_write(tmp_path, document))


def test_constraint_excess_is_positive_where_a_bound_passes_a_limit():
    from stewart_opt.certify import certify_workspace
    from stewart_opt.model.limits import PoseLimits
    from stewart_opt.model.workspace import Workspace
    from stewart_opt.study.records.certification import constraint_excess

    design = [2.0, 0.5, 1.5, 0.5, 1.2]
    bounds = certify_workspace(design, Workspace(rotation_deg={"yaw": (0, 15)}), gap=0.02, max_boxes=500)
    found_ratio = float(np.max(bounds.leg_length_found[:, 1] / bounds.leg_length_found[:, 0]))
    loose = PoseLimits(stroke_ratio=found_ratio * 1.5, joint_angle_deg=(89.0, 89.0), base_radius_max=5.0)
    assert all(v <= 0 for v in constraint_excess(bounds, loose, design).values())
    # a limit the sampled poses already break, and one between the found value and the bound
    tight = PoseLimits(stroke_ratio=found_ratio * 0.99, leg_length=(0.1, float(bounds.leg_length[:, 1].max()) * 0.999))
    excess = constraint_excess(bounds, tight, design)
    assert excess["stroke_ratio"] > 0 and excess["leg_length_max"] > 0 and excess["leg_length_min"] < 0
