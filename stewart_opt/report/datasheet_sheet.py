"""A design's data sheet as Markdown or one self-contained HTML file, with a dimensioned top and
side view, from the dict of model/datasheet.py (SI) shown in the units of a data sheet: mm, um,
urad, mm/s, deg/s, N/um, kg and Hz.

The sheet dict may also hold `design` (name -> design units), `certified` (proven bounds beside
the sampled worst, `stewart-opt datasheet --certify`) and `binding_limits` (the optimum's active
limits with d best / d limit, nlp/workspace/sensitivity.py).
"""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..model.design import DESIGN_NAMES, design_vector, hexagon_radius
from .plot import BASE_COLOUR, FILE_MODE, LEG_COLOUR, PLATFORM_COLOUR, dimension_axes, draw_top_view, joints

#: (key, label, SI -> display factor, display unit, per-axis names or None for a scalar)
ROWS = (
    ("travel_m", "travel", 1e3, "mm", ("x", "y", "z")),
    ("travel_deg", "travel", 1.0, "deg", ("roll", "pitch", "yaw")),
    ("load_capacity_kg", "load capacity (weight at the payload's com)", 1.0, "kg", None),
    ("stiffness_N_per_m", "stiffness 1 / (K^-1)_jj, least", 1e-6, "N/um", ("x", "y", "z")),
    ("first_frequency_hz", "first natural frequency, least", 1.0, "Hz", None),
    ("resolution_m", "resolution, largest", 1e6, "um", ("x", "y", "z")),
    ("resolution_rad", "resolution, largest", 1e6, "urad", ("roll", "pitch", "yaw")),
    ("velocity_m_s", "speed along one axis, least", 1e3, "mm/s", ("x", "y", "z")),
    ("velocity_rad_s", "speed about one axis, least", math.degrees(1.0), "deg/s", ("roll", "pitch", "yaw")),
)
#: What a certified bound is called beside its sampled value, by the side it bounds.
CERTIFIED = {"lower": "proven >=", "upper": "proven <=", "proven": "proven"}


def _number(value, factor: float = 1.0) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, list):
        return f"{_number(value[0], factor)} .. {_number(value[1], factor)}"
    return f"{value * factor:.4g}"


def _with_bound(value, bound, factor: float) -> str:
    """The sampled value, and beside it the proven bound of a certified sheet's record
    {lower | upper | proven: ...} (n/a: none proven, e.g. a singular pose)."""
    text = _number(value, factor)
    if isinstance(bound, dict):
        for side, name in CERTIFIED.items():
            if side in bound:
                text += f" ({name} {_number(bound[side], factor)})"
    return text


def figure_rows(sheet: dict) -> list[tuple[str, str, str, str]]:
    """(figure, axis, value, unit) per line of the sheet's table; `value` adds the proven bound
    beside the sampled worst when the sheet is certified."""
    rows = []
    certified = sheet.get("certified") or {}
    for key, label, factor, unit, axes in ROWS:
        if key not in sheet:
            continue
        if axes is None:
            rows.append((label, "", _with_bound(sheet[key], certified.get(key), factor), unit))
        else:
            bounds = certified.get(key) or {}
            rows.extend(
                (label, axis, _with_bound(sheet[key].get(axis), bounds.get(axis), factor), unit) for axis in axes
            )
    return rows


def _design_lines(sheet: dict) -> list[str]:
    design, unit = sheet.get("design"), sheet["unit_m"]
    if not design:
        return []
    vector = design_vector(design)
    values = ", ".join(f"{n} = {v * unit * 1e3:.4g} mm" for n, v in zip(DESIGN_NAMES, vector))
    radii = (
        f"base radius {hexagon_radius(vector[0], vector[1]) * unit * 1e3:.4g} mm, platform radius "
        f"{hexagon_radius(vector[2], vector[3]) * unit * 1e3:.4g} mm, height {vector[4] * unit * 1e3:.4g} mm"
    )
    return [values, radii]


