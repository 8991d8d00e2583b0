"""Every YAML file the toolbox reads (sweeps, their base configs, architectures, workspace files)
goes through the one hardened reader: an alias bomb is refused at once, a duplicate key is an
error, exponent floats are numbers. Through the CLI, in subprocesses."""

import json
import math
import subprocess
import sys
import time

import pytest

from stewart_opt.cli import main
from stewart_opt.study.config.architecture_file import load_architecture, load_workspace_file
from stewart_opt.study.config.sweep_file import load_sweep
from stewart_opt.study.errors import ConfigError

BASE = "costs: [determinant]\nrandom_starts: {count: 1}\n"
# a general 6-6 architecture, non-singular at the pose z = 1
ARCHITECTURE = (
    "base: [[2, 0], [1.5, 1.3], [-0.8, 1.8], [-1.9, 0.4], [-1.2, -1.6], [0.7, -1.9]]\n"
    "platform: [[0.7, -0.7], [0.7, 0.7], [0.26, 0.97], [-0.97, 0.26], [-0.97, -0.26], [1, 0]]\n"
)
WORKSPACE = "workspace: {translation: {z: [-0.1, 0.1]}}\n"


def _bomb(levels: int = 9, width: int = 9) -> str:
    lines = ["x0: &x0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for level in range(1, levels):
        lines.append(f"x{level}: &x{level} [" + ", ".join([f"*x{level - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


def _cli(*arguments, limit_bytes=None, timeout=60):
    """(exit status, stdout, stderr, seconds) of `stewart-opt ARGUMENTS` in a fresh interpreter."""
    prelude = ""
    if limit_bytes:
        prelude = f"import resource; resource.setrlimit(resource.RLIMIT_AS, ({limit_bytes}, {limit_bytes}))\n"
    script = prelude + f"import sys\nfrom stewart_opt.cli.main import main\nsys.exit(main({list(arguments)!r}))\n"
    began = time.monotonic()
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=timeout)
    return done.returncode, done.stdout, done.stderr, time.monotonic() - began


def _one_line(err):
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err


# (file name, its text, the command reading it)
BOMBS = {
    "sweep": ("sweep.yaml", _bomb() + "base: base.yaml\ngrid: {variables.a2.lower: *x8}\n", "sweep"),
    "sweep base": ("sweep.yaml", "base: base.yaml\ngrid: {variables.a2.lower: [0.1]}\n", "sweep"),
    "architecture": ("arch.yaml", _bomb() + ARCHITECTURE + "three_points: *x8\n", "architecture"),
    "workspace file": ("ws.yaml", _bomb() + WORKSPACE + "name: *x8\n", "workspace"),
}


def _command(kind, path, out):
    if kind == "sweep":
        return ["sweep", str(path), "--out", str(out), "--quiet"]
    if kind == "architecture":
        return ["evaluate", "--architecture", str(path), "--pose", "z=1"]
    return ["evaluate", "--design", "a1=2,a2=0.7,b1=1.7,b2=0.1,zp=1", "--workspace", str(path)]


@pytest.mark.parametrize("case", list(BOMBS), ids=list(BOMBS))
def test_an_alias_bomb_in_any_yaml_file_is_refused_fast_under_a_memory_limit(tmp_path, case):
    name, text, kind = BOMBS[case]
    (tmp_path / "base.yaml").write_text(_bomb() + BASE + "name: *x8\n" if case == "sweep base" else BASE)
    path = tmp_path / name
    path.write_text(text)
    # 2 GB of address space: the toolbox fits, an expanded bomb (3-4 GB) does not
    code, _, err, seconds = _cli(*_command(kind, path, tmp_path / "out"), limit_bytes=2 << 30)
    assert code == 2, err
    _one_line(err)
    assert "aliases are expanded" in err
    bad = tmp_path / "base.yaml" if case == "sweep base" else path
    assert str(bad) in err
    assert seconds < 20  # an interpreter start and an import; the bomb took 50 s
    assert not (tmp_path / "out").exists()


def test_duplicate_keys_are_errors_in_sweeps_architectures_and_workspace_files(tmp_path, capsys):
    (tmp_path / "base.yaml").write_text(BASE)
    cases = {
        "sweep.yaml": "base: base.yaml\ngrid: {variables.a2.lower: [0.1]}\ngrid: {variables.a2.upper: [5]}\n",
        "arch.yaml": ARCHITECTURE + "base: [[1, 0], [1, 0], [1, 0], [1, 0], [1, 0], [1, 0]]\n",
        "ws.yaml": WORKSPACE + "workspace: {translation: {x: [-0.1, 0.1]}}\n",
    }
    for name, text in cases.items():
        (tmp_path / name).write_text(text)
    for name, kind, key in (
        ("sweep.yaml", "sweep", "grid"),
        ("arch.yaml", "architecture", "base"),
        ("ws.yaml", "workspace", "workspace"),
    ):
        code = main(_command(kind, tmp_path / name, tmp_path / "out"))  # the CLI, in process
        err = capsys.readouterr().err
        assert code == 2, err
        _one_line(err)
        assert f"duplicate key '{key}'" in err and str(tmp_path / name) in err
    # in process too, the same one-line errors
    with pytest.raises(ConfigError, match="duplicate key 'grid'"):
        load_sweep(tmp_path / "sweep.yaml")
    with pytest.raises(ConfigError, match="duplicate key 'base'"):
        load_architecture(tmp_path / "arch.yaml")
    with pytest.raises(ConfigError, match="duplicate key 'workspace'"):
        load_workspace_file(tmp_path / "ws.yaml")
    # a duplicated key inside a sweep's inline base is caught as well
    (tmp_path / "inline.yaml").write_text(
        "base: {costs: [determinant], random_starts: {count: 1}, costs: [condition_number]}\n"
        "grid: {variables.a2.lower: [0.1]}\n"
    )
    with pytest.raises(ConfigError, match="duplicate key 'costs'"):
        load_sweep(tmp_path / "inline.yaml")


def test_exponent_floats_are_numbers_in_every_file(tmp_path):
    (tmp_path / "base.yaml").write_text("costs: [determinant]\nrandom_starts: {count: 1, high: 2.5e0}\n")
    (tmp_path / "sweep.yaml").write_text("base: base.yaml\ngrid: {variables.zp.upper: [2e0, 1.5E1]}\n")
    sweep = load_sweep(tmp_path / "sweep.yaml")
    assert [p.values["variables.zp.upper"] for p in sweep.points] == [2.0, 15.0]
    assert [p.config.variables["zp"].upper for p in sweep.points] == [2.0, 15.0]
    assert sweep.points[0].config.random_starts["high"] == 2.5
    # the architecture written with exponents is the same architecture
    exponent = ARCHITECTURE.replace("[2, 0]", "[2e0, 0]").replace("[1, 0]]", "[1.0e0, 0]]")
    (tmp_path / "arch.yaml").write_text(exponent)
    architecture = load_architecture(tmp_path / "arch.yaml")
    assert architecture.base[0, 0] == 2.0 and architecture.platform[5, 0] == 1.0
    # a huge exponent is a number too, and the error says so in the file's terms (not "got '1.0e300'")
    (tmp_path / "huge.yaml").write_text(exponent.replace("[2e0, 0]", "[1.0e300, 0]"))
    with pytest.raises(ConfigError, match=r"within \+-1e\+12, got \[1e\+300, 0\]"):
        load_architecture(tmp_path / "huge.yaml")  # read as the number 1e300, then refused as too long
    (tmp_path / "ws.yaml").write_text("workspace: {translation: {z: [-1e-1, 1e-1]}}\n")
    assert load_workspace_file(tmp_path / "ws.yaml").workspace.translation["z"] == (-0.1, 0.1)
    # and through the CLI: the architecture's M by the command equals M of the plain-number file
    (tmp_path / "plain.yaml").write_text(ARCHITECTURE)
    values = []
    for name in ("plain.yaml", "arch.yaml"):
        code, out, err, _ = _cli("evaluate", "--architecture", str(tmp_path / name), "--pose", "z=1", "--json")
        assert code == 0, err
        values.append(json.loads(out)["cond_M"])
    assert values[0] == values[1] and math.isfinite(values[0])
