"""neutral_costs.Assembly, the one collector of every cost's slacks and rows: bounds in order, the per-slack
starts composed in order (each may read the earlier ones) and satisfying the rows they start, the
factor diagonal bounded only when asked, and no start left silently unset."""

import casadi as ca
import numpy as np
import pytest

from stewart_opt.nlp.costs.neutral_costs import Assembly

H = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])


def _diagonal_positions(constraint) -> list[int]:
    return [
        i
        for i in range(constraint.slack.numel())
        if any(ca.is_equal(constraint.slack[i], d) for d in constraint.diagonal)
    ]


@pytest.mark.parametrize("unique", [False, True])
def test_starts_compose_in_order_and_satisfy_the_rows(unique):
    assembly = Assembly()
    symbol = ca.SX.sym("h", 3, 3)
    block = 0.5 * (symbol + symbol.T)
    t = assembly.scalar("t", 1e-12, lambda numeric: 0.5 * np.linalg.eigvalsh(numeric[0])[0])
    constraint = assembly.psd(
        block - t * ca.SX.eye(3),
        None,
        "lower",
        "cholesky",
        lambda numeric, scalars: numeric[0] - scalars[0][0] * np.eye(3),
        unique_factor=unique,
    )
    formulation = assembly.build(-ca.log(t))
    start = formulation.initial_slack([H])
    assert start[0] == pytest.approx(0.5 * np.linalg.eigvalsh(H)[0])
    rows = ca.Function("rows", [ca.vec(symbol), formulation.slack], [formulation.constraints])
    values = np.ravel(rows(H.ravel(), start))
    assert len(values) == len(formulation.lbg) == len(formulation.ubg)
    assert np.all(formulation.lbg - 1e-12 <= values) and np.all(values <= formulation.ubg + 1e-12)
    expected_lower = np.full(formulation.slack.numel(), -np.inf)
    expected_lower[0] = 1e-12
    diagonal = [1 + i for i in _diagonal_positions(constraint)]
    assert len(diagonal) == 3
    if unique:
        expected_lower[diagonal] = 0.0
    np.testing.assert_array_equal(formulation.slack_lower, expected_lower)
    np.testing.assert_array_equal(formulation.slack_upper, np.inf)


def test_a_slack_without_a_start_needs_the_whole_start():
    assembly = Assembly()
    assembly.variable(ca.SX.sym("e", 2), [0.0, -1.0], np.inf)
    assembly.constrain(ca.SX.sym("g", 2), 0.0, [1.0, 2.0])
    with pytest.raises(ValueError, match="without a start value"):
        assembly.build(0)
    formulation = assembly.build(0, initial=lambda numeric: np.array([1.0, 2.0]))
    np.testing.assert_array_equal(formulation.slack_lower, [0.0, -1.0])
    np.testing.assert_array_equal(formulation.lbg, [0.0, 0.0])
    np.testing.assert_array_equal(formulation.ubg, [1.0, 2.0])
    np.testing.assert_array_equal(formulation.initial_slack(None), [1.0, 2.0])
