"""`stewart-opt datasheet` as a user runs it on a design in millimetres: --from a run and --design
with --config give the same sheet, --certify puts a proven bound on the safe side of each sampled
figure it bounds, the binding limits' d best / d limit agree with re-solves with each limit moved
by 1 %, and bad input is one line with its exit status."""

import copy
import json
import subprocess
import sys

import pytest
import yaml

from stewart_opt.cli import main

CONFIG = {
    "name": "datasheet_small_mm",
    "variables": {n: {"lower": 20, "upper": 300} for n in ("a1", "a2", "b1", "b2")}
    | {"zp": {"lower": 50, "upper": 200}},
    "gauge": {"platform_radius": 100},
    "physics": {
        "unit_m": 0.001,
        "payload": {"mass_kg": 30, "com": [0, 0, 50], "inertia_kgm2": [0.1, 0.1, 0.15]},
        "actuator": {
            "length_m": [0.1, 0.25],
            "force_N": 400,
            "speed_m_s": 0.05,
            "resolution_m": 1e-6,
            "stiffness_N_per_m": 1e7,
        },
    },
    "workspace": {
        "translation": {"x": [-10, 10], "y": [-10, 10], "z": [-5, 5]},
        "rotation_deg": {"roll": [-3, 3], "pitch": [-3, 3]},
        "verify": {"grid": 3},
    },
    "constraints": {"joint_angle_deg": {"base": 50, "platform": 50}, "base_radius": {"max": 150}},
    "costs": ["worst_condition_number"],
    "initial_guesses": [{"name": "wide", "a1": 150, "a2": 40, "b1": 150, "b2": 50, "zp": 120}],
}
#: A binding limit's name on the sheet -> its key path in the config.
LIMIT_KEYS = {
    "joint_angle_deg.platform": ("constraints", "joint_angle_deg", "platform"),
    "joint_angle_deg.base": ("constraints", "joint_angle_deg", "base"),
    "base_radius.max": ("constraints", "base_radius", "max"),
} | {f"{n} {side}": ("variables", n, side) for n in ("a1", "a2", "b1", "b2", "zp") for side in ("lower", "upper")}


def _run(tmp_path, config: dict, tag: str) -> tuple:
    """(results folder, the best record) of `config` solved into tmp_path / tag."""
    path = tmp_path / f"{tag}.yaml"
    path.write_text(yaml.safe_dump(config))
    out = tmp_path / tag
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    runs = json.loads((out / "results.json").read_text())["runs"]
    [record] = [r for r in runs if r["success"]]  # one start
    return out, record


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("datasheet")
    out, record = _run(tmp_path, CONFIG, "run")
    return tmp_path, out, record


