"""The front benchmark's measures: hypervolume against closed forms, time to a share of it."""

import pytest

pytest.importorskip("pymoo")

from stewart_opt.bench.front import REFERENCE, _time_to, hypervolume  # noqa: E402

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow


def test_hypervolume_of_a_staircase_is_its_area_below_the_reference():
    rx, ry = REFERENCE
    assert hypervolume([(3.0, 1.2)]) == pytest.approx((rx - 3.0) * (ry - 1.2))
    # two non-dominated points: the union of two rectangles; a dominated third adds nothing
    union = (rx - 3.0) * (ry - 1.2) + (3.0 - 2.5) * (ry - 1.4)
    assert hypervolume([(3.0, 1.2), (2.5, 1.4), (4.0, 1.5)]) == pytest.approx(union)
    # points beyond the reference point count for nothing
    assert hypervolume([(rx + 1.0, 1.0), (2.0, ry + 0.1)]) == 0.0
    assert hypervolume([]) == 0.0


def test_time_to_a_share_is_the_first_time_the_volume_reaches_it():
    history = [(1.0, 2.0), (2.5, 9.0), (4.0, 9.95), (6.0, 10.0)]
    assert _time_to(history, 0.99 * 10.0) == 4.0
    assert _time_to(history, 11.0) is None
