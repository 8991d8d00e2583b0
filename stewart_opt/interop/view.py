"""Interactive 3-D view of designs (plotly): base, platform, legs and the points T.

`view(...)` returns a plotly Figure (for notebooks); `write_view(figure, path)` writes it as
one self-contained HTML file (plotly.js inlined, no network needed). With a workspace, a
slider moves the platform through the workspace poses; each leg is coloured by its length
relative to the range that leg covers over the workspace, and every frame shows cond(M).
Needs plotly (`pip install -e ".[view]"`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..model.design import DESIGN_NAMES, design_vector
from ..model.functions import semi_regular_model
from ..model.indices import evaluate_design
from ..model.three_points import ThreePoints
from ..model.workspace import Workspace, absolute_pose, offset_record, sample_offsets, verify_offsets
from ..model.workspace_indices import evaluate_over_poses
from ..study.records.results_file import best_record, optional_module, read_records

#: Most poses one slider carries (each is a frame holding every moving trace).
MAX_SLIDER_POSES = 200
LEG_COLORSCALE = "Viridis"


@dataclass(frozen=True)
class ViewItem:
    """One design to draw: design (5,), a title and extra hover lines (indices, objective)."""

    design: np.ndarray
    title: str
    notes: tuple[str, ...] = ()
    leg_range: np.ndarray | None = field(default=None, compare=False)  # (6, 2) from the run, if known


@dataclass(frozen=True)
class Geometry:
    """Joints of one design at N poses: base (6, 3), platform (N, 6, 3), points T (N, 3, 3),
    leg lengths (N, 6), cond(M) (N,); all in the base frame, in the design's unit."""

    base: np.ndarray
    platform: np.ndarray
    points: np.ndarray
    leg_lengths: np.ndarray
    cond_M: np.ndarray


def geometry(design, offsets: np.ndarray, three_points: ThreePoints = ThreePoints()) -> Geometry:
    """Joints, leg lengths and cond(M) (SVD) of `design` (5,) at the poses neutral + offsets (N, 6)."""
    design = design_vector(design)
    offsets = np.atleast_2d(np.asarray(offsets, dtype=float))
    model = semi_regular_model(three_points)
    platform, points = [], []
    base = None
    for offset in offsets:
        out = model(design=design, pose=absolute_pose(design[4], offset), length=1.0)
        base = np.array(out["base"])
        t = np.array(out["t"])
        # B_i = sum_j k_ij T_j (the barycentric coefficients of the model), in the base frame
        platform.append(np.array(out["k"]) @ t)
        points.append(t)
    indices = evaluate_over_poses(design, offsets, three_points)
    return Geometry(base, np.array(platform), np.array(points), indices.leg_lengths, indices.cond_M)


def workspace_leg_range(design, workspace: Workspace, three_points: ThreePoints = ThreePoints()) -> np.ndarray:
    """(6, 2) [min, max] length of each leg over the workspace's samples and verification grid."""
    offsets = np.vstack([sample_offsets(workspace), verify_offsets(workspace)])
    return evaluate_over_poses(design, offsets, three_points).leg_range


def _number(value) -> str:
    return "n/a" if value is None else ("inf" if value == math.inf else f"{value:.6g}")


def _design_line(design: np.ndarray) -> str:
    return ", ".join(f"{name}={value:.4g}" for name, value in zip(DESIGN_NAMES, design))


def _record_item(record: dict) -> ViewItem:
    verified = record.get("verified_objective")
    notes = [
        f"objective={_number(record.get('objective'))}"
        + (f", verified={_number(verified)}" if verified is not None else ""),
        f"cond(M)={_number(record.get('cond_M'))}, cond(J)={_number(record.get('cond_J'))}",
        f"|det M|={_number(record.get('det_M'))}, min sigma(M)={_number(record.get('min_sigma_M'))}",
        f"start={record.get('start')}, status={record.get('status')}",
    ]
    workspace = record.get("workspace") if isinstance(record.get("workspace"), dict) else {}
    leg_range = workspace.get("leg_range")
    if workspace.get("worst_cond_M") is not None:
        notes.append(f"worst cond(M) over the workspace={_number(workspace['worst_cond_M'])}")
    return ViewItem(
        design=_drawable(design_vector(record["design"])),
        title=f"best {record['cost']}: {_number(record.get('objective') if verified is None else verified)}",
        notes=tuple(notes),
        leg_range=_finite_range(leg_range),
    )


def _finite_range(leg_range) -> np.ndarray | None:
    if leg_range is None:
        return None
    values = np.array([[np.nan if v is None else v for v in row] for row in leg_range], dtype=float)
    return values if values.shape == (6, 2) and np.all(np.isfinite(values)) else None


