"""docs/reproduction.md: it regenerates byte for byte, and every verdict agrees with an
independent computation (the numpy model and Nelder-Mead, sharing no code with the toolbox)."""

import math
from pathlib import Path

import derivative_free
import numpy as np
import pytest
import reference

from stewart_opt.report import reproduce as rp

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[2]
FIG4 = {case: np.array(design) for case, design in rp.FIG4.items()}


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("docs")
    steps = []
    path, facts = rp.reproduce(out, ROOT / "configs" / "paper_fig4.yaml", steps.append)
    facts.steps = steps
    return path, facts


def test_every_step_is_named_as_it_starts(generated):
    steps = generated[1].steps
    assert steps[0] == "multistart of paper_fig4" and steps[-1] == "figures"
    assert {"local solves from the Fig. 4 designs", "constrained workspace optima"} <= set(steps)


def _openblas_kernels() -> set:
    threadpoolctl = pytest.importorskip("threadpoolctl")
    return {i.get("architecture") for i in threadpoolctl.threadpool_info() if i.get("internal_api") == "openblas"}


def test_report_regenerates_byte_for_byte(generated):
    path, _ = generated
    # The committed report comes from OpenBLAS's Haswell kernels (stewart_opt pins them on
    # x86-64 with AVX2); other kernels round differently and move IPOPT along flat optima.
    kernels = _openblas_kernels()
    if kernels != {"Haswell"}:
        running = sorted(map(str, kernels))
        pytest.skip(f"the report is regenerated with OpenBLAS's Haswell kernels; this machine runs {running}")
    committed = ROOT / "docs" / "reproduction.md"
    assert path.read_bytes() == committed.read_bytes(), "run `stewart-opt reproduce --out docs` and commit"
    for figure in ("fig4_top_views.png", "optima_top_views.png", "cond_vs_zp.png"):
        assert (path.parent / figure).stat().st_size > 0 and (ROOT / "docs" / figure).exists()


def test_claim1_cond_J_is_sqrt2(generated):
    _, facts = generated
    independent = all(
        abs(np.linalg.cond(reference.classical_J(d, reference.hexagon(d[2], d[3])[0])) - math.sqrt(2)) <= rp.COND_J_TOL
        for d in FIG4.values()
    )
    assert rp.claim1_holds(facts) == independent is True


def test_claim2_fig4_are_not_local_minima_of_cond_M(generated):
    _, facts = generated
    for case, design in FIG4.items():
        at_fig4 = reference.COST_VALUES["condition_number"](reference.singular_values(design))
        nearby, _ = derivative_free.local_search("condition_number", design)
        improves = nearby < at_fig4 * (1 - 1e-3)
        assert improves
        assert facts.local[("condition_number", case)]["check"].is_local_optimum == (not improves)
    assert rp.claim2_holds(facts) is False


def _fig4_optimal_independently(cost):
    """Fig. 4 optimal for `cost`: no Nelder-Mead improvement nearby and equal to the multistart best."""
    best, _ = derivative_free.multistart(cost)
    sign = 1.0 if cost in reference.MINIMISED else -1.0
    verdicts = []
    for design in FIG4.values():
        at_fig4 = reference.COST_VALUES[cost](reference.singular_values(design))
        nearby, _ = derivative_free.local_search(cost, design, initial_step=1e-3)
        local = sign * (at_fig4 - nearby) <= 1e-6 * abs(at_fig4)
        verdicts.append(local and abs(at_fig4 - best) <= 1e-6 * abs(best))
    return all(verdicts)


@pytest.mark.slow
@pytest.mark.parametrize("cost", ["determinant", "mean_singular_value", "min_singular_value"])
def test_claim3_per_cost(generated, cost):
    _, facts = generated
    assert rp.claim3_status(facts)[cost] == _fig4_optimal_independently(cost)


def test_determinant_maximisers_are_a_continuum_with_cond_J_sqrt2(generated):
    _, facts = generated
    designs = [derivative_free.multistart("determinant", seeds=(seed,), per_seed=1)[1] for seed in (4, 5, 6)]
    dets = [float(np.prod(reference.singular_values(d))) for d in designs]
    conds = [reference.COST_VALUES["condition_number"](reference.singular_values(d)) for d in designs]
    cond_J = [np.linalg.cond(reference.classical_J(d, 1.0)) for d in designs]  # gauged: platform radius 1
    assert max(dets) - min(dets) <= 1e-8 * max(dets)
    assert max(conds) - min(conds) > 1e-3  # same |det M|, different M: not one design
    assert all(abs(c - math.sqrt(2)) <= 1e-4 for c in cond_J)
    assert rp.det_family_cond_J_gap(facts) <= 1e-6
    assert facts.comparison["groups"]["determinant"][0]["distinct_designs"] > 1


def test_claim4_units(generated):
    _, facts = generated
    design = FIG4["b"]
    independent = np.allclose(
        reference.singular_values(1000 * design), reference.singular_values(design), rtol=1e-12, atol=0
    )
    assert rp.claim4_holds(facts) == independent is True
    # under J with a fixed L the optimal platform radius follows L
    for row in facts.lengths:
        best = row["best"]
        d = np.array([best.design[n] for n in ("a1", "a2", "b1", "b2", "zp")])
        assert np.linalg.cond(reference.classical_J(d, row["length"])) == pytest.approx(best.objective, rel=1e-10)
        assert best.objective == pytest.approx(math.sqrt(2), abs=1e-6)
        assert reference.hexagon(d[2], d[3])[0] == pytest.approx(row["length"], rel=1e-4)
    assert len({round(row["length"], 6) for row in facts.lengths}) == len(facts.lengths) > 1


def test_three_points_change_the_numbers(generated):
    _, facts = generated
    design = FIG4["a"]
    base, platform = reference.joints(design)
    k_default = reference.barycentric(platform[:, :2], platform[[0, 2, 4], :2])
    small = (
        0.5
        * reference.hexagon(design[2], design[3])[0]
        * np.array([[np.cos(a), np.sin(a)] for a in np.radians([-60.0, 60.0, 180.0])])
    )
    k_small = reference.barycentric(platform[:, :2], small)

    def cond_at(points, k):
        q = np.concatenate([[x, y, design[4]] for x, y in points])
        return np.linalg.cond(reference.analytic_M(q, base, k))

    rows = {row["label"]: row for row in facts.three_points}
    assert rows["equilateral, circumradius 0.5 R_b"]["fig4"]["a"] == pytest.approx(cond_at(small, k_small), rel=1e-10)
    assert rows["joints B1, B3, B5 (default)"]["fig4"]["a"] == pytest.approx(
        cond_at(platform[[0, 2, 4], :2], k_default), rel=1e-10
    )
    assert abs(cond_at(small, k_small) - cond_at(platform[[0, 2, 4], :2], k_default)) > 0.1
