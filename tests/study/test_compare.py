"""The cost-function comparison on a small config, against facts found by Nelder-Mead."""

import json

import derivative_free
import numpy as np
import pytest
import reference

from stewart_opt import COSTS
from stewart_opt.cli import main

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

SMALL = """
name: small_compare
initial_guesses:
  - {name: fig4b, a1: 2.0, a2: 0.7321, b1: 1.7321, b2: 0.0, zp: 1.0}
random_starts: {count: 8, seed: 5}
"""


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare")
    (folder / "small.yaml").write_text(SMALL)
    assert main(["compare", str(folder / "small.yaml"), "--out", str(folder / "out"), "--quiet"]) == 0
    assert (folder / "out" / "comparison.png").stat().st_size > 0
    return json.loads((folder / "out" / "comparison.json").read_text())


@pytest.fixture(scope="module")
def independent_best():
    return {cost: derivative_free.multistart(cost) for cost in COSTS}


def _value(cost, design):
    return reference.COST_VALUES[cost](reference.singular_values(design))


@pytest.mark.slow
def test_which_costs_share_an_optimum(comparison, independent_best):
    for pair in comparison["pairs"]:
        first, second = pair["best_of"], pair["is_optimal_for"]
        best_second = independent_best[second][0]
        there = _value(second, independent_best[first][1])
        expected = abs(there - best_second) <= 1e-5 * abs(best_second)
        assert pair["holds"] == expected, pair


def test_groups_are_best_first_with_svd_values(comparison):
    for cost, groups in comparison["groups"].items():
        assert groups, cost
        values = [g["value"] for g in groups]
        assert values == sorted(values, reverse=cost != "condition_number")
        for group in groups:
            design = np.array([group["designs"][0][n] for n in ("a1", "a2", "b1", "b2", "zp")])
            assert group["values"][0][cost] == pytest.approx(_value(cost, design), rel=1e-10)
            assert group["count"] == len(group["starts"]) >= group["distinct_designs"] >= 1


def test_the_table_counts_geometries_and_spectra_apart_and_shows_the_costs_own_value():
    from stewart_opt.study.analysis.compare import compare, format_comparison

    sigma = [2.0, 1.5, 1.2, 1.0, 1.0, 0.9, 0.8, 0.7, 0.6]  # one spectrum for both members of a family
    family = [
        {"cost": "worst_condition_number", "start": name, "success": True, "objective": 3.90939927, "sigma_M": sigma}
        | {"design": {"a1": 2.0, "a2": 0.3, "b1": 1.7, "b2": 0.3, "zp": zp}}
        for name, zp in (("low", 0.9), ("high", 1.1))
    ]
    comparison = compare(family, ["worst_condition_number"])
    group = comparison["groups"]["worst_condition_number"][0]
    assert (group["distinct_geometries"], group["distinct_spectra"], group["count"]) == (2, 1, 2)
    row = next(line for line in format_comparison(comparison).splitlines() if line.startswith("worst_condition"))
    assert row.split()[1:5] == ["1", "3.9093993", "2", "2"] and row.split()[5] == "1"
