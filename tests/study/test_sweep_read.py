"""Reading a large sweep: the parts of the points' documents that repeat are checked once
(parse_config's memo), every point's config equals a memo-free parse of its own document,
and an invalid value at the far end of a large grid is still a one-line error naming it."""

import copy
import hashlib
import itertools
import json
import time
from pathlib import Path

import pytest
import yaml

from stewart_opt.study.config import run_config as config_module
from stewart_opt.study.config.run_config import parse_config
from stewart_opt.study.config.sweep_file import load_sweep, parse_sweep
from stewart_opt.study.errors import ConfigError

BASE = {"costs": ["condition_number", "determinant"], "random_starts": {"count": 3, "seed": 2}, "ipopt": {"tol": 1e-7}}


def _independent(base: dict, grid: dict) -> list:
    """Every point's (values, resolved config) by the definition: a deep copy of the base with
    the values set, parsed on its own (no memo)."""
    out = []
    for combination in itertools.product(*grid.values()):
        values = dict(zip(grid, combination))
        document = copy.deepcopy(base)
        for key, value in values.items():
            node = document
            *path, last = key.split(".")
            for part in path:
                node = node.setdefault(part, {})
            node[last] = copy.deepcopy(value)
        # an inline base is named after the sweep ("sweep" when it has no name)
        out.append((values, parse_config(document, "x", "sweep").to_dict()))
    return out


def test_memoised_read_equals_a_parse_of_every_point_on_its_own():
    # values that a Python dict key would merge (0, 0.0, -0.0; 1, 1.0), a swept section
    # (ipopt) next to sections only the base gives (three_points, gauge)
    grid = {
        "variables.a2.lower": [0, 0.0, -0.0, 0.25],
        "variables.zp.upper": [1, 1.0, 2.5],
        "ipopt.tol": [1e-6, 1e-8],
        "random_starts.seed": [2, 3],
    }
    sweep = parse_sweep({"base": BASE, "grid": grid}, "s.yaml")
    expected = _independent(BASE, grid)
    assert len(sweep.points) == len(expected) == 48
    for point, (values, resolved) in zip(sweep.points, expected):
        assert point.values == values
        # JSON text: tells -0.0 from 0.0 and 1 from 1.0, which == would not
        assert json.dumps(point.config.to_dict(), sort_keys=True) == json.dumps(resolved, sort_keys=True)
    # the fingerprint is the sha256 of the JSON list of every point's values and resolved config
    text = json.dumps(
        [{"values": v, "config": c} for v, c in expected], sort_keys=True, separators=(",", ":"), default=str
    )
    assert sweep.fingerprint() == hashlib.sha256(text.encode()).hexdigest()


def test_the_memo_tells_apart_parts_that_compare_equal():
    # each of these is its own part: == merges 1, 1.0 and True, 0.0 and -0.0; JSON merges keys 1 and "1"
    parts = [1, 1.0, True, 0.0, -0.0, {"1": 5}, {1: 5}, [1], (1,)]
    memo, seen = {}, []
    for part in parts + [copy.deepcopy(p) for p in parts]:  # equal copies: computed once each
        config_module._memoised(memo, "kind", (part,), lambda part=part: seen.append(part) or len(seen))
    assert len(seen) == len(parts)
    assert [repr(p) for p in seen] == [repr(p) for p in parts]


def test_a_value_valid_in_one_point_is_refused_where_it_combines_badly():
    # a1 or a2 up to 0.3 reaches base radius 1 with the other up to 5, not both: how the parts
    # combine is checked at every point, not once per value
    base = {"random_starts": {"count": 1}, "gauge": {"base_radius": 1.0}}
    grid = {"variables.a1.upper": [5.0, 0.3], "variables.a2.upper": [5.0, 0.3]}
    with pytest.raises(ConfigError) as raised:
        parse_sweep({"base": base, "grid": grid}, "s.yaml")
    assert "grid point 3 " in str(raised.value) and raised.value.key == "gauge.base_radius"
    with pytest.raises(ConfigError) as alone:  # the same document parsed on its own
        parse_config(base | {"variables": {"a1": {"upper": 0.3}, "a2": {"upper": 0.3}}}, "p")
    assert alone.value.key == raised.value.key and alone.value.expected == raised.value.expected


