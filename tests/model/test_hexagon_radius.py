"""The hexagon's squared circumradius, written once (model.design), against the hexagon built from its
sides: walk a, b, a, b, a, b turning 60 deg at each vertex (every interior angle 120 deg), and measure
the distance of a vertex from the centroid; the same on floats, numpy arrays and CasADi symbols."""

import math

import casadi as ca
import numpy as np
import pytest

from stewart_opt.model.design import hexagon_radius, hexagon_radius_squared, hexagon_radius_squared_gradient
from stewart_opt.model.geometry import hexagon_radius_expr

SIDES = [(1.0, 0.0), (3.464, 0.0), (2.0, 0.7), (1.7, 0.1), (1.0, 1.0), (0.25, 4.0), (1e-3, 2e3)]


def walked_radius_squared(long_side: float, short_side: float) -> float:
    """Squared distance of the first vertex from the centroid of the six vertices walked with cos/sin."""
    vertices, point = [], np.zeros(2)
    for k, side in enumerate([long_side, short_side] * 3):
        vertices.append(point.copy())
        point = point + side * np.array([math.cos(k * math.pi / 3), math.sin(k * math.pi / 3)])
    assert np.allclose(point, 0.0, atol=1e-12 * (long_side + short_side))  # the walk closes
    vertices = np.array(vertices)
    distances = np.sum((vertices - vertices.mean(axis=0)) ** 2, axis=1)
    # three-fold symmetric: the centroid is the circumcentre, every vertex on the circle
    assert np.allclose(distances, distances[0], rtol=1e-12)
    return float(distances[0])


@pytest.mark.parametrize("long_side, short_side", SIDES)
def test_the_squared_radius_is_the_walked_hexagons(long_side, short_side):
    expected = walked_radius_squared(long_side, short_side)
    assert hexagon_radius_squared(long_side, short_side) == pytest.approx(expected, rel=1e-12)
    assert hexagon_radius(long_side, short_side) == pytest.approx(math.sqrt(expected), rel=1e-12)


def test_arrays_and_casadi_symbols_get_the_same_numbers():
    long_sides, short_sides = np.array(SIDES).T
    expected = np.array([walked_radius_squared(a, b) for a, b in SIDES])
    np.testing.assert_allclose(hexagon_radius_squared(long_sides, short_sides), expected, rtol=1e-12)
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    squared = ca.Function("r2", [a, b], [hexagon_radius_squared(a, b)]).map(len(SIDES))
    radius = ca.Function("r", [a, b], [hexagon_radius_expr(a, b)]).map(len(SIDES))
    np.testing.assert_allclose(np.ravel(squared(long_sides, short_sides)), expected, rtol=1e-12)
    np.testing.assert_allclose(np.ravel(radius(long_sides, short_sides)), np.sqrt(expected), rtol=1e-12)


@pytest.mark.parametrize("long_side, short_side", SIDES[:6])
def test_the_gradient_is_the_walked_hexagons_by_central_differences(long_side, short_side):
    step = 1e-6
    expected = [
        (walked_radius_squared(long_side + step, short_side) - walked_radius_squared(long_side - step, short_side))
        / (2 * step),
        (walked_radius_squared(long_side, short_side + step) - walked_radius_squared(long_side, short_side - step))
        / (2 * step),
    ]
    np.testing.assert_allclose(hexagon_radius_squared_gradient(long_side, short_side), expected, rtol=1e-7, atol=1e-9)
