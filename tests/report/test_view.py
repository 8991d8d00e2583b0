"""The 3-D view: geometry checked against tests/reference.py, a self-contained HTML file, and the
page rendered by headless Chromium (a plot drawn, nothing blank, no errors, no network)."""

import html.parser
import json
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import reference

from stewart_opt.cli.main import main
from stewart_opt.interop.view import view, write_view
from stewart_opt.model.workspace import Workspace, sample_offsets, verify_offsets
from stewart_opt.study.config.run_config import parse_config
from stewart_opt.study.execution.multistart import run

pytest.importorskip("plotly", reason="plotly is not installed (pip install -e '.[view]')")

FIG4A = [3.464, 0.0, 1.732, 0.0, 1.732]
WORKSPACE = {
    "translation": {"x": [-0.1, 0.1], "z": [-0.1, 0.1]},
    "rotation_deg": {"roll": [-5, 5], "yaw": [-5, 5]},
    "samples": "corners",
}
CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A real (small) run: two costs from the Fig. 4 (a) design."""
    config = parse_config(
        {
            "name": "view",
            "costs": ["condition_number", "determinant"],
            "initial_guesses": [{"name": "fig4a", **dict(zip(("a1", "a2", "b1", "b2", "zp"), FIG4A))}],
        }
    )
    directory = tmp_path_factory.mktemp("run")
    outcome = run(config, directory, progress=False)
    assert all(r["success"] for r in outcome.records)
    return directory


@pytest.fixture(scope="module")
def workspace_dir(run_dir, tmp_path_factory):
    """The same records, in a run whose config has a workspace."""
    payload = json.loads((run_dir / "results.json").read_text())
    payload["config"]["workspace"] = WORKSPACE
    directory = tmp_path_factory.mktemp("workspace_run")
    (directory / "results.json").write_text(json.dumps(payload))
    return directory


def _records(directory):
    return json.loads((Path(directory) / "results.json").read_text())["runs"]


def _points_xy(platform):
    return platform[[0, 2, 4], :2]  # default T = B1, B3, B5


def _trace_xyz(trace):
    return np.column_stack([trace.x, trace.y, trace.z]).astype(float)


def test_single_design_joints_legs_and_points_are_the_reference_geometry():
    figure = view(FIG4A)
    base, platform = reference.joints(FIG4A)
    pose = np.array([0, 0, FIG4A[4], 0, 0, 0])
    top = reference.world_joints(platform, pose)
    lines = [t for t in figure.data if t.type == "scatter3d" and t.mode == "lines+markers"]
    assert np.allclose(_trace_xyz(lines[0])[:6], base, atol=1e-9)
    assert np.allclose(_trace_xyz(lines[1])[:6], top, atol=1e-9)
    legs = [t for t in figure.data if t.type == "scatter3d" and t.mode == "lines"]
    assert len(legs) == 6
    for i, leg in enumerate(legs):
        assert np.allclose(_trace_xyz(leg), [base[i], top[i]], atol=1e-9)
        assert f"leg {i + 1}: length {np.linalg.norm(top[i] - base[i]):.5g}" in leg.text[0]
    points = next(t for t in figure.data if t.type == "scatter3d" and t.mode == "markers+text")
    assert np.allclose(_trace_xyz(points), top[[0, 2, 4]], atol=1e-9)
    # hover text: the design values, the indices and the joint's index
    assert "a1=3.464" in lines[0].text[2] and "base joint A3" in lines[0].text[2]
    cond = np.linalg.cond(reference.neutral_M(FIG4A))
    assert f"cond(M)={cond:.6g}" in lines[1].text[0] and "platform joint B5" in lines[1].text[4]
    assert not figure.frames and not figure.layout.sliders


def test_results_directory_shows_the_verified_best_of_each_cost(run_dir):
    figure = view(run_dir)
    records = _records(run_dir)
    titles = [a.text for a in figure.layout.annotations]
    assert len(titles) == 2
    for title, cost in zip(titles, ["condition_number", "determinant"]):
        best = [r for r in records if r["cost"] == cost and r["success"]]
        value = min(r["objective"] for r in best) if cost == "condition_number" else max(r["objective"] for r in best)
        assert title.startswith(f"best {cost}: {value:.6g}")
    only = view(run_dir, cost="determinant")
    assert len(only.layout.annotations) == 1 and "determinant" in only.layout.annotations[0].text


def test_workspace_slider_moves_the_platform_and_shows_cond_and_leg_ranges(workspace_dir):
    figure = view(workspace_dir, cost="determinant")
    record = next(r for r in _records(workspace_dir) if r["cost"] == "determinant")
    design = [record["design"][n] for n in ("a1", "a2", "b1", "b2", "zp")]
    workspace = Workspace(**{k: v for k, v in WORKSPACE.items()})
    offsets = sample_offsets(workspace)
    assert len(figure.frames) == len(offsets) == len(figure.layout.sliders[0].steps)
    base, platform = reference.joints(design)
    # legs coloured within the range the workspace needs (its samples and verification grid)
    every = np.vstack([offsets, verify_offsets(workspace)])
    lengths = np.array(
        [np.linalg.norm(reference.leg_vectors(base, platform, o + [0, 0, design[4], 0, 0, 0]), axis=1) for o in every]
    )
    low, high = lengths.min(axis=0), lengths.max(axis=0)
    for index in (0, 5, len(offsets) - 1):
        pose = offsets[index] + [0, 0, design[4], 0, 0, 0]
        frame = figure.frames[index]
        top = reference.world_joints(platform, pose)
        outline = next(t for t in frame.data if t.type == "scatter3d" and t.mode == "lines+markers")
        assert np.allclose(_trace_xyz(outline)[:6], top, atol=1e-9)
        cond = np.linalg.cond(reference.pose_M(base, platform, _points_xy(platform), pose))
        assert f"cond(M) = {cond:.6g} at this pose" in frame.layout.annotations[0].text
        legs = [t for t in frame.data if t.type == "scatter3d" and t.mode == "lines"]
        leg_lengths = np.linalg.norm(top - base, axis=1)
        for i, leg in enumerate(legs):
            assert leg.line.color[0] == pytest.approx((leg_lengths[i] - low[i]) / (high[i] - low[i]), abs=1e-9)
    first_leg = next(t for t in figure.data if t.type == "scatter3d" and t.mode == "lines")
    assert first_leg.line.showscale  # the first leg of the first scene carries the colour bar


def _external_references(text):
    """Attributes that would make a browser fetch something: src, href, data, srcset, action; CSS url()."""

    class Collector(html.parser.HTMLParser):
        found: list = []

        def handle_starttag(self, tag, attrs):
            for name, value in attrs:
                if name in ("src", "href", "data", "srcset", "action") and value and not value.startswith("#"):
                    self.found.append((tag, name, value))

    collector = Collector()
    collector.found = []
    collector.feed(text)
    css = [m for m in ("@import", "url(http", "url(//") if m in text.replace(" ", "")]
    return collector.found + css


def test_html_is_self_contained(workspace_dir, tmp_path):
    path = write_view(view(workspace_dir, max_poses=8), tmp_path / "view.html")
    text = path.read_text()
    assert "plotly.js v" in text  # the library itself is inlined
    assert _external_references(text) == []


def test_view_command_writes_the_html(run_dir, tmp_path, capsys):
    out = tmp_path / "cli.html"
    assert main(["view", str(run_dir), "--out", str(out)]) == 0
    assert out.is_file() and str(out) in capsys.readouterr().out
    assert main(["view", "--design", "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732", "--out", str(tmp_path / "d.html")]) == 0
    capsys.readouterr()
    for argv in (
        ["view", str(tmp_path / "missing")],
        ["view", "--design", "a1=3"],
        ["view", str(run_dir), "--cost", "x"],
    ):
        assert main([*argv, "--out", str(out)]) == 2
        error = capsys.readouterr().err.strip()
        assert error.startswith("error: ") and "\n" not in error


# A probe injected into the page: records errors, waits for the plot, moves the slider, then writes
# what it saw (errors, canvases, network resources) into the DOM for --dump-dom to read.
PROBE_HEAD = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push('error: ' + e.message));
window.addEventListener('unhandledrejection', e => window.__errors.push('rejection: ' + e.reason));
const __consoleError = console.error;
console.error = function () { window.__errors.push('console.error: ' + Array.from(arguments).join(' '));
  __consoleError.apply(console, arguments); };
</script>"""
PROBE_TAIL = """<script>
function __report(state) {
  const gd = document.querySelector('.js-plotly-plot');
  let pre = document.getElementById('probe');
  if (!pre) { pre = document.createElement('pre'); pre.id = 'probe'; document.body.appendChild(pre); }
  pre.textContent = JSON.stringify({
    state: state, errors: window.__errors,
    canvases: document.querySelectorAll('.js-plotly-plot canvas').length,
    traces: gd && gd.data ? gd.data.length : 0,
    frames: gd && gd._transitionData ? gd._transitionData._frames.length : 0,
    network: performance.getEntriesByType('resource').map(r => r.name)
      .filter(n => !n.startsWith('file:') && !n.startsWith('data:')),
  });
}
let __tries = 0;
function __wait() {
  const gd = document.querySelector('.js-plotly-plot');
  if (gd && gd._fullLayout && document.querySelectorAll('.js-plotly-plot canvas').length > 0) {
    const frames = gd._transitionData ? gd._transitionData._frames : [];
    __report('drawn');
    if (frames.length) {
      const last = frames[frames.length - 1].name;
      Plotly.animate(gd, [last], {mode: 'immediate', frame: {duration: 0, redraw: true}, transition: {duration: 0}})
        .catch(e => window.__errors.push('animate: ' + e));
      // the frame's layout (its title) shows once the slider's last pose is drawn
      const moved = () => (gd.layout.title.text || '').startsWith('pose ' + frames.length + '/')
        ? __report('animated') : (++__tries < 400 ? setTimeout(moved, 50) : __report('not animated'));
      moved();
    }
  } else if (++__tries < 200) { setTimeout(__wait, 50); } else { __report('timeout'); }
}
window.addEventListener('load', () => setTimeout(__wait, 50));
</script>"""


