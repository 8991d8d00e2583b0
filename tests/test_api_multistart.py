"""Multistarts in memory: solve_many equals one solve per start, in order, with forked workers
too; its table has load_results' columns; a result reads under its JSON keys."""

import json
import warnings

import numpy as np
import pytest
import reference

import stewart_opt as so

STARTS = np.random.default_rng(11).uniform(0.3, 3.0, size=(6, 5))
#: the fields that depend on the run's timing, not on the solve
TIMING = ("wall_time_s", "evaluation_time_s", "verify_time_s")


def _same(a, b) -> bool:
    return {k: v for k, v in a.to_json().items() if k not in TIMING} == {
        k: v for k, v in b.to_json().items() if k not in TIMING
    }


@pytest.fixture(scope="module")
def solver():
    return so.Solver(so.build_problem("condition_number"))


@pytest.mark.parametrize("workers", [1, 2])
def test_solve_many_equals_a_solve_per_start(solver, workers):
    serial = [solver.solve(start, f"start {i}") for i, start in enumerate(STARTS)]
    many = solver.solve_many(STARTS, workers=workers)
    assert isinstance(many, so.SolveResults) and len(many) == len(STARTS)
    assert all(_same(a, b) for a, b in zip(serial, many))
    for result in many.successes:
        sigma = reference.singular_values(result.design_vector)
        assert result.objective == pytest.approx(sigma[0] / sigma[-1], rel=1e-9)


def test_a_number_of_starts_is_seeded_and_within_the_bounds():
    problem = so.build_problem("determinant", {"zp": so.Variable(0.5, 2.0)}, gauge=so.Gauge("platform_radius"))
    solver = so.Solver(problem)
    first, again = solver.solve_many(3, seed=5), solver.solve_many(3, seed=5)
    assert [r.start_design for r in first] == [r.start_design for r in again]
    assert all(0.5 <= r.start_design["zp"] <= 2.0 for r in first)
    assert solver.solve_many(3, seed=6)[0].start_design != first[0].start_design


def test_solve_takes_a_mapping_or_a_previous_result(solver):
    from_list = solver.solve(list(STARTS[0]), "s")
    from_mapping = solver.solve(so.design_dict(STARTS[0]), "s")
    assert _same(from_list, from_mapping)
    again = solver.solve(from_list, "again")
    assert again.start_design == from_list.design and again.success


def test_the_table_has_load_results_columns_and_values(solver, tmp_path):
    pandas = pytest.importorskip("pandas")
    many = solver.solve_many(STARTS[:3], names=["a", "b", "c"])
    frame = many.to_frame()
    (tmp_path / "runs.jsonl").write_text("".join(json.dumps(r.to_json()) + "\n" for r in many))
    loaded = so.load_results(tmp_path)
    assert list(frame.columns) == list(loaded.columns)
    pandas.testing.assert_frame_equal(frame.reset_index(drop=True), loaded.reset_index(drop=True), check_dtype=False)
    assert list(frame["start"]) == ["a", "b", "c"] and set(so.DESIGN_NAMES) <= set(frame.columns)
    assert many.best().objective == frame[frame.success]["objective"].min()


def test_attributes_are_the_json_keys_and_the_former_names_warn(solver):
    result = solver.solve(STARTS[0])
    record = result.to_json()
    for name in ("design", "objective", "iterations", "nlp_objective", "design_start_scale", "jacobian"):
        assert getattr(result, name) == record[name], name
    for former, name in (("x", "design"), ("fun", "objective"), ("nit", "iterations"), ("nlp_value", "nlp_objective")):
        with pytest.warns(DeprecationWarning, match=f"{former} is deprecated: use .{name}"):
            assert getattr(result, former) == getattr(result, name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        str(result), repr(result), result.to_json()  # the package reads no former name


def test_the_jacobian_is_recorded():
    problem = so.build_problem("condition_number", jacobian="J", gauge=so.Gauge("none"), length=1.0)
    result = so.Solver(problem).solve([2.0, 0.7, 1.7, 0.1, 1.0])
    assert result.jacobian == "J" and result.to_json()["jacobian"] == "J"
    assert so.Solver(so.build_problem("condition_number")).solve([2.0, 0.7, 1.7, 0.1, 1.0]).jacobian == "M"


@pytest.mark.slow
def test_workspace_solve_many_equals_a_solve_per_start():
    box = so.Workspace(translation={"x": (-0.1, 0.1)}, rotation_deg={"roll": (-5, 5)}, verify_grid=3)
    solver = so.WorkspaceSolver("worst_condition_number", box, constraints=so.PoseLimits(stroke_ratio=2.0))
    starts = STARTS[:4]
    serial = [solver.solve(start, f"start {i}") for i, start in enumerate(starts)]
    many = solver.solve_many(starts, workers=2)
    assert all(_same(a, b) for a, b in zip(serial, many))
    assert many.to_frame()["workspace.worst_cond_M"].notna().all()


def test_best_follows_the_costs_sense(solver):
    from dataclasses import replace

    result = solver.solve(STARTS[0])
    low, high = replace(result, objective=1.0), replace(result, objective=2.0)
    assert so.SolveResults([high, low]).best().objective == 1.0  # cond(M): minimised
    maximised = [replace(r, cost="min_singular_value") for r in (low, high)]
    assert so.SolveResults(maximised).best().objective == 2.0
    assert so.SolveResults(maximised).best("minimise").objective == 1.0
    assert so.SolveResults([replace(low, success=False)]).best() is None
