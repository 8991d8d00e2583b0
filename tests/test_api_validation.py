"""Bad arguments at the public API give one clear ValueError or TypeError naming them, never a
CasADi, SWIG or attribute error from inside."""

import numpy as np
import pytest

import stewart_opt as so

FIG4A = [3.464, 0.0, 1.732, 0.0, 1.732]


@pytest.mark.parametrize(
    ("call", "error", "message"),
    [
        (
            lambda: so.evaluate_design(FIG4A, pose_rad=[0, 0, 1.7, 0, 0]),
            ValueError,
            r"pose must have 6 entries .* \(5,\)",
        ),
        (lambda: so.evaluate_design(FIG4A, pose_rad=np.zeros((3, 6))), ValueError, r"one pose .* evaluate_designs"),
        (lambda: so.evaluate_design(FIG4A, pose_rad=[0, 0, 1.7, 10, 0, 0]), ValueError, r"roll = 10 rad .* radians"),
        (lambda: so.evaluate_design(FIG4A, three_points=(2, 4, 6)), TypeError, r"ThreePoints\(joints=\(2, 4, 6\)\)"),
        (lambda: so.evaluate_design(FIG4A, length=0), ValueError, r"length \(L of J\) must be a finite number > 0"),
        (lambda: so.evaluate_design(FIG4A, length="1"), TypeError, r"length \(L of J\) must be a number"),
        (
            lambda: so.evaluate_design({"a1": 3.464, "a2": 0, "b1": 1.732, "b2": 0, "z_p": 1.732}),
            ValueError,
            r"unknown key 'z_p' \(did you mean 'zp'\?\)",
        ),
        (lambda: so.build_problem("condition_number", gauge="none"), TypeError, r"Gauge\('none'\)"),
        (lambda: so.Gauge("nnone"), ValueError, r"did you mean 'none'"),
        (lambda: so.build_problem("condition_number", three_points=[1, 3, 5]), TypeError, r"ThreePoints"),
        (lambda: so.build_problem("condition_number", length=-1.0), ValueError, r"length \(L of J\)"),
        (lambda: so.evaluate_designs([[1, 2, 3]]), ValueError, r"array \(N, 5\) .* got shape \(1, 3\)"),
        (lambda: so.evaluate_designs([FIG4A, [1, 2]]), ValueError, r"designs row 1: design needs 5 values"),
        (lambda: so.evaluate_designs(np.ones((2, 4))), ValueError, r"array \(N, 5\)"),
        (lambda: so.evaluate_designs([FIG4A, [1, -1, 1, 1, 1]]), ValueError, r"designs row 1: .* a2 negative"),
        (lambda: so.evaluate_designs([FIG4A], np.ones((2, 5))), ValueError, r"poses must have 6 entries"),
        (
            lambda: so.build_problem("condition_number", {"z_p": so.Variable()}),
            ValueError,
            r"'z_p' \(did you mean 'zp'\?\)",
        ),
        (lambda: so.Workspace(rotation_deg={"yew": (0, 1)}), ValueError, r"'yew' \(did you mean 'yaw'\?\)"),
        (
            lambda: so.evaluate_design(FIG4A, pose_rad=[0] * 6, pose_deg=[0] * 6),
            TypeError,
            r"pose_rad \(radians\) or pose_deg",
        ),
        (lambda: so.evaluate_designs([FIG4A], poses_deg=[1, 2, 3]), ValueError, r"poses_deg must have 6 entries"),
        (lambda: so.evaluate_over_poses(FIG4A), TypeError, r"exactly one of offsets_rad .* offsets_deg"),
        (lambda: so.evaluate_over_poses(FIG4A, [[0, 0, 0, 0, 0, 1]], length=0.0), ValueError, r"length"),
    ],
    ids=lambda value: value if isinstance(value, str) else None,
)
def test_a_bad_argument_is_named_in_one_sentence(call, error, message):
    with pytest.raises(error, match=message) as raised:
        call()
    assert "\n" not in str(raised.value)


@pytest.fixture(scope="module")
def solver():
    return so.Solver(so.build_problem("condition_number"))


def test_a_solver_refuses_several_starts_for_solve_and_names_solve_many(solver):
    with pytest.raises(ValueError, match=r"solve takes one start .* solve_many"):
        solver.solve(np.ones((20, 5)))


def test_a_bad_start_of_solve_many_is_named_by_row_before_anything_is_solved(solver, monkeypatch):
    solved = []
    monkeypatch.setattr(solver, "solve", lambda *arguments: solved.append(arguments))
    with pytest.raises(ValueError, match=r"starts row 1: start values must be >= 0"):
        solver.solve_many([FIG4A, [1, -1, 1, 1, 1]])
    with pytest.raises(ValueError, match=r"starts row 0: design has unknown key 'zz'"):
        solver.solve_many([{"a1": 1, "a2": 1, "b1": 1, "b2": 1, "zz": 1}])
    with pytest.raises(ValueError, match=r"number of starts must be an integer >= 1"):
        solver.solve_many(0)
    assert not solved


def test_solvers_and_results_have_a_readable_repr(solver):
    assert repr(solver).startswith("Solver(cost='condition_number', jacobian='M'")
    result = solver.solve(FIG4A, "fig4a")
    assert repr(result).startswith("SolveResult(cost='condition_number', start='fig4a', success=")
    box = so.Workspace(rotation_deg={"yaw": (0, 10)})
    workspace_solver = so.WorkspaceSolver("worst_condition_number", box)
    assert repr(workspace_solver).startswith("WorkspaceSolver(cost='worst_condition_number', jacobian='M', samples=")


def test_the_former_pose_argument_is_radians_and_warns():
    """`pose=` (radians, its former name) still gives pose_rad's values, with a DeprecationWarning
    naming both new names; pose_deg gives the same in degrees."""
    pose_rad = [0.05, 0, 1.7, 0.1, -0.05, 0.2]
    pose_deg = [*pose_rad[:3], *np.degrees(pose_rad[3:])]
    with pytest.warns(DeprecationWarning, match=r"pose_rad=.*pose_deg="):
        legacy = so.evaluate_design(FIG4A, pose=pose_rad)
    assert legacy.cond_M == so.evaluate_design(FIG4A, pose_rad=pose_rad).cond_M
    assert abs(so.evaluate_design(FIG4A, pose_deg=pose_deg).cond_M - legacy.cond_M) <= 1e-12 * legacy.cond_M
    with pytest.raises(TypeError, match=r"not both"), pytest.warns(DeprecationWarning):
        so.evaluate_design(FIG4A, pose=pose_rad, pose_rad=pose_rad)
