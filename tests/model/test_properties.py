"""Property-based checks (hypothesis) on random architectures, poses and config documents."""

import numpy as np
import reference
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stewart_opt import ConfigError, general_model, parse_config, semi_regular_model

EXAMPLES = settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])

lengths = st.floats(0.2, 3.0)
angles = st.floats(-0.4, 0.4)


@st.composite
def architectures(draw):
    """Random general 6-6 architecture, three points T and a pose with the platform above."""
    base = np.array([[draw(st.floats(-2, 2)), draw(st.floats(-2, 2)), 0.0] for _ in range(6)])
    platform = np.array([[draw(st.floats(-1, 1)), draw(st.floats(-1, 1)), 0.0] for _ in range(6)])
    points = np.array([[np.cos(a), np.sin(a)] for a in (0.0, 2.1, 4.2)]) * draw(st.floats(0.3, 1.5))
    pose = np.array(
        [
            draw(st.floats(-0.3, 0.3)),
            draw(st.floats(-0.3, 0.3)),
            draw(st.floats(0.5, 2.0)),
            draw(angles),
            draw(angles),
            draw(angles),
        ]
    )
    return base, platform, points, pose


def _sigma(base, platform, points, pose):
    M = np.array(general_model()(base=base, platform=platform, points=points, pose=pose, length=1.0)["M"])
    return np.linalg.svd(M, compute_uv=False)


@EXAMPLES
@given(architectures(), st.floats(1e-3, 1e3))
def test_singular_values_invariant_under_uniform_scaling(arch, scale):
    base, platform, points, pose = arch
    scaled_pose = np.concatenate([scale * pose[:3], pose[3:]])
    np.testing.assert_allclose(
        _sigma(scale * base, scale * platform, scale * points, scaled_pose),
        _sigma(base, platform, points, pose),
        rtol=1e-8,
        atol=1e-12,
    )


@EXAMPLES
@given(architectures(), st.floats(-np.pi, np.pi))
def test_singular_values_invariant_under_rotating_the_base_frame(arch, phi):
    base, platform, points, pose = arch
    turn = reference.rotation(0.0, 0.0, phi)
    # the same manipulator described in a base frame turned by phi about z
    rotated_position = turn @ pose[:3]
    rotation = turn @ reference.rotation(*pose[3:])
    roll = np.arctan2(rotation[2, 1], rotation[2, 2])
    pitch = -np.arcsin(np.clip(rotation[2, 0], -1, 1))
    yaw = np.arctan2(rotation[1, 0], rotation[0, 0])
    rotated_pose = np.concatenate([rotated_position, [roll, pitch, yaw]])
    np.testing.assert_allclose(
        _sigma(base @ turn.T, platform, points, rotated_pose),
        _sigma(base, platform, points, pose),
        rtol=1e-8,
        atol=1e-12,
    )


@EXAMPLES
@given(architectures())
def test_condition_number_is_at_least_one(arch):
    sigma = _sigma(*arch)
    assert sigma[0] / sigma[-1] >= 1.0 - 1e-12


@EXAMPLES
@given(st.tuples(lengths, lengths, lengths, lengths, lengths), st.sampled_from([(1, 3, 5), (2, 4, 6), (1, 2, 4)]))
def test_coefficients_sum_to_one(design, joints):
    from stewart_opt import ThreePoints

    out = semi_regular_model(ThreePoints(joints=joints))(
        design=list(design), pose=[0, 0, design[4], 0, 0, 0], length=1.0
    )
    np.testing.assert_allclose(np.array(out["k"]).sum(axis=1), 1.0, atol=1e-9)


leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-5, 50),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["condition_number", "determinant", "a1", "zp", "none"]),
)
keys = st.one_of(
    st.sampled_from(
        [
            "name",
            "variables",
            "three_points",
            "gauge",
            "costs",
            "initial_guesses",
            "random_starts",
            "ipopt",
            "a1",
            "a2",
            "b1",
            "b2",
            "zp",
            "lower",
            "upper",
            "value",
            "joints",
            "coordinates",
            "count",
            "seed",
            "low",
            "high",
            "platform_radius",
            "tol",
        ]
    ),
    st.text(max_size=8),
    st.integers(0, 3),
)
documents = st.recursive(
    leaves,
    lambda children: st.one_of(st.lists(children, max_size=4), st.dictionaries(keys, children, max_size=5)),
    max_leaves=25,
)


@settings(max_examples=400, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(documents)
def test_config_loader_raises_only_its_own_errors(document):
    try:
        parse_config(document, "fuzz.yaml")
    except ConfigError as error:
        assert str(error).startswith("fuzz.yaml: ") and "\n" not in str(error)


VALID = {
    "name": "fuzz",
    "variables": {"a1": {"lower": 0.0, "upper": 5.0}, "zp": {"value": 1.0}},
    "three_points": {"joints": [1, 3, 5]},
    "gauge": "none",
    "costs": ["condition_number"],
    "initial_guesses": [{"name": "g", "a1": 2.0, "a2": 0.5, "b1": 1.5, "b2": 0.2, "zp": 1.0}],
    "random_starts": {"count": 2, "seed": 0, "low": 0.2, "high": 3.0},
    "ipopt": {"tol": 1e-8},
}


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for key, child in node.items():
            yield from _paths(child, prefix + (key,))
    elif isinstance(node, list):
        for index, child in enumerate(node):
            yield from _paths(child, prefix + (index,))


@settings(max_examples=400, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(list(_paths(VALID))[1:]), documents)
def test_config_loader_with_one_value_replaced_raises_only_its_own_errors(path, replacement):
    import copy

    document = copy.deepcopy(VALID)
    node = document
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = replacement
    try:
        config = parse_config(document, "fuzz.yaml")
    except ConfigError as error:
        assert str(error).startswith("fuzz.yaml: ") and "\n" not in str(error)
    else:
        assert config.starts