def _drawable(vector: np.ndarray) -> np.ndarray:
    """`vector`, or ValueError for a platform of zero size (its three points T coincide: no M)."""
    from ..model.design import hexagon_radius

    if hexagon_radius(vector[2], vector[3]) <= 0:
        raise ValueError(f"nothing to draw: a platform of zero size, b1 = b2 = 0 ({_design_line(vector)})")
    return vector


def _design_item(design, title: str | None = None) -> ViewItem:
    vector = _drawable(design_vector(design))
    indices = evaluate_design(vector)
    notes = (
        f"cond(M)={_number(indices.cond_M)}, cond(J)={_number(indices.cond_J)}",
        f"|det M|={_number(indices.det_M)}, min sigma(M)={_number(indices.min_sigma_M)}",
    )
    return ViewItem(vector, title or _design_line(vector), notes)


def _config_workspace(config: dict, source: str) -> Workspace | None:
    raw = config.get("workspace")
    if not raw:
        return None
    from ..study.config.workspace_config import parse_workspace

    return parse_workspace(raw, source)


def _config_three_points(config: dict, source: str) -> ThreePoints:
    raw = config.get("three_points")
    if not raw:
        return ThreePoints()
    # results.json holds the resolved form, ThreePoints.to_config(): {joints: [..]} or {coordinates: [..]}
    try:
        if "joints" in raw:
            return ThreePoints(joints=tuple(raw["joints"]))
        return ThreePoints(joints=None, coordinates=tuple(tuple(p) for p in raw["coordinates"]))
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"{source}: three_points in the results' config: {error}") from None


def items_from_results(directory: str | Path, cost: str | None = None):
    """(items, workspace or None, three points) for the verified best design of each cost of a run."""
    config, records = read_records(directory)
    costs = list(config.get("costs") or dict.fromkeys(r["cost"] for r in records))
    if cost is not None:
        costs = [cost]
    items = []
    for name in costs:
        record = best_record(records, name)
        if record is not None:
            items.append(_record_item(record))
    source = str(directory)
    return items, _config_workspace(config, source), _config_three_points(config, source)


def _slider_offsets(workspace: Workspace | None, max_poses: int) -> np.ndarray:
    if workspace is None:
        return np.zeros((1, 6))
    offsets = sample_offsets(workspace)
    if len(offsets) > max_poses:
        # An even subsample keeps the first (neutral) offset and spans the whole list.
        offsets = offsets[np.unique(np.linspace(0, len(offsets) - 1, max_poses).round().astype(int))]
    return offsets


def _offset_label(offset: np.ndarray) -> str:
    record = offset_record(offset)
    return ", ".join(
        f"d{axis}={record[axis]:+.3g}" if axis in "xyz" else f"{axis}={record[axis]:+.3g} deg"
        for axis in ("x", "y", "z", "roll", "pitch", "yaw")
    )


def _closed(points: np.ndarray) -> np.ndarray:
    return np.vstack([points, points[:1]])


def _fan(points: np.ndarray) -> dict:
    """Mesh3d arguments of a filled polygon (a fan around its centroid)."""
    vertices = np.vstack([points.mean(axis=0), points])
    n = len(points)
    return dict(
        x=vertices[:, 0],
        y=vertices[:, 1],
        z=vertices[:, 2],
        i=[0] * n,
        j=list(range(1, n + 1)),
        k=[(m % n) + 1 for m in range(1, n + 1)],
    )


