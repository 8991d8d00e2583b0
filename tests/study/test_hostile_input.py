"""Hostile input, by class: every bad file or value is one line with exit 2 naming the key or
the path, every I/O problem one line with its own exit status, never a traceback; YAML is
bounded (a bomb is refused quickly under a memory limit)."""

import json
import subprocess
import sys
import time

import pytest
import yaml

from stewart_opt import ConfigError, load_config, parse_config
from stewart_opt.cli import main
from stewart_opt.study.config.yaml_file import MAX_DEPTH, HardenedLoader

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

GOOD = "name: tiny\ncosts: [determinant]\nrandom_starts: {count: 2}\n"


def _check_one_line(code, err, expected_code=2):
    assert code == expected_code, err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert len(err) < 500, err  # values are shown shortened


def _run(tmp_path, capsys, data, name="bad.yaml"):
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    return code, err, path


def _bomb(levels: int = 9, width: int = 9) -> str:
    # "billion laughs": each level repeats the one before `width` times
    lines = ["x0: &x0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for level in range(1, levels):
        lines.append(f"x{level}: &x{level} [" + ", ".join([f"*x{level - 1}"] * width) + "]")
    return "\n".join(lines) + f"\nname: *x{levels - 1}\nrandom_starts: {{count: 1}}\n"


FILE_CASES = {
    "malformed": ("name: x\ncosts: [determinant\n", "malformed YAML"),
    "binary": (bytes(range(256)) * 4, "UTF-8"),
    "utf-16": ("name: x\nrandom_starts: {count: 1}\n".encode("utf-16"), "UTF-8"),
    "nul character": ("name: x\x00y\nrandom_starts: {count: 1}\n", "malformed YAML"),
    "not a mapping": ("- 1\n- 2\n", "top level"),
    "a scalar": ("42\n", "top level"),
    "empty": ("", "top level"),
    "deep flow nesting": ("name: " + "[" * 2000 + "]" * 2000 + "\n", "nested"),
    "deep block nesting": ("".join("  " * i + f"k{i}:\n" for i in range(200)) + "  " * 200 + "v\n", "nested"),
    "duplicate key": (GOOD + "costs: [condition_number]\n", "duplicate key 'costs'"),
    "duplicate nested key": (GOOD + "variables: {a1: {upper: 2, upper: 3}}\n", "duplicate key 'upper'"),
    "alias bomb": (_bomb(), "aliases are expanded"),
    "huge file": ("#" * 2_000_000 + "\n", "at most"),
}


@pytest.mark.parametrize("case", list(FILE_CASES), ids=list(FILE_CASES))
def test_bad_files_are_one_line_errors(tmp_path, capsys, case):
    data, expected = FILE_CASES[case]
    code, err, path = _run(tmp_path, capsys, data)
    _check_one_line(code, err)
    assert str(path) in err and expected in err
    assert not (tmp_path / "out").exists()


VALUE_CASES = {
    "nan bound": ("variables: {a1: {upper: .nan}}\n", "variables.a1.upper"),
    "infinite bound": ("variables: {a1: {upper: .inf}}\n", "variables.a1.upper"),
    "huge integer bound": ("variables: {a1: {upper: " + "9" * 400 + "}}\n", "variables.a1.upper"),
    "1e200 bound": ("variables: {a1: {upper: 1e200}}\n", "variables.a1.upper"),
    "boolean bound": ("variables: {a1: {upper: true}}\n", "variables.a1.upper"),
    "list bound": ("variables: {a1: {upper: [1, 2]}}\n", "variables.a1.upper"),
    "all fixed": (
        "variables: {a1: {value: 1}, a2: {value: 0}, b1: {value: 1}, b2: {value: 0}, zp: {value: 1}}\n",
        "variables",
    ),
    "huge count": ("random_starts: {count: 1000000000}\n", "random_starts.count"),
    "float count": ("random_starts: {count: 2.5}\n", "random_starts.count"),
    "huge random range": ("random_starts: {count: 2, high: 1e300}\n", "random_starts.high"),
    "name with nul": ('name: "a\\0b"\n', "name"),
    "name with newline": ('name: "a\\nb"\n', "name"),
    "name too long": ("name: " + "n" * 300 + "\n", "name"),
    "name with slash": ("name: a/b\n", "name"),
    "max_iter not integer": ("ipopt: {max_iter: 5.5}\n", "ipopt.max_iter"),
    "print_level out of range": ("ipopt: {print_level: 99}\n", "ipopt.print_level"),
    "tol nan": ("ipopt: {tol: .nan}\n", "ipopt.tol"),
    "tol negative": ("ipopt: {tol: -1}\n", "ipopt.tol"),
    "absent linear solver": ("ipopt: {linear_solver: ma57}\n", "ipopt.linear_solver"),
    "unknown linear solver": ("ipopt: {linear_solver: nosuch}\n", "ipopt.linear_solver"),
    "option as a list": ("ipopt: {tol: [1, 2]}\n", "ipopt.tol"),
    "unknown option": ("ipopt: {no_such_option: 1}\n", "ipopt.no_such_option"),
    "default gauge out of reach": ("variables: {b1: {upper: 0.5}, b2: {upper: 0.5}}\n", "default gauge"),
    "gauge below the lower bounds": ("variables: {b1: {lower: 2}}\ngauge: {platform_radius: 1}\n", "gauge"),
    "coinciding joints on b2": ("three_points: {joints: [1, 3, 6]}\n", "three_points.joints"),
    "coinciding joints on b1": ("three_points: {joints: [1, 2, 4]}\n", "three_points.joints"),
    "collinear coordinates": ("three_points: {coordinates: [[0, 0], [1, 1], [2, 2]]}\n", "three_points.coordinates"),
    "coincident coordinates": ("three_points: {coordinates: [[0, 0], [0, 0], [1, 0]]}\n", "three_points.coordinates"),
    "long value": ("costs: [" + "x" * 5000 + "]\n", "costs[0]"),
}


@pytest.mark.parametrize("case", list(VALUE_CASES), ids=list(VALUE_CASES))
def test_bad_values_are_one_line_errors_naming_the_key(tmp_path, capsys, case):
    addition, key = VALUE_CASES[case]
    text = GOOD + addition
    if addition.startswith(("name:", "random_starts:", "costs:")):
        # replace the key of GOOD rather than duplicate it
        first = addition.split(":")[0]
        text = "\n".join(line for line in GOOD.splitlines() if not line.startswith(first)) + "\n" + addition
    code, err, path = _run(tmp_path, capsys, text)
    _check_one_line(code, err)
    assert str(path) in err and key in err
    assert not (tmp_path / "out").exists()


def test_what_users_write_is_accepted():
    config = parse_config(
        yaml.load(
            "variables: {a1: {upper: 1e3}, zp: {upper: 2E1}}\ngauge: {platform_radius: 1e0}\n"
            "random_starts: {count: 2, high: 2.5e0}\nipopt: {tol: 1e-7, max_iter: 200}\n",
            Loader=HardenedLoader,
        )
    )
    assert config.variables["a1"].upper == 1000.0 and config.variables["zp"].upper == 20.0
    assert config.ipopt == {"tol": 1e-7, "max_iter": 200}
    # joints of one pair are fine where that side cannot vanish
    parse_config({"three_points": {"joints": [1, 2, 4]}, "variables": {"b1": {"lower": 0.3}}, **_starts()})
    parse_config({"three_points": {"joints": [2, 4, 6]}, **_starts()})


def _starts():
    return {"random_starts": {"count": 1}}


def test_exponent_floats_load_as_numbers(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("variables: {a1: {upper: 1e3}}\nrandom_starts: {count: 1, low: 5e-1}\n")
    config = load_config(path)
    assert config.variables["a1"].upper == 1000.0 and config.random_starts["low"] == 0.5


def test_random_starts_are_clipped_into_the_bounds():
    config = parse_config(
        {"variables": {"zp": {"lower": 0.5, "upper": 1.0}}, "random_starts": {"count": 50, "low": 0.2, "high": 3.0}}
    )
    assert all(0.5 <= start.design[4] <= 1.0 for start in config.starts)


def test_alias_bomb_is_refused_within_a_second_under_a_memory_limit(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(_bomb())
    assert len(path.read_bytes()) < 1000
    script = (
        "import resource, sys, time\n"
        "limit = 1 << 31\n"  # 2 GB of address space: casadi and numpy fit, an expanded bomb does not
        "resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
        "from stewart_opt.study.config.run_config import load_config\n"
        "began = time.perf_counter()\n"
        "try:\n"
        f"    load_config({str(path)!r})\n"
        "except Exception as error:\n"
        "    print(type(error).__name__, time.perf_counter() - began)\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    name, seconds = result.stdout.split()
    assert name == "ConfigError", result.stderr
    assert float(seconds) < 1.0


def test_moderate_aliases_still_work():
    text = "g: &g {a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.2, zp: 1.0}\n"
    raw = yaml.safe_load(text)  # plain YAML reading of the same anchors, for the comparison
    assert raw["g"]["a1"] == 2.0
    config = parse_config({"initial_guesses": [dict(raw["g"], name="a"), dict(raw["g"], name="b")]})
    assert [s.name for s in config.starts] == ["a", "b"]


def test_nesting_limit_is_generous_for_real_configs():
    assert MAX_DEPTH >= 16


def _cli(*args, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        **kwargs,
    )


def test_debug_works_anywhere_and_only_then_a_traceback(tmp_path):
    missing = tmp_path / "missing.yaml"
    plain = _cli("run", missing)
    _check_one_line(plain.returncode, plain.stderr)
    for argv in (("--debug", "run", missing), ("run", missing, "--debug"), ("run", "--debug", missing)):
        result = _cli(*argv)
        assert result.returncode == 2 and "Traceback" in result.stderr, argv


def test_usage_errors_are_one_line(tmp_path):
    for argv in (("run",), ("run", "x.yaml", "--workers", "0"), ("run", "x.yaml", "--workers", "-3"), ("nosuch",)):
        result = _cli(*argv)
        _check_one_line(result.returncode, result.stderr)


def test_version():
    result = _cli("--version")
    assert result.returncode == 0 and result.stdout.startswith("stewart-opt ")


def test_out_that_is_a_file_is_an_io_error(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text(GOOD)
    (tmp_path / "afile").write_text("x")
    code = main(["run", str(path), "--out", str(tmp_path / "afile"), "--quiet"])
    err = capsys.readouterr().err
    _check_one_line(code, err, expected_code=4)
    assert "afile" in err


def test_disk_full_is_an_io_error(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(GOOD)
    # /dev/full takes no byte: every write fails with ENOSPC, as on a full disk
    script = (
        "import os, sys\n"
        "import stewart_opt.study.records.run_records as records\n"
        "real = records.RunLog.__init__\n"
        "def full(self, directory, fresh, fingerprint=None):\n"
        "    real(self, directory, fresh, fingerprint)\n"
        "    self._file.close()\n"
        "    self._file = open('/dev/full', 'w')\n"
        "records.RunLog.__init__ = full\n"
        "from stewart_opt.cli import main\n"
        f"sys.exit(main(['run', {str(path)!r}, '--out', {str(tmp_path / 'out')!r}, '--quiet']))\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    _check_one_line(result.returncode, result.stderr, expected_code=4)
    assert "no space left" in result.stderr


def test_closed_stdout_keeps_the_exit_status(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(GOOD)
    command = f"{sys.executable} -m stewart_opt.cli run {path} --out {tmp_path / 'out'} --quiet | head -1"
    result = subprocess.run(["bash", "-o", "pipefail", "-c", command], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr and "BrokenPipe" not in result.stderr
    assert len(result.stdout.splitlines()) == 1
    assert json.loads((tmp_path / "out" / "results.json").read_text())["runs"]


def test_missing_extra_is_named(tmp_path):
    script = (
        "import sys\n"
        "sys.modules['pymoo'] = None\n"  # as if pymoo (the bench extra) were not installed
        "from stewart_opt.cli import main\n"
        "sys.exit(main(['bench', '--front']))\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    _check_one_line(result.returncode, result.stderr)
    assert 'pip install -e ".[bench]"' in result.stderr


def test_config_error_is_a_value_error_with_the_key():
    with pytest.raises(ConfigError) as caught:
        parse_config({"random_starts": {"count": 10**30}}, "f.yaml")
    assert isinstance(caught.value, ValueError) and caught.value.key == "random_starts.count"


def test_a_bomb_is_fast_in_process(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(_bomb(12, 12))
    began = time.perf_counter()
    with pytest.raises(ConfigError, match="aliases"):
        load_config(path)
    assert time.perf_counter() - began < 1.0
