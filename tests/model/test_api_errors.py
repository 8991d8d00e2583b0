"""The Python API answers wrong types and shapes with ValueError, not TypeError or CasADi errors."""

import math

import numpy as np
import pytest
import reference

from stewart_opt import Variable, build_problem, design_vector, evaluate_design

FIG4A = [3.464, 0.0, 1.732, 0.0, 1.732]


@pytest.mark.parametrize(
    "design",
    ["a1=1", None, object(), 5.0, [1, 2, 3, 4, "x"], [1, 2, 3, 4], [[1, 2, 3, 4, 5]], np.ones((5, 1)), {"a1": 1}],
    ids=lambda design: "object" if type(design) is object else repr(design),  # an address differs per process
)
def test_bad_designs_are_value_errors(design):
    with pytest.raises(ValueError, match="design"):
        evaluate_design(design)


def test_good_designs_of_every_form_agree():
    sigma = reference.singular_values(FIG4A)
    expected = sigma.max() / sigma.min()
    forms = [FIG4A, tuple(FIG4A), np.array(FIG4A), dict(zip(("a1", "a2", "b1", "b2", "zp"), FIG4A))]
    for form in forms:
        assert math.isclose(evaluate_design(form).cond_M, expected, rel_tol=1e-10)
    assert design_vector(np.array(FIG4A)).shape == (5,)


@pytest.mark.parametrize("bounds", [("x", 2.0), (0.0, None), (float("nan"), 1.0), (True, 2.0), (-1.0, 2.0), (3.0, 2.0)])
def test_bad_bounds_are_value_errors(bounds):
    with pytest.raises(ValueError):
        Variable(*bounds)


def test_variables_that_are_not_variable_objects_are_value_errors():
    with pytest.raises(ValueError, match="a1"):
        build_problem("condition_number", variables={"a1": 3.0})