def _moving_traces(item: ViewItem, geo: Geometry, pose: int, scene: str, relative: np.ndarray, show_scale: bool):
    """The traces that move with the platform, at pose index `pose` (same order in every frame)."""
    header = f"<b>{item.title}</b><br>{_design_line(item.design)}<br>" + "<br>".join(item.notes)
    platform, points, lengths = geo.platform[pose], geo.points[pose], geo.leg_lengths[pose]
    traces = [
        dict(
            type="mesh3d",
            **_fan(platform),
            color="#f28e2b",
            opacity=0.35,
            hoverinfo="skip",
            scene=scene,
            showlegend=False,
        ),
        dict(
            type="scatter3d",
            x=_closed(platform)[:, 0],
            y=_closed(platform)[:, 1],
            z=_closed(platform)[:, 2],
            mode="lines+markers",
            line=dict(color="#d4661c", width=4),
            marker=dict(size=4, color="#d4661c"),
            text=[f"{header}<br>platform joint B{i % 6 + 1}" for i in range(7)],
            hovertemplate="%{text}<br>(%{x:.4g}, %{y:.4g}, %{z:.4g})<extra></extra>",
            scene=scene,
            showlegend=False,
        ),
    ]
    for leg in range(6):
        ends = np.vstack([geo.base[leg], platform[leg]])
        span = "" if item.leg_range is None else " (workspace range {:.5g} .. {:.5g})".format(*item.leg_range[leg])
        colour = dict(
            color=[relative[pose, leg]] * 2,
            colorscale=LEG_COLORSCALE,
            cmin=0.0,
            cmax=1.0,
            width=7,
            showscale=show_scale and leg == 0,
        )
        if show_scale and leg == 0:
            colour["colorbar"] = dict(title=dict(text="leg length<br>in its range"), len=0.5, x=1.0)
        traces.append(
            dict(
                type="scatter3d",
                x=ends[:, 0],
                y=ends[:, 1],
                z=ends[:, 2],
                mode="lines",
                line=colour,
                text=[f"{header}<br>leg {leg + 1}: length {lengths[leg]:.5g}{span}"] * 2,
                hovertemplate="%{text}<extra></extra>",
                scene=scene,
                showlegend=False,
            )
        )
    traces.append(
        dict(
            type="scatter3d",
            x=points[:, 0],
            y=points[:, 1],
            z=points[:, 2],
            mode="markers+text",
            marker=dict(size=6, symbol="diamond", color="#e15759"),
            text=["T1", "T2", "T3"],
            textposition="top center",
            customdata=[[f"{header}<br>point T{j + 1}"] for j in range(3)],
            hovertemplate="%{customdata[0]}<br>(%{x:.4g}, %{y:.4g}, %{z:.4g})<extra></extra>",
            scene=scene,
            showlegend=False,
        )
    )
    return traces


def _fixed_traces(item: ViewItem, geo: Geometry, scene: str):
    header = f"<b>{item.title}</b><br>{_design_line(item.design)}<br>" + "<br>".join(item.notes)
    base = geo.base
    return [
        dict(
            type="mesh3d", **_fan(base), color="#4e79a7", opacity=0.3, hoverinfo="skip", scene=scene, showlegend=False
        ),
        dict(
            type="scatter3d",
            x=_closed(base)[:, 0],
            y=_closed(base)[:, 1],
            z=_closed(base)[:, 2],
            mode="lines+markers",
            line=dict(color="#2f5a85", width=4),
            marker=dict(size=4, color="#2f5a85"),
            text=[f"{header}<br>base joint A{i % 6 + 1}" for i in range(7)],
            hovertemplate="%{text}<br>(%{x:.4g}, %{y:.4g}, %{z:.4g})<extra></extra>",
            scene=scene,
            showlegend=False,
        ),
    ]


def _relative_lengths(item: ViewItem, geo: Geometry) -> np.ndarray:
    """Leg lengths (N, 6) mapped to [0, 1] within each leg's range (the run's, else the poses shown)."""
    if item.leg_range is not None:
        low, high = item.leg_range[:, 0], item.leg_range[:, 1]
    else:
        low, high = geo.leg_lengths.min(axis=0), geo.leg_lengths.max(axis=0)
    span = np.where(high - low > 0, high - low, 1.0)
    # a leg whose length does not change (or a neutral-pose view) sits in the middle of the scale
    middle = np.where(high - low > 0, (geo.leg_lengths - low) / span, 0.5)
    return np.clip(middle, 0.0, 1.0)