def _grid_file(folder, outer: int, inner: int, last_outer="", last_inner=""):
    zp = ", ".join(f"{1.0 + i / 1000:.3f}" for i in range(outer)) + last_outer
    a2 = ", ".join(f"{i / 10000:.4f}" for i in range(inner)) + last_inner
    path = folder / f"sweep_{outer}x{inner}.yaml"
    path.write_text(
        "base: {costs: [condition_number], random_starts: {count: 2}}\n"
        f"grid:\n  variables.zp.upper: [{zp}]\n  variables.a2.lower: [{a2}]\n"
    )
    return path


@pytest.fixture(scope="module")
def reads(tmp_path_factory, monkeypatch_module):
    """(points, seconds, _variable calls) of a 400-point and a 20,000-point read, one after the other."""
    calls = []
    checked = config_module._variable

    def counting(reader, name, spec):
        calls.append(name)
        return checked(reader, name, spec)

    monkeypatch_module.setattr(config_module, "_variable", counting)
    folder = tmp_path_factory.mktemp("read")
    out = {}
    for outer, inner in ((20, 20), (200, 100)):
        path = _grid_file(folder, outer, inner)
        calls.clear()
        start = time.perf_counter()
        sweep = load_sweep(path)
        out[outer * inner] = (len(sweep.points), time.perf_counter() - start, len(calls))
    return out


@pytest.fixture(scope="module")
def monkeypatch_module():
    with pytest.MonkeyPatch.context() as patch:
        yield patch


def test_each_variable_spec_is_checked_once_per_distinct_value(reads):
    points, _, calls = reads[20_000]
    # zp's 200 specs, a2's 100, a1, b1, b2 once each: 303, not five per point (100,000)
    assert points == 20_000 and calls == 200 + 100 + 3


def test_a_large_read_costs_per_point_what_a_small_one_does(reads):
    (small, small_s, _), (large, large_s, _) = reads[400], reads[20_000]
    per_point_ratio = (large_s / large) / (small_s / small)
    # linear in the points (a memo that grew with them, or a scan per point, would show here);
    # generous: the machine is shared and the small read carries the fixed costs
    assert per_point_ratio < 3, f"{large_s:.2f} s for {large} points against {small_s:.3f} s for {small}"


def test_memoised_read_of_a_workspace_grid_equals_a_parse_of_every_point_on_its_own():
    base = yaml.safe_load((Path(__file__).parents[2] / "configs" / "workspace_box.yaml").read_text())
    grid = {
        "costs": [["worst_condition_number"], ["conditioning_index", "worst_min_singular_value"]],
        "constraints.stroke_ratio": [2.0, 3.0],
        "variables.zp.upper": [4.0, 3.0],
    }
    sweep = parse_sweep({"base": base, "grid": grid}, "s.yaml")
    expected = _independent(base, grid)
    assert len(sweep.points) == len(expected) == 8
    for point, (_, resolved) in zip(sweep.points, expected):
        assert json.dumps(point.config.to_dict(), sort_keys=True) == json.dumps(resolved, sort_keys=True)


def test_an_invalid_value_at_the_end_of_a_large_grid_is_a_one_line_error_naming_it(tmp_path):
    path = _grid_file(tmp_path, 200, 100, last_outer=', "high"')
    with pytest.raises(ConfigError) as raised:
        load_sweep(path)
    message = str(raised.value)
    # the first point with the bad value: its 100 points come last in the grid of 201 x 100
    assert raised.value.key == "variables.zp.upper" and "grid point 20000 " in message
    assert message.startswith(str(path)) and "\n" not in message and "'high'" in message
