"""The run's summary table: which value is which for workspace costs, and the warnings a best
design's success could hide (joints of a pair that coincide, legs that touch)."""

from stewart_opt.study.analysis.summary import format_table, summarise


def _record(cost, start, objective, design, **extra):
    names = ("a1", "a2", "b1", "b2", "zp")
    record = {"cost": cost, "start": start, "status": "Solve_Succeeded", "success": True, "objective": objective}
    return record | {"design": dict(zip(names, design))} | extra


def test_a_workspace_cost_shows_its_sample_value_and_its_verified_value():
    records = [
        _record(
            "conditioning_index",
            "s1",
            0.28981,
            [2, 0.3, 1.7, 0.3, 1],
            verified_objective=0.2956,
            workspace={"min_clearance": 0.05},
        ),
        _record(
            "conditioning_index",
            "s2",
            0.2801,
            [2, 0.3, 1.7, 0.3, 1.1],
            verified_objective=0.29,
            workspace={"min_clearance": 0.05},
        ),
    ]
    table = format_table(summarise(records, ["conditioning_index"]))
    assert "best on the samples 0.28981; over samples and verify grid 0.2956 (verified_objective)" in table
    assert "warning" not in table


def test_a_collapsed_pair_and_touching_legs_are_warned_with_their_remedy():
    records = [
        _record(
            "worst_condition_number",
            "s1",
            3.1,
            [2, 0, 1.7, 1e-9, 1],
            verified_objective=3.2,
            workspace={"min_clearance": 0.0},
        )
    ]
    table = format_table(summarise(records, ["worst_condition_number"]))
    assert "base joints of each pair coincide (a2 = 0)" in table and "a2: {lower: ...}" in table
    assert "platform joints of each pair coincide (b2 = 1e-09)" in table
    assert "legs touch in the workspace" in table and "leg_clearance" in table


def test_a_neutral_cost_has_no_verified_line_and_its_own_warnings():
    records = [_record("condition_number", "fig4a", 2.93, [3.464, 0, 1.732, 0, 1.732])]
    table = format_table(summarise(records, ["condition_number"]))
    assert "verify grid" not in table.split("reached:")[0]
    assert table.count("warning:") == 2 and "legs touch" not in table