def _binding_title(sheet: dict) -> str:
    return (
        f"Binding limits of the {sheet.get('cost', '')} optimum: d best / d limit, the multipliers of the "
        "optimality (KKT) conditions at the optimum, in the limit's own unit (a negative value: relaxing the "
        "limit lowers the best value)"
    )


def _binding_rows(sheet: dict) -> list[tuple[str, str, str, str]]:
    return [
        (item["limit"], _number(item["value"]), item["unit"], f"{item['d_best_d_limit']:.4g} per {item['unit']}")
        for item in sheet.get("binding_limits") or []
    ]


def views_figure(sheet: dict) -> Figure:
    """The dimensioned top view (x-y) and side view (x-z) of the sheet's design at its neutral
    pose, lengths in mm: base and platform radii and the height as dimension lines."""
    vector = design_vector(sheet["design"])
    unit = sheet["unit_m"]
    figure = Figure(figsize=(9.0, 4.6), layout="constrained")
    top, side = figure.subplots(1, 2)
    draw_top_view(top, vector, "top view", unit_m=unit)
    base, platform = joints(vector)
    base_radius, platform_radius = hexagon_radius(vector[0], vector[1]), hexagon_radius(vector[2], vector[3])
    for radius, colour, angle, name in (
        (base_radius, BASE_COLOUR, -60.0, "R base"),
        (platform_radius, PLATFORM_COLOUR, 120.0, "R platform"),
    ):
        end = radius * np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
        top.annotate("", end, (0, 0), arrowprops={"arrowstyle": "->", "color": colour, "lw": 0.8})
        top.annotate(f"{name} {radius * unit * 1e3:.4g} mm", end / 2, fontsize=6.5, color=colour, ha="center",
                     va="bottom", rotation=angle if abs(angle) < 90 else angle - 180)  # fmt: skip
    # side view: joints projected on the x-z plane
    for a, b in zip(base, platform):
        side.plot([a[0], b[0]], [a[2], b[2]], color=LEG_COLOUR, lw=1)
    side.plot(base[:, 0], base[:, 2], "o", color=BASE_COLOUR, ms=4)
    side.plot(platform[:, 0], platform[:, 2], "o", color=PLATFORM_COLOUR, ms=4)
    side.plot([-base_radius, base_radius], [0, 0], "-", color=BASE_COLOUR, lw=2)
    side.plot([-platform_radius, platform_radius], [vector[4]] * 2, "--", color=PLATFORM_COLOUR, lw=2)
    reach = max(base_radius, platform_radius, vector[4])
    x = 1.15 * max(base_radius, platform_radius)
    side.annotate("", (x, vector[4]), (x, 0), arrowprops={"arrowstyle": "<->", "lw": 0.8})
    side.annotate(f"zp {vector[4] * unit * 1e3:.4g} mm", (x, vector[4] / 2), xytext=(4, 0),
                  textcoords="offset points", fontsize=6.5, rotation=90, va="center")  # fmt: skip
    side.annotate(
        "", (base_radius, -0.12 * reach), (-base_radius, -0.12 * reach), arrowprops={"arrowstyle": "<->", "lw": 0.8}
    )
    side.annotate(f"2 R base {2 * base_radius * unit * 1e3:.4g} mm", (0, -0.12 * reach), xytext=(0, -9),
                  textcoords="offset points", fontsize=6.5, ha="center")  # fmt: skip
    side.set_xlim(-1.3 * reach, 1.45 * reach)
    side.set_ylim(-0.35 * reach, vector[4] + 0.35 * reach)
    side.set_aspect("equal")
    side.set_title("side view", fontsize=7.5)
    dimension_axes(side, reach, unit, axes="xz")
    return figure


def _figure_bytes(figure: Figure, kind: str) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format=kind, dpi=120)
    return buffer.getvalue()


