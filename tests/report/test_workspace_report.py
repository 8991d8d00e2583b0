"""The workspace section of docs/reproduction.md: every verdict and number against the independent
numpy model (tests/reference.py) on the same grid, its lines in the committed report, its figures."""

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
import reference

from stewart_opt.nlp.problems.problem import build_problem
from stewart_opt.nlp.solvers.solve import Solver
from stewart_opt.report import reproduce as rp
from stewart_opt.report import workspace_report as wr

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[2]
FIGURES = ("workspace_cond_maps.png", "workspace_worst_poses.png")
#: Relative agreement of cond(M) from the toolbox and from the reference model (both SVDs of M).
COND_RTOL = 1e-9


def reference_offsets(design, levels: int) -> np.ndarray:
    """The report's workspace as offsets (levels^6, 6): +-0.2 platform radii, +-10 deg, built here."""
    radius = reference.hexagon(design[2], design[3])[0]
    shifts = np.linspace(-wr.TRANSLATION_RB * radius, wr.TRANSLATION_RB * radius, levels)
    angles = np.radians(np.linspace(-wr.ROTATION_DEG, wr.ROTATION_DEG, levels))
    return np.array(list(itertools.product(shifts, shifts, shifts, angles, angles, angles)))


def reference_over(design, offsets) -> dict:
    """cond(M), leg lengths and joint angles (degrees) of the reference model at every offset."""
    design = np.asarray(design, dtype=float)
    base, platform = reference.joints(design)
    points = platform[[0, 2, 4], :2]
    k = reference.barycentric(platform[:, :2], points)
    rotations = np.array([reference.rotation(*offset[3:]) for offset in offsets])
    position = offsets[:, :3] + np.array([0.0, 0.0, design[4]])
    joints = position[:, None, :] + np.einsum("nij,kj->nki", rotations, platform)
    t = position[:, None, :] + np.einsum("nij,kj->nki", rotations, np.hstack([points, np.zeros((3, 1))]))
    legs = joints - base
    lengths = np.linalg.norm(legs, axis=-1)
    units = legs / lengths[..., None]
    # M of CONVENTIONS.md, every pose at once: rows k_ij n_i, then the three rigid-distance rows
    M = np.zeros((len(offsets), 9, 9))
    for j in range(3):
        M[:, :6, 3 * j : 3 * j + 3] = k[None, :, j, None] * units
    for row, (a, b) in enumerate(((0, 1), (1, 2), (2, 0))):
        e = t[:, a] - t[:, b]
        e /= np.linalg.norm(e, axis=-1, keepdims=True)
        M[:, 6 + row, 3 * a : 3 * a + 3] = e
        M[:, 6 + row, 3 * b : 3 * b + 3] = -e
    for index in np.random.default_rng(0).choice(len(offsets), min(5, len(offsets)), replace=False):
        pose = offsets[index] + np.array([0, 0, design[4], 0, 0, 0])
        assert np.allclose(M[index], reference.pose_M(base, platform, points, pose), rtol=0, atol=1e-12)
    sigma = np.linalg.svd(M, compute_uv=False)
    normals = rotations[:, :, 2]
    return {
        "cond": sigma[:, 0] / sigma[:, -1],
        "lengths": lengths,
        "base_angle": np.degrees(np.arccos(np.clip(legs[..., 2] / lengths, -1, 1))),
        "platform_angle": np.degrees(np.arccos(np.clip(np.einsum("nki,ni->nk", legs, normals) / lengths, -1, 1))),
        "base": base,
        "joints": joints,
    }


@pytest.fixture(scope="module")
def designs():
    """The report's designs, obtained as the report does: Fig. 4 and the local solves from Fig. 4 (a)."""
    claim = {f"Fig. 4 ({case})": np.array(design) for case, design in rp.FIG4.items()}
    optima = {}
    for cost, target in (("condition_number", claim), ("mean_singular_value", optima)):
        solve = Solver(build_problem(cost)).solve(rp.FIG4["a"], "fig4a")
        assert solve.status == "Solve_Succeeded"
        target[wr.OPTIMUM_LABELS[cost]] = np.array([solve.design[n] for n in ("a1", "a2", "b1", "b2", "zp")])
    return claim, optima


@pytest.fixture(scope="module")
def facts(designs):
    return wr.collect_workspace(*designs)