def _chromium(tmp_path, page, *arguments):
    profile = tmp_path / "chromium-profile"
    command = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        # any attempt to reach the network goes to a closed port and fails
        "--proxy-server=http://127.0.0.1:9",
        f"--user-data-dir={profile}",
        "--window-size=1100,700",
        "--virtual-time-budget=15000",
        *arguments,
        page.as_uri(),
    ]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not found (Debian package chromium)")
def test_page_draws_the_plot_and_moves_the_slider_without_errors(workspace_dir, tmp_path):
    text = write_view(view(workspace_dir, cost="determinant", max_poses=8), tmp_path / "view.html").read_text()
    page = tmp_path / "probed.html"
    page.write_text(text.replace("<head>", "<head>" + PROBE_HEAD, 1).replace("</body>", PROBE_TAIL + "</body>", 1))
    result = _chromium(tmp_path, page, "--dump-dom")
    assert result.returncode == 0, result.stderr[-2000:]
    start = result.stdout.index('<pre id="probe">') + len('<pre id="probe">')
    probe = json.loads(html.unescape(result.stdout[start : result.stdout.index("</pre>", start)]))
    assert probe["state"] == "animated", probe
    assert probe["errors"] == []
    assert probe["network"] == []
    assert probe["canvases"] > 0 and probe["traces"] > 0 and probe["frames"] == 8


@pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not found (Debian package chromium)")
def test_screenshot_is_not_blank(tmp_path):
    page = write_view(view(FIG4A), tmp_path / "view.html")
    shot = tmp_path / "shot.png"
    result = _chromium(tmp_path, page, f"--screenshot={shot}")
    assert shot.is_file(), result.stderr[-2000:]
    pixels = 255.0 * matplotlib.image.imread(shot)[:, :, :3]
    assert pixels.shape[:2] == (700, 1100)
    drawn = np.any(pixels < 235, axis=2).mean()
    # coloured pixels (base, platform, legs, points) come from the WebGL scene only: titles,
    # axes labels and the mode bar are grey
    coloured = (pixels.max(axis=2) - pixels.min(axis=2) > 60).mean()
    assert drawn > 0.02, drawn
    assert coloured > 0.002, coloured


def test_the_runs_three_points_are_drawn(run_dir, tmp_path):
    payload = json.loads((run_dir / "results.json").read_text())
    payload["config"]["three_points"] = {"joints": [2, 4, 6]}
    (tmp_path / "results.json").write_text(json.dumps(payload))
    figure = view(tmp_path, cost="determinant")
    record = next(r for r in payload["runs"] if r["cost"] == "determinant")
    design = [record["design"][n] for n in ("a1", "a2", "b1", "b2", "zp")]
    _, platform = reference.joints(design)
    top = reference.world_joints(platform, [0, 0, design[4], 0, 0, 0])
    points = next(t for t in figure.data if t.type == "scatter3d" and t.mode == "markers+text")
    assert np.allclose(_trace_xyz(points), top[[1, 3, 5]], atol=1e-9)


def test_view_without_plotly_says_which_extra_to_install(run_dir, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "plotly.graph_objects", None)  # what an environment without plotly gives
    assert main(["view", str(run_dir), "--out", str(tmp_path / "v.html")]) == 2
    error = capsys.readouterr().err.strip()
    assert error == 'error: plotly is not installed; install it with: pip install -e ".[view]"'


def test_view_command_with_a_design_and_a_workspace_file(tmp_path):
    config = tmp_path / "workspace.yaml"
    config.write_text(json.dumps({"workspace": WORKSPACE}))  # JSON is YAML
    out = tmp_path / "design.html"
    design = "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732"
    assert main(["view", "--design", design, "--workspace", str(config), "--out", str(out)]) == 0
    corners = len(sample_offsets(Workspace(**WORKSPACE)))
    text = out.read_text()
    assert f'"name":"{corners - 1}"' in text and f'"name":"{corners}"' not in text  # one frame per pose
    assert main(["view", str(tmp_path), "--workspace", str(config), "--out", str(out)]) == 2