def _sheet(capsys, argv) -> dict:
    capsys.readouterr()
    assert main(["datasheet", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_from_a_run_and_from_its_design_give_the_same_sheet(solved, capsys):
    tmp_path, out, record = solved
    from_run = _sheet(capsys, ["--from", str(out)])
    design = ",".join(f"{n}={v!r}" for n, v in record["design"].items())
    config = tmp_path / "run.yaml"
    from_design = _sheet(capsys, ["--design", design, "--config", str(config)])
    for key in ("travel_m", "travel_deg", "load_capacity_kg", "stiffness_N_per_m", "first_frequency_hz"):
        assert from_design[key] == pytest.approx(from_run[key], rel=1e-9), key
    for key in ("resolution_m", "resolution_rad", "velocity_m_s", "velocity_rad_s"):
        assert from_design[key] == pytest.approx(from_run[key], rel=1e-9), key
    assert from_run["absent"] == {} and from_run["cost"] == "worst_condition_number"
    assert "binding_limits" in from_run and "binding_limits" not in from_design  # only an optimum has them
    # SI: a travel of a few tens of mm is some hundredths of a metre
    assert 0.005 < from_run["travel_m"]["x"][1] < 1.0


def test_out_writes_markdown_with_its_views_and_one_html_file(solved, capsys, tmp_path):
    _, out, _ = solved
    assert main(["datasheet", "--from", str(out), "--out", str(tmp_path / "sheet.md")]) == 0
    text = (tmp_path / "sheet.md").read_text()
    assert "| stiffness" in text and "N/um" in text and "(sheet_views.png)" in text
    assert (tmp_path / "sheet_views.png").stat().st_size > 10_000
    assert "Binding limits" in text and "per deg" in text and "per mm" in text
    assert main(["datasheet", "--from", str(out), "--out", str(tmp_path / "sheet.html")]) == 0
    assert "data:image/png;base64," in (tmp_path / "sheet.html").read_text()


def test_certify_bounds_each_figure_from_its_safe_side_and_draws_no_bar_off_a_terminal(solved):
    _, out, _ = solved
    command = [sys.executable, "-m", "stewart_opt.cli", "datasheet", "--from", str(out), "--certify", "--json"]
    done = subprocess.run([*command, "--gap", "0.1", "--max-boxes", "1500"], capture_output=True, text=True)
    assert done.returncode in (0, 8), done.stderr
    assert done.stderr == ""  # no progress bar when stderr is not a terminal
    sheet = json.loads(done.stdout)
    certified = sheet["certified"]
    assert certified["status"] in ("certified", "budget")
    # proven over the continuous box: at most the worst the samples and grid found
    assert 0 < certified["load_capacity_kg"]["lower"] <= sheet["load_capacity_kg"]
    assert 0 < certified["first_frequency_hz"]["lower"] <= sheet["first_frequency_hz"]
    assert certified["first_frequency_hz"]["found"] <= sheet["first_frequency_hz"] * (1 + 1e-9)


@pytest.mark.slow  # a run per limit and side
@pytest.mark.parametrize(
    "cost, expected", [("worst_condition_number", {"joint_angle_deg.platform", "a2 lower"}),
                      ("lowest_natural_frequency", {"joint_angle_deg.platform", "base_radius.max", "a2 lower"})]
)  # fmt: skip
def test_binding_limits_agree_with_re_solves_moved_by_one_percent(solved, capsys, cost, expected):
    tmp_path, out, record = solved
    if cost != CONFIG["costs"][0]:  # a maximised cost: its best rises as a limit is relaxed
        out, record = _run(tmp_path, CONFIG | {"costs": [cost]}, cost)
    sheet = _sheet(capsys, ["--from", str(out)])
    bindings = sheet["binding_limits"]
    assert {b["limit"] for b in bindings} == expected
    assert sheet["sensitivity_kkt_residual"] < 1e-6
    # re-solve from the optimum (the same local optimum) with the limit moved by +-1 %
    start = {"name": "optimum", **record["design"]}
    for binding in bindings:
        keys = LIMIT_KEYS[binding["limit"]]
        best = []
        for sign, tag in ((1, "up"), (-1, "down")):
            config = copy.deepcopy(CONFIG) | {"costs": [cost]}
            node = config
            for key in keys[:-1]:
                node = node[key]
            value = node[keys[-1]]
            node[keys[-1]] = value * (1 + 0.01 * sign)
            bounds = config["variables"]
            inside = {n: min(max(v, bounds[n]["lower"]), bounds[n]["upper"]) for n, v in start.items() if n != "name"}
            config["initial_guesses"] = [{"name": "optimum", **inside}]
            best.append(_run(tmp_path, config, f"{cost}_{binding['limit'].replace(' ', '_')}_{tag}")[1]["objective"])
        slope = (best[0] - best[1]) / (0.02 * value)  # design unit 1 mm: per mm, per deg
        assert binding["value"] == pytest.approx(value)
        assert binding["d_best_d_limit"] == pytest.approx(slope, rel=0.05), (binding, slope)


@pytest.mark.parametrize(
    "argv, option",
    [
        (["--design", "a1=150,a2=40,b1=150,b2=50,zp=120"], "--config"),
        (["--from", "RUN", "--out", "sheet.txt"], "--out"),
        (["--from", "RUN", "--gap", "0.1"], "--gap"),
        (["--from", "RUN", "--config", "run.yaml"], "--config"),
        ([], "--design"),
    ],
    ids=["design-without-config", "out-suffix", "gap-without-certify", "from-with-config", "neither"],
)
def test_bad_input_is_one_line_naming_the_option(solved, capsys, argv, option):
    tmp_path, out, _ = solved
    argv = [str(out) if a == "RUN" else str(tmp_path / a) if a == "run.yaml" else a for a in argv]
    capsys.readouterr()
    assert main(["datasheet", *argv]) == 2
    error = capsys.readouterr().err.strip()
    assert option in error and "\n" not in error


@pytest.mark.parametrize("key", ["physics", "workspace"])
def test_a_config_without_physics_or_workspace_is_refused(tmp_path, capsys, key):
    config = {k: v for k, v in CONFIG.items() if k != key}
    if key == "workspace":  # an actuator needs a workspace (its lengths bound the legs over it)
        physics = {k: v for k, v in CONFIG["physics"].items() if k != "actuator"}
        config["physics"] = physics | {"leg_stiffness_N_per_m": 1e7}
        config["costs"], config["constraints"] = ["condition_number"], {}  # a neutral-pose config
    path = tmp_path / "bare.yaml"
    path.write_text(yaml.safe_dump(config))
    assert main(["datasheet", "--design", "a1=150,a2=40,b1=150,b2=50,zp=120", "--config", str(path)]) == 2
    error = capsys.readouterr().err.strip()
    assert f"{path}: {key}" in error and "\n" not in error


#: `evaluate --certify` of the designer's six-axis box: a certification of some seconds, long
#: enough for its progress bar (shown after 1 s).
CERTIFY_EVALUATE = (
    "from stewart_opt.cli.main import main; raise SystemExit(main(['evaluate', '--design', "
    "'a1=3.17,a2=0.2,b1=1.62,b2=0.2,zp=2.0', '--workspace', 'configs/workspace_designer.yaml', '--certify', "
    "'--json', '--max-boxes', '3000']))"
)
#: The same with stderr claiming to be a terminal (what a user at one sees).
AT_A_TERMINAL = (
    "import sys\n"
    "class Terminal:\n"
    "    def __init__(self, stream): self.stream = stream\n"
    "    def isatty(self): return True\n"
    "    def __getattr__(self, name): return getattr(self.stream, name)\n"
    "sys.stderr = Terminal(sys.stderr)\n"
)


@pytest.mark.slow
def test_the_certification_progress_bar_is_drawn_only_on_a_terminal():
    root = __import__("pathlib").Path(__file__).parents[2]
    quiet = subprocess.run([sys.executable, "-c", CERTIFY_EVALUATE], capture_output=True, text=True, cwd=root)
    assert quiet.returncode == 0 and json.loads(quiet.stdout)["certified"]
    assert quiet.stderr == ""  # redirected: no bar (it was some 60 kB of carriage returns)
    shown = subprocess.run(
        [sys.executable, "-c", AT_A_TERMINAL + CERTIFY_EVALUATE], capture_output=True, text=True, cwd=root
    )
    assert shown.returncode == 0 and "certify" in shown.stderr and "box" in shown.stderr
