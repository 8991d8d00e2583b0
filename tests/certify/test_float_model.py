"""The numpy-interval model (float_model.py) against independent values, and its arithmetic against exact results.

Enclosures of M (the model's CasADi Functions), of dM/dp_k (central differences of those, and the
closed forms of pose_expressions.py), of legs and joint-angle cosines over several boxes must hold
the values at 10^4 random poses per box and the box's vertices; the outward-rounded operations must
hold the exact (rational) results; a radius shrunk by a fifth must make the containment check fail.
"""

import itertools
import math
import types
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from conftest import FIG4

from stewart_opt.certify.float_intervals import Intervals, matmul
from stewart_opt.certify.float_model import FloatIntervalModel, _second_rotations
from stewart_opt.certify.interval_model import IntervalModel, design_geometry
from stewart_opt.certify.pose_expressions import Constants, pose_terms, rotation_terms
from stewart_opt.model.functions import semi_regular_model
from stewart_opt.model.workspace_indices import evaluate_mapped

DEG = math.pi / 180
OPTIMUM = [3.1700877522525452, 0.2, 1.6233687998205393, 0.2, 2.0015812482130695]
_CORNER = np.array([-0.2, -0.2, 0.2, -10 * DEG, 10 * DEG, 10 * DEG])
_WIDTH = np.array([0.4, 0.4, 0.4, 20 * DEG, 20 * DEG, 20 * DEG])


#: (design, low, high): the six-axis box's worst corner at 1/4 and 1/16 of its widths, other designs and axes.
def _corner_box(fraction):
    """The sub-box of the six-axis box at its worst corner, `fraction` of its widths."""
    inner = np.where(_CORNER > 0, _CORNER - _WIDTH * fraction, _CORNER + _WIDTH * fraction)
    return np.minimum(_CORNER, inner), np.maximum(_CORNER, inner)


#: (design, low, high): the six-axis box's worst corner at 1/4 and 1/16 of its widths, other designs and axes.
BOXES = [
    (OPTIMUM, *_corner_box(1 / 4)),
    (OPTIMUM, *_corner_box(1 / 16)),
    (FIG4["c"], [-0.1, -0.1, -0.1, -4 * DEG, -4 * DEG, -4 * DEG], [0.1, 0.1, 0.1, 4 * DEG, 4 * DEG, 4 * DEG]),
    (FIG4["b"], [-0.05, 0, 0, 0, 0, 20 * DEG], [0.05, 0, 0, 0, 0, 26 * DEG]),
    ([2.2, 0.4, 1.5, 0.3, 1.3], [0.02, 0, 0, -8 * DEG, 2 * DEG, 0], [0.06, 0, 0, 0, 6 * DEG, 0]),
]
COUNT = 10_000
#: The float reference's own error: CasADi's M (~1e-15) and central differences (h = 1e-6: ~1e-9).
SLACK_M, SLACK_DM = 1e-12, 1e-7


def _float_constants(geometry):
    model = IntervalModel(geometry)
    k = [[float(v.mid()) for v in row] for row in model._k]
    edges = [[float(model._edges[r, c].mid()) for r in range(2)] for c in range(3)]
    return Constants(geometry.base.tolist(), geometry.platform[:, :2].tolist(), k, edges, geometry.zp)


NUMPY = types.SimpleNamespace(cos=np.cos, sin=np.sin, sqrt=np.sqrt)


def _full(entries, count):
    return np.stack([np.zeros(count) if e is None else np.broadcast_to(e, (count,)) for e in entries], 1).reshape(
        count, 9, 9
    )


def _poses(low, high, seed):
    low, high = np.asarray(low, float), np.asarray(high, float)
    vertices = np.array(list(itertools.product(*[sorted({a, b}) for a, b in zip(low, high)])))
    return np.vstack([vertices, np.random.default_rng(seed).uniform(low, high, size=(COUNT, 6))])


def _casadi_M(design, offsets):
    poses = offsets + [0, 0, design[4], 0, 0, 0]
    out = evaluate_mapped(semi_regular_model(), {"design": np.array(design), "pose": poses, "length": 1.0}, len(poses))
    return np.asarray(out["M"]), np.asarray(out["leg_lengths"])[:, :, 0]


def _inside(values, mid, rad, slack):
    """True when every value lies in mid +- rad (with the reference's slack)."""
    return bool(np.all(np.abs(values - mid) <= rad + slack))