def _absent_lines(sheet: dict) -> list[str]:
    return [f"{key}: {why}" for key, why in (sheet.get("absent") or {}).items()]


def _origin_line(origin: str) -> str:
    return f"Computed by `{origin}`: every figure in SI, shown in data-sheet units."


def markdown(sheet: dict, title: str, figure_name: str | None = None, origin: str = "stewart-opt datasheet") -> str:
    """The sheet as Markdown; figure_name: the views' PNG next to it (None: no figure); origin:
    the command that computed it."""
    lines = [
        f"# {title}",
        "",
        _origin_line(origin),
        "",
    ]
    lines += [f"- {line}" for line in _design_lines(sheet)]
    lines += [f"- worst over {sheet['poses']} poses (the workspace's samples and verify grid)", ""]
    if figure_name:
        lines += [f"![dimensioned top and side view]({figure_name})", ""]
    lines += ["| figure | axis | value | unit |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in figure_rows(sheet)]
    absent = _absent_lines(sheet)
    if absent:
        lines += ["", "Not on this sheet:", ""] + [f"- {line}" for line in absent]
    binding = _binding_rows(sheet)
    if binding:
        lines += ["", _binding_title(sheet) + ":", ""]
        lines += ["| limit | value | unit | d best / d limit |", "|---|---|---|---|"]
        lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in binding]
    return "\n".join(lines) + "\n"


def _html_table(header: tuple[str, ...], rows) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def html_page(sheet: dict, title: str, origin: str = "stewart-opt datasheet") -> str:
    """The sheet as one HTML file: the views inlined as a PNG data URI (no other file, no network)."""
    parts = [f"<h1>{html.escape(title)}</h1>", f"<p>{html.escape(_origin_line(origin))}</p>"]
    parts += [f"<p>{html.escape(line)}</p>" for line in _design_lines(sheet)]
    parts.append(f"<p>worst over {sheet['poses']} poses (the workspace's samples and verify grid)</p>")
    if sheet.get("design"):
        image = base64.b64encode(_figure_bytes(views_figure(sheet), "png")).decode("ascii")
        parts.append(f'<img alt="dimensioned top and side view" src="data:image/png;base64,{image}">')
    parts.append(_html_table(("figure", "axis", "value", "unit"), figure_rows(sheet)))
    absent = _absent_lines(sheet)
    if absent:
        parts.append("<p>Not on this sheet:</p><ul>" + "".join(f"<li>{html.escape(a)}</li>" for a in absent) + "</ul>")
    binding = _binding_rows(sheet)
    if binding:
        parts.append(f"<p>{html.escape(_binding_title(sheet))}:</p>")
        parts.append(_html_table(("limit", "value", "unit", "d best / d limit"), binding))
    style = (
        "body{font-family:sans-serif;max-width:60em}td,th{border:1px solid #ccc;padding:2px 8px}"
        "table{border-collapse:collapse}"
    )
    return (
        f'<!DOCTYPE html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
        f"<style>{style}</style></head><body>{''.join(parts)}</body></html>\n"
    )


def write_sheet(sheet: dict, path: str | Path, title: str, origin: str = "stewart-opt datasheet") -> list[Path]:
    """Write the sheet to `path` (.md: Markdown and its views as PATH_STEM_views.png beside it;
    .html: one self-contained file), atomically; the paths written."""
    from ..study.records.run_records import write_text_atomic

    path = Path(path)
    written = []
    if path.suffix == ".html":
        write_text_atomic(path, html_page(sheet, title, origin))
    else:
        figure_name = None
        if sheet.get("design"):
            figure_path = path.with_name(f"{path.stem}_views.png")
            views_figure(sheet).savefig(figure_path, dpi=120)
            figure_path.chmod(FILE_MODE)
            figure_name = figure_path.name
            written.append(figure_path)
        write_text_atomic(path, markdown(sheet, title, figure_name, origin))
    return [path] + written