def view(
    source=None,
    *,
    designs: Sequence | None = None,
    titles: Sequence[str] | None = None,
    cost: str | None = None,
    workspace: Workspace | None = None,
    three_points: ThreePoints | None = None,
    max_poses: int = MAX_SLIDER_POSES,
):
    """plotly Figure of designs in 3-D, one scene each.

    source: a results directory (the verified best design of each cost, or of `cost`; its
    config's workspace and three points), or one design (mapping or (5,) sequence).
    designs: several designs instead (with optional `titles`). workspace: poses for the slider
    (default: the run's; none for single designs); three_points: default the run's, else B1, B3, B5.
    """
    optional_module("plotly.graph_objects", "view")  # the figure's classes: fail early, naming the extra
    subplots = optional_module("plotly.subplots", "view")
    run_points = ThreePoints()
    if designs is not None:
        titles = list(titles) if titles is not None else [None] * len(designs)
        items = [_design_item(d, t) for d, t in zip(designs, titles, strict=True)]
    elif isinstance(source, str | Path) and Path(source).exists():
        items, run_workspace, run_points = items_from_results(source, cost)
        workspace = workspace if workspace is not None else run_workspace
        if not items:
            raise ValueError(f"{source}: no successful solve{f' of {cost}' if cost else ''} to show")
    elif isinstance(source, Mapping | Sequence | np.ndarray) and not isinstance(source, str):
        items = [_design_item(source)]
    else:
        raise ValueError(f"view needs a results directory or a design, got {source!r}")
    three_points = three_points if three_points is not None else run_points
    offsets = _slider_offsets(workspace, max_poses)
    if workspace is not None:
        # legs are coloured within the range the workspace needs: the run's, else computed here
        items = [
            item
            if item.leg_range is not None
            else replace(item, leg_range=workspace_leg_range(item.design, workspace, three_points))
            for item in items
        ]
    geos = [geometry(item.design, offsets, three_points) for item in items]
    relatives = [_relative_lengths(item, geo) for item, geo in zip(items, geos)]

    columns = 1 if len(items) == 1 else 2
    rows = math.ceil(len(items) / columns)
    figure = subplots.make_subplots(
        rows=rows,
        cols=columns,
        specs=[[{"type": "scene"}] * columns for _ in range(rows)],
        subplot_titles=[item.title for item in items],
        horizontal_spacing=0.02,
        vertical_spacing=0.06,
    )
    moving, scenes = [], []
    for index, (item, geo, relative) in enumerate(zip(items, geos, relatives)):
        scene = "scene" if index == 0 else f"scene{index + 1}"
        scenes.append(scene)
        for trace in _fixed_traces(item, geo, scene):
            figure.add_trace(trace)
        first = len(figure.data)
        for trace in _moving_traces(item, geo, 0, scene, relative, show_scale=index == 0 and workspace is not None):
            figure.add_trace(trace)
        moving.append(list(range(first, len(figure.data))))
        every = np.vstack([geo.base, geo.platform.reshape(-1, 3), geo.points.reshape(-1, 3)])
        low, high = every.min(axis=0), every.max(axis=0)
        pad = 0.08 * float(np.max(high - low))
        low, high = low - pad, high + pad
        figure.layout[scene].update(
            xaxis=dict(range=[low[0], high[0]], title="x"),
            yaxis=dict(range=[low[1], high[1]], title="y"),
            zaxis=dict(range=[low[2], high[2]], title="z"),
            aspectmode="manual",
            aspectratio=dict(zip("xyz", (high - low) / np.max(high - low))),
            camera=dict(eye=dict(x=1.2, y=-1.2, z=0.75)),
        )
    titles_now = list(figure.layout.annotations)

    def annotation_dicts(pose: int):
        out = []
        for annotation, item, geo in zip(titles_now, items, geos):
            entry = annotation.to_plotly_json()
            entry["text"] = f"{item.title}<br>cond(M) = {_number(geo.cond_M[pose])} at this pose"
            out.append(entry)
        return out

    figure.update_layout(
        annotations=annotation_dicts(0),
        margin=dict(l=0, r=0, t=110, b=0),
        height=520 * rows if workspace is None else 520 * rows + 90,
        title=dict(
            text="neutral pose" if workspace is None else f"pose 1/{len(offsets)}: {_offset_label(offsets[0])}",
            x=0.01,
            xanchor="left",
            y=0.99,
            yanchor="top",
        ),
        hoverlabel=dict(align="left"),
    )
    if workspace is not None and len(offsets) > 1:
        frames = []
        for pose in range(len(offsets)):
            data = [
                trace
                for index, (item, geo, relative, scene) in enumerate(zip(items, geos, relatives, scenes))
                for trace in _moving_traces(item, geo, pose, scene, relative, show_scale=index == 0)
            ]
            # plain dicts: plotly validates each frame once, when they are set on the figure
            frames.append(
                dict(
                    name=str(pose),
                    data=data,
                    traces=[i for group in moving for i in group],
                    layout=dict(
                        annotations=annotation_dicts(pose),
                        title=dict(text=f"pose {pose + 1}/{len(offsets)}: {_offset_label(offsets[pose])}"),
                    ),
                )
            )
        figure.frames = frames
        step_args = {"mode": "immediate", "frame": {"duration": 0, "redraw": True}, "transition": {"duration": 0}}
        figure.update_layout(
            sliders=[
                dict(
                    active=0,
                    currentvalue=dict(prefix="workspace pose "),
                    pad=dict(t=10),
                    steps=[
                        dict(label=str(pose + 1), method="animate", args=[[str(pose)], step_args])
                        for pose in range(len(offsets))
                    ],
                )
            ]
        )
    return figure


def write_view(figure, path: str | Path) -> Path:
    """Write `figure` as one self-contained HTML file (plotly.js inlined: opens with no network),
    atomically (temporary file, then rename): a full disk leaves any previous view intact."""
    from ..study.records.run_records import write_text_atomic

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # include_mathjax=False and no CDN: the page must not reach for any URL.
    html = figure.to_html(include_plotlyjs=True, include_mathjax=False, full_html=True, auto_play=False)
    write_text_atomic(path, html)
    return path


__all__ = ["Geometry", "ViewItem", "geometry", "items_from_results", "view", "write_view"]
