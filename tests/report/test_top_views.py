"""Top views: a legend, every label inside the figure, titles that do not overlap, the cost
value per panel and the points T drawn where they are."""

import numpy as np
import pytest
import reference
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from stewart_opt.model.design import hexagon_radius
from stewart_opt.model.three_points import ThreePoints
from stewart_opt.report.plot import _legend_handles, draw_top_view, point_positions, top_views

DESIGNS = [
    {"a1": 3.464, "a2": 0.0, "b1": 1.732, "b2": 0.0, "zp": 1.732},
    {"a1": 2.0, "a2": 0.7321, "b1": 1.7321, "b2": 0.0, "zp": 1.0},
    {"a1": 0.43, "a2": 1.57, "b1": 1.0, "b2": 1.0, "zp": 0.29},
    {"a1": 2.18, "a2": 0.64, "b1": 1.73, "b2": 2.4e-5, "zp": 1.16},
    {"a1": 9.5, "a2": 0.1, "b1": 0.2, "b2": 0.1, "zp": 3.0},  # a large base, a small platform
]
TITLES = ["best condition_number", "determinant optimum 1, member 12/45", "t", "mean_singular_value optimum 1", "x"]


def _figure(tmp_path, three_points=None):
    path = tmp_path / "views.png"
    values = [f"cost = {v}" for v in (2.32078, 1.29904, 0.74632, 1.09439, 0.1)]
    top_views(DESIGNS, TITLES, path, values=values, three_points=three_points)
    return path


def test_figure_has_a_legend_and_every_text_inside(tmp_path):
    figure = Figure(figsize=(13.2, 8.4), layout="constrained")
    axes = figure.subplots(2, 3, squeeze=False).ravel()
    for ax, design, title in zip(axes, DESIGNS, TITLES):
        draw_top_view(ax, design, title, "value = 1.0")

    figure.legend(handles=_legend_handles(), loc="outside lower center", ncols=4)
    renderer = FigureCanvasAgg(figure).get_renderer()
    figure.draw(renderer)
    bounds = figure.bbox
    texts = [t for ax in axes for t in ax.texts] + [ax.title for ax in axes]
    assert figure.legends and len(figure.legends[0].get_texts()) == 4
    for text in texts:
        if not text.get_text():
            continue
        box = text.get_window_extent(renderer)
        assert bounds.x0 - 1 <= box.x0 and box.x1 <= bounds.x1 + 1, text.get_text()
        assert bounds.y0 - 1 <= box.y0 and box.y1 <= bounds.y1 + 1, text.get_text()
    # joint labels stay within their panel's axes (not clipped by it)
    for ax in axes[: len(DESIGNS)]:
        frame = ax.get_window_extent(renderer)
        for text in ax.texts:
            box = text.get_window_extent(renderer)
            assert frame.x0 - 2 <= box.x0 and box.x1 <= frame.x1 + 2, text.get_text()
    # titles of neighbouring panels do not overlap
    titles = [ax.title.get_window_extent(renderer) for ax in axes[: len(DESIGNS)]]
    for i, first in enumerate(titles):
        for second in titles[i + 1 :]:
            assert not first.overlaps(second)


def test_panel_shows_the_value_and_the_points_t():
    figure = Figure()
    ax = figure.subplots()
    draw_top_view(ax, DESIGNS[2], "best", "condition_number = 2.32078", ThreePoints(joints=(2, 4, 6)))
    assert "condition_number = 2.32078" in ax.get_title()
    labels = {t.get_text() for t in ax.texts}
    assert {"T1", "T2", "T3"} <= labels
    # the points T are the platform joints B2, B4, B6 seen from above (independent geometry)
    _, platform = reference.joints([DESIGNS[2][n] for n in ("a1", "a2", "b1", "b2", "zp")])
    expected = platform[[1, 3, 5], :2]
    assert point_positions(DESIGNS[2], ThreePoints(joints=(2, 4, 6))) == pytest.approx(expected, abs=1e-12)
    coordinates = ThreePoints(joints=None, coordinates=((0.5, 0.0), (-0.2, 0.4), (-0.3, -0.4)))
    radius = hexagon_radius(DESIGNS[2]["b1"], DESIGNS[2]["b2"])
    assert point_positions(DESIGNS[2], coordinates) == pytest.approx(radius * np.array(coordinates.coordinates))


def test_saved_figure_is_readable_by_others(tmp_path):
    path = _figure(tmp_path)
    assert path.stat().st_size > 10_000 and (path.stat().st_mode & 0o777) == 0o644