@pytest.fixture(scope="module", params=range(len(BOXES)))
def case(request):
    design, low, high = BOXES[request.param]
    low, high = np.asarray(low, float), np.asarray(high, float)
    geometry = design_geometry(design)
    box = FloatIntervalModel(geometry).over(low, high)
    offsets = _poses(low, high, request.param)
    M, legs = _casadi_M(design, offsets)
    terms = pose_terms([offsets[:, i] for i in range(6)], _float_constants(geometry), NUMPY)
    active = [k for k in range(6) if high[k] > low[k]]
    closed = np.stack([_full(terms["dM"][k], len(offsets)) for k in active], 1)  # (poses, A, 9, 9)
    # central differences of CasADi's M on 2000 of the poses (the closed forms are checked against them too)
    h = 1e-6
    some = offsets[:2000]
    differences = []
    for k in active:
        step = np.zeros(6)
        step[k] = h
        differences.append((_casadi_M(design, some + step)[0] - _casadi_M(design, some - step)[0]) / (2 * h))
    return types.SimpleNamespace(
        box=box, M=M, legs=legs, closed=closed, differences=np.stack(differences, 1), terms=terms, n=len(offsets)
    )


def test_M_and_legs_are_enclosed(case):
    assert _inside(case.M, *case.box.M, SLACK_M)
    assert np.all(case.legs >= case.box.legs.lo - SLACK_M) and np.all(case.legs <= case.box.legs.hi + SLACK_M)
    cos_base = np.stack(case.terms["cos_base"], 1)
    cos_platform = np.stack(case.terms["cos_platform"], 1)
    for values, enclosure in ((cos_base, case.box.cos_base), (cos_platform, case.box.cos_platform)):
        assert np.all(values >= enclosure.lo - SLACK_M) and np.all(values <= enclosure.hi + SLACK_M)


def test_dM_is_enclosed_against_closed_forms_and_differences(case):
    mid, rad = case.box.dM
    assert np.max(np.abs(case.closed[: len(case.differences)] - case.differences)) < SLACK_DM
    assert _inside(case.closed, mid, rad, SLACK_M)
    assert _inside(case.differences, mid, rad, SLACK_DM)


def test_mutation_a_shrunk_radius_is_caught(case):
    """A fifth off the radius of M or of dM: some sampled value falls outside."""
    mid, rad = case.box.M
    assert not _inside(case.M, mid, 0.8 * rad, SLACK_M)
    mid, rad = case.box.dM
    assert not _inside(case.closed, mid, 0.8 * rad, SLACK_M)


def test_centred_dM_is_tighter_than_the_arb_models():
    design, low, high = BOXES[0]
    geometry = design_geometry(design)
    arb_box = IntervalModel(geometry).over(low, high)
    arb_rad = np.array([[[float(d[r, c].rad()) for c in range(9)] for r in range(9)] for d in arb_box.dM])
    float_rad = FloatIntervalModel(geometry).over(low, high).dM[1]
    natural_rad = FloatIntervalModel(geometry).over(low, high, centred_derivatives=False).dM[1]
    assert float_rad.sum() < 0.85 * arb_rad.sum()
    assert float_rad.sum() < 0.85 * natural_rad.sum()


def test_second_rotations_match_differences():
    angles = np.array([0.13, -0.2, 0.31])
    d2 = _second_rotations(Intervals(np.cos(angles)[None]), Intervals(np.sin(angles)[None]))[0]
    h = 1e-5
    for a in range(3):
        for b in range(3):

            def first(x, b=b):
                _, d = rotation_terms(list(np.concatenate([[0, 0, 0], x])), NUMPY)
                return np.array([[0.0 if v is None else v for v in row] for row in d[b]])

            ea = np.zeros(3)
            ea[a] = h
            numeric = (first(angles + ea) - first(angles - ea)) / (2 * h)
            assert np.max(np.abs(0.5 * (d2.lo[a, b] + d2.hi[a, b]) - numeric)) < 1e-8