@pytest.fixture(scope="module")
def independent(designs):
    everything = {**designs[0], **designs[1]}
    return {label: reference_over(d, reference_offsets(d, wr.GRID_LEVELS)) for label, d in everything.items()}


def test_neutral_pose_claim_against_reference(facts, independent):
    minima = {}
    for label, row in facts.claim.items():
        cond = independent[label]["cond"]
        neutral = cond[len(cond) // 2]  # the middle of an odd grid is the zero offset
        below = int(np.sum(cond < neutral * (1 - wr.NEUTRAL_RTOL)))
        minima[label] = below == 0
        assert row.neutral_cond == pytest.approx(neutral, rel=COND_RTOL)
        assert row.min_cond == pytest.approx(cond.min(), rel=COND_RTOL)
        assert row.poses_below_neutral == below
        assert row.neutral_is_minimum == minima[label]
        # the reported place of the minimum is one: the reference model's cond(M) there is the least
        at_min = reference_over(row.design, row.min_offset[None, :])["cond"][0]
        assert at_min == pytest.approx(cond.min(), rel=COND_RTOL)
    expected = True if all(minima.values()) else (False if not any(minima.values()) else None)
    assert wr.neutral_claim_status(facts) == expected
    assert wr.neutral_minimum_designs(facts) == [label for label, holds in minima.items() if holds]


def test_indices_over_the_workspace_against_reference(facts, independent):
    for label, row in {**facts.claim, **facts.optima}.items():
        ref, indices = independent[label], row.indices
        assert len(indices.offsets_rad) == len(ref["cond"]) == wr.GRID_LEVELS**6
        assert indices.worst_cond_M == pytest.approx(ref["cond"].max(), rel=COND_RTOL)
        assert indices.mean_cond_M == pytest.approx(ref["cond"].mean(), rel=COND_RTOL)
        worst_there = reference_over(row.design, indices.worst_pose_rad[None, :])["cond"][0]
        assert worst_there == pytest.approx(ref["cond"].max(), rel=COND_RTOL)
        stroke = ref["lengths"].max(axis=0) / ref["lengths"].min(axis=0)
        assert np.max(indices.stroke_ratio) == pytest.approx(stroke.max(), rel=1e-10)
        assert indices.max_base_angle_deg == pytest.approx(ref["base_angle"].max(), abs=1e-6)
        assert indices.max_platform_angle_deg == pytest.approx(ref["platform_angle"].max(), abs=1e-6)
        # the least clearance, at the pose the toolbox finds it, by dense sampling of the 15 leg pairs
        pose = int(np.argmin(indices.clearance))
        base, joints = ref["base"], ref["joints"][pose]
        sampled = min(
            reference.segment_distance_sampled(base[i], joints[i], base[j], joints[j], count=401)
            for i, j in itertools.combinations(range(6), 2)
        )
        step = ref["lengths"][pose].max() / 400
        assert sampled - step <= indices.min_clearance <= sampled + 1e-12


def test_touching_legs_and_joints_below_the_base(facts, independent, designs):
    everything = {**designs[0], **designs[1]}
    shared = []
    for label, design in everything.items():
        base, platform = reference.joints(design)
        coincide = [
            np.linalg.norm(points[i] - points[j]) <= 1e-12
            for points in (base, platform)
            for i, j in itertools.combinations(range(6), 2)
        ]
        if any(coincide):
            shared.append(label)
    assert wr.touching_legs(facts) == shared  # every touch here is a shared joint, as the report says
    below = [label for label in everything if independent[label]["base_angle"].max() > 90.0]
    assert wr.below_base_plane(facts) == below


def test_family_over_corners_against_reference():
    family = [np.array(d) for d in rp.FIG4.values()]
    result = wr.family_over_corners(family)
    worst = []
    for design in family:
        # the neutral pose and the 2^6 vertices of the workspace box
        corners = np.vstack([np.zeros((1, 6)), reference_offsets(design, 2)])
        worst.append(reference_over(design, corners)["cond"].max())
    assert result["count"] == 3
    assert result["worst_cond"] == pytest.approx((min(worst), max(worst)), rel=COND_RTOL)
    assert result["zp"] == pytest.approx((1.0, 1.732))


def test_section_lines_are_in_the_committed_report(facts):
    report = (ROOT / "docs" / "reproduction.md").read_text()
    figures = {"maps": FIGURES[0], "worst": FIGURES[1]}
    claim = "\n".join(wr.render_claim(facts, figures))
    assert claim in report, "run `stewart-opt reproduce --out docs` and commit"
    lines = set(report.splitlines())
    rows = [line for line in wr.render_optima(facts, figures) if line.startswith("| ")]
    assert len(rows) == 1 + len(facts.claim) + len(facts.optima)  # the header, then one row per design
    assert all(line in lines for line in rows)


def test_figures_are_written(facts, tmp_path):
    for name in FIGURES:
        assert (ROOT / "docs" / name).stat().st_size > 0
    drawn = {label: facts.claim[label] for label in ("Fig. 4 (a)", wr.OPTIMUM_LABELS["condition_number"])}
    maps = wr.cond_maps({label: row.design for label, row in drawn.items()}, tmp_path / "maps.png")
    views = wr.worst_pose_views(drawn, tmp_path / "worst.png")
    for path in (maps, views):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---- the constrained optimum: read from the committed report (full-precision designs), checked here ----


def constrained_rows() -> list[dict]:
    """The rows of the constrained-optimum table of docs/reproduction.md, as numbers."""
    text = (ROOT / "docs" / "reproduction.md").read_text()
    section = text.split("### The workspace optimum under constraints")[1]
    rows = []
    for line in section.splitlines():
        if not line.startswith("| ") or "a1=" not in line:
            continue
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        design = np.array([float(item.split("=")[1]) for item in cells[14].split(",")])
        rows.append(
            {
                "size": float(cells[0]),
                "short_min": float(cells[1]),
                "success": cells[4] == "yes",
                "samples_cond": float(cells[6]),
                "grid_cond": float(cells[7]),
                "design": design,
                "line": line,
            }
        )
    return rows


def sized_offsets(size: float, levels: int) -> np.ndarray:
    """The report's workspace times `size` (platform radius 1), as a grid built here."""
    shifts = np.linspace(-wr.TRANSLATION_RB * size, wr.TRANSLATION_RB * size, levels)
    angles = np.radians(np.linspace(-wr.ROTATION_DEG * size, wr.ROTATION_DEG * size, levels))
    return np.array(list(itertools.product(shifts, shifts, shifts, angles, angles, angles)))


def corners(size: float) -> np.ndarray:
    return np.vstack([np.zeros((1, 6)), sized_offsets(size, 2)])


def limits_hold(ref, design, rtol=1e-6) -> bool:
    stroke = ref["lengths"].max(axis=0) / ref["lengths"].min(axis=0)
    return bool(
        stroke.max() <= wr.STROKE_RATIO * (1 + rtol)
        and ref["base_angle"].max() <= wr.JOINT_ANGLE_DEG[0] * (1 + rtol)
        and ref["platform_angle"].max() <= wr.JOINT_ANGLE_DEG[1] * (1 + rtol)
        and reference.hexagon(design[0], design[1])[0] <= wr.BASE_RADIUS_MAX * (1 + rtol)
    )


def test_constrained_optima_in_the_report_against_reference():
    rows = constrained_rows()
    bounded = [row for row in rows if row.get("short_min") == wr.SHORT_SIDE_MIN]
    assert [row["size"] for row in bounded] == list(wr.SIZES)
    assert all(row["success"] for row in rows)
    for row in rows:
        design = row["design"]
        assert reference.hexagon(design[2], design[3])[0] == pytest.approx(1.0, abs=1e-8)  # the gauge
        grid = reference_over(design, sized_offsets(row["size"], wr.GRID_LEVELS))
        at_corners = reference_over(design, corners(row["size"]))
        # the printed values are rounded to 8 digits, the designs to 10
        assert grid["cond"].max() == pytest.approx(row["grid_cond"], rel=1e-7)
        assert at_corners["cond"].max() == pytest.approx(row["samples_cond"], rel=1e-7)
        assert limits_hold(grid, design)
        assert min(design[1], design[3]) >= row["short_min"] - 1e-9
    # the optimum moves as the workspace grows: every size is worse conditioned and has a higher platform
    worst = [reference_over(r["design"], sized_offsets(r["size"], 3))["cond"].max() for r in bounded]
    assert worst == sorted(worst) and worst[0] < worst[-1]
    heights = [r["design"][4] for r in bounded]
    assert heights == sorted(heights) and heights[0] < heights[-1]
    text = (ROOT / "docs" / "reproduction.md").read_text()
    assert f"zp from {heights[0]:.4g} to {heights[-1]:.4g}" in text


def test_without_the_short_side_bound_the_joints_merge_in_pairs():
    rows = constrained_rows()
    free = [row for row in rows if row["short_min"] == 0.0]
    assert len(free) == 1
    design = free[0]["design"]
    base, platform = reference.joints(design)
    merged = all(
        min(np.linalg.norm(points[i] - points[j]) for i, j in itertools.combinations(range(6), 2)) <= 1e-6
        for points in (base, platform)
    )
    bounded = next(row for row in rows if row["size"] == 1.0 and row["short_min"] == wr.SHORT_SIDE_MIN)
    better = (
        reference_over(design, corners(1.0))["cond"].max()
        < reference_over(bounded["design"], corners(1.0))["cond"].max()
    )
    text = (ROOT / "docs" / "reproduction.md").read_text()
    assert merged and better
    assert ("the joint pairs merge into a 3-3 platform" in text) == merged


def test_bounded_optimum_is_a_local_minimum_on_its_samples():
    """No feasible random perturbation (about 1e-3) of the size-1 optimum lowers the worst cond(M)
    over its samples, by the reference model. The short sides only grow (they sit on their bound);
    b1 follows from the gauge, platform radius 1."""
    row = next(r for r in constrained_rows() if r["size"] == 1.0 and r["short_min"] == wr.SHORT_SIDE_MIN)
    design, poses = row["design"], corners(1.0)
    value = reference_over(design, poses)["cond"].max()
    rng = np.random.default_rng(1)
    feasible, best = 0, np.inf
    for _ in range(120):
        step = 1e-3 * rng.standard_normal(5)
        a1, a2, b2, zp = design[0] * (1 + step[0]), design[1] + abs(step[1]), design[3] + abs(step[3]), design[4]
        zp *= 1 + step[4]
        b1 = (-b2 + np.sqrt(12.0 - 3.0 * b2**2)) / 2.0  # b1^2 + b1 b2 + b2^2 = 3
        trial = np.array([a1, a2, b1, b2, zp])
        ref = reference_over(trial, poses)
        if limits_hold(ref, trial, rtol=0.0):
            feasible += 1
            best = min(best, ref["cond"].max())
    assert feasible >= 10
    assert best >= value * (1 - 1e-6)


def certified_rows() -> list[dict]:
    """The rows of the certified table below the constrained optima, as numbers (None for null)."""
    text = (ROOT / "docs" / "reproduction.md").read_text()
    section = text.split("Certified over the whole continuous box")[1].split("\n- size")[0]
    rows = []
    for line in section.splitlines():
        if not line.startswith("| ") or line.startswith("| size"):
            continue
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        upper = None if cells[3].startswith("null") else float(cells[3])
        rows.append(
            {
                "size": float(cells[0]),
                "short_min": float(cells[1]),
                "upper": upper,
                "found": float(cells[4]),
                "sigma_lower": float(cells[6]),
                "boxes": int(cells[7]),
            }
        )
    return rows


def test_certified_bounds_of_the_constrained_optima_hold_against_reference():
    """Each proven bound is above every cond(M) of the reference model on a dense random set of the
    continuous box and on its grid, and the worst found is a value the reference reaches there."""
    certified = certified_rows()
    designs = {(row["size"], row["short_min"]): row["design"] for row in constrained_rows()}
    assert {(row["size"], row["short_min"]) for row in certified} == set(designs)
    rng = np.random.default_rng(4)
    for row in certified:
        design, size = designs[(row["size"], row["short_min"])], row["size"]
        half = np.array([wr.TRANSLATION_RB] * 3 + [math.radians(wr.ROTATION_DEG)] * 3) * size
        offsets = np.vstack([sized_offsets(size, 3), rng.uniform(-half, half, size=(4000, 6))])
        ref = reference_over(design, offsets)
        assert row["boxes"] <= wr.CERTIFY_BOXES + 1
        assert row["found"] <= ref["cond"].max() * (1 + 1e-5)  # printed to 6 digits
        if row["upper"] is not None:
            assert row["upper"] >= ref["cond"].max() and row["sigma_lower"] > 0