def test_interval_operations_hold_the_exact_results():
    rng = np.random.default_rng(3)
    a_lo, b_lo = rng.normal(size=400), rng.normal(size=400)
    a = Intervals(a_lo, a_lo + rng.uniform(0, 1e-3, 400) * (rng.random(400) < 0.5))
    b = Intervals(b_lo, b_lo + rng.uniform(0, 1e-3, 400) * (rng.random(400) < 0.5))
    positive = Intervals(np.abs(a.lo) + 0.5, np.abs(a.lo) + 0.5 + 1e-3)
    for op, result in ((lambda x, y: x + y, a + b), (lambda x, y: x - y, a - b), (lambda x, y: x * y, a * b)):
        for i in range(400):
            ends = [op(Fraction(x), Fraction(y)) for x in (a.lo[i], a.hi[i]) for y in (b.lo[i], b.hi[i])]
            assert Fraction(result.lo[i]) <= min(ends) and max(ends) <= Fraction(result.hi[i])
    quotient = b / positive
    for i in range(400):
        ends = [Fraction(y) / Fraction(x) for x in (positive.lo[i], positive.hi[i]) for y in (b.lo[i], b.hi[i])]
        assert Fraction(quotient.lo[i]) <= min(ends) and max(ends) <= Fraction(quotient.hi[i])
    root = positive.sqrt()
    square = a.square()
    with mpmath.workdps(50):
        for i in range(400):
            assert mpmath.mpf(root.lo[i]) <= mpmath.sqrt(mpmath.mpf(positive.lo[i]))
            assert mpmath.sqrt(mpmath.mpf(positive.hi[i])) <= mpmath.mpf(root.hi[i])
            exact = [Fraction(a.lo[i]) ** 2, Fraction(a.hi[i]) ** 2]
            assert Fraction(square.lo[i]) <= min(exact) and max(exact) <= Fraction(square.hi[i])
    mid, rad = (a * b).mid_rad()
    for i in range(400):
        lo, hi = Fraction((a * b).lo[i]), Fraction((a * b).hi[i])
        assert Fraction(mid[i]) - Fraction(rad[i]) <= lo and hi <= Fraction(mid[i]) + Fraction(rad[i])
    # ends of different shapes (a degenerate lower end broadcast against a wide upper one)
    mixed = Intervals(np.full((3, 1), -0.25), rng.normal(size=(3, 4)) ** 2)
    other = Intervals(rng.normal(size=(3, 4)), rng.normal(size=(3, 4)) ** 2 + 2.0)
    product = mixed * other
    for r, c in itertools.product(range(3), range(4)):
        ends = [Fraction(x) * Fraction(y) for x in (-0.25, mixed.hi[r, c]) for y in (other.lo[r, c], other.hi[r, c])]
        assert Fraction(product.lo[r, c]) <= min(ends) and max(ends) <= Fraction(product.hi[r, c])
    # a sum along an axis: the exact sums of either end inside, each end's own error bound
    terms = Intervals(rng.normal(size=(5, 7)) * 1e3, None)
    terms = Intervals(terms.lo, terms.lo + rng.uniform(0, 1.0, (5, 7)))
    total = terms.sum(axis=1)
    for r in range(5):
        assert Fraction(total.lo[r]) <= sum(Fraction(v) for v in terms.lo[r])
        assert sum(Fraction(v) for v in terms.hi[r]) <= Fraction(total.hi[r])
    # a product summed by matmul: the exact sum of the exact products is inside
    A = Intervals(rng.normal(size=(3, 4)))
    B = rng.normal(size=(4, 2))
    C = matmul(A, B)
    for r in range(3):
        for c in range(2):
            exact = sum(Fraction(A.lo[r, m]) * Fraction(B[m, c]) for m in range(4))
            assert Fraction(C.lo[r, c]) <= exact <= Fraction(C.hi[r, c])


def test_boxes_in_one_call_get_the_enclosures_of_one_at_a_time():
    design, low, high = BOXES[2]
    model = FloatIntervalModel(design_geometry(design))
    low, high = np.asarray(low, float), np.asarray(high, float)
    middle = 0.5 * (low + high)
    lows, highs = np.array([low, middle, low]), np.array([middle, high, high])
    together = model.over_many(lows, highs)
    for b in range(3):
        alone = model.over(lows[b], highs[b])
        for name in ("M", "dM"):
            assert np.array_equal(getattr(together[b], name)[0], getattr(alone, name)[0])
            assert np.array_equal(getattr(together[b], name)[1], getattr(alone, name)[1])
        assert np.array_equal(together[b].legs.lo, alone.legs.lo) and np.array_equal(together[b].legs.hi, alone.legs.hi)
    with pytest.raises(ValueError, match="same active axes"):
        model.over_many(np.array([low, low]), np.array([high, np.where(np.arange(6) == 0, low, high)]))


def test_six_axis_corner_bound_is_above_sampling_and_local_maximisation():
    """certify_box (numpy intervals) on a corner box of the six-axis workspace at 1 %: above the
    sampled and locally maximised worst cond(M) of the independent reference, within the gap."""
    import reference
    from scipy.optimize import minimize

    from stewart_opt.certify import certify_box

    low, high = _corner_box(1 / 8)
    result = certify_box(design_geometry(OPTIMUM), low, high, gap=0.01, max_boxes=20000)
    assert result.status == "certified", result.message
    base, platform = reference.joints(OPTIMUM)

    def cond(offset):
        pose = np.asarray(offset) + [0, 0, OPTIMUM[4], 0, 0, 0]
        return np.linalg.cond(reference.pose_M(base, platform, platform[[0, 2, 4], :2], pose))

    offsets = _poses(low, high, 9)[:2064]
    values = np.array([cond(o) for o in offsets])
    best = values.max()
    for start in offsets[np.argsort(values)[-3:]]:
        found = minimize(lambda x: -cond(x), start, method="L-BFGS-B", bounds=list(zip(low, high)))
        best = max(best, -found.fun)
    assert result.cond_upper >= best * (1 - 1e-12)
    assert result.cond_lower <= best * (1 + 1e-9)
    assert result.cond_upper <= best * 1.01 + 1e-12
