"""Bad input: one line naming the file, the key and what is expected; exit status 2; no traceback."""

import subprocess
import sys
import textwrap

import pytest

from stewart_opt.cli import main

GOOD = """
name: tiny
costs: [condition_number]
initial_guesses:
  - {name: g, a1: 2.0, a2: 0.5, b1: 1.5, b2: 0.2, zp: 1.0}
"""


def _write(tmp_path, text, name="bad.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def _run_bad(tmp_path, capsys, text):
    path = _write(tmp_path, text)
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert str(path) in err
    assert not (tmp_path / "out").exists()  # nothing run before validation
    return err


CASES = {
    "malformed yaml": ("name: x\ncosts: [condition_number\n", "malformed YAML"),
    "unknown top key": (GOOD + "ipopts: {tol: 1.0e-6}\n", "did you mean 'ipopt'"),
    "unknown nested key": (GOOD + "variables: {a1: {lower: 0, uper: 3}}\n", "variables.a1.uper"),
    "unknown cost": (GOOD.replace("[condition_number]", "[condition_nmber]"), "valid costs: condition_number"),
    "wrong type in guess": (GOOD.replace("a1: 2.0", "a1: two"), "initial_guesses[0].a1"),
    "wrong type in bounds": (GOOD + "variables: {zp: {upper: high}}\n", "variables.zp.upper"),
    "negative bound": (GOOD + "variables: {b2: {lower: -1.0}}\n", "variables.b2.lower"),
    "lower above upper": (GOOD + "variables: {a2: {lower: 2.0, upper: 1.0}}\n", "lower <= upper"),
    "guess outside bounds": (GOOD + "variables: {zp: {lower: 0.0, upper: 0.5}}\n", "initial_guesses[0].zp"),
    "guess missing a variable": (GOOD.replace(", zp: 1.0", ""), "initial_guesses[0].zp"),
    "no starts": ("name: x\ncosts: [determinant]\n", "no starts"),
    "zero random starts": ("name: x\nrandom_starts: {count: 0}\n", "random_starts.count"),
    "two three points": (GOOD + "three_points: {coordinates: [[0, 0], [1, 0]]}\n", "three_points.coordinates"),
    "collinear three points": (GOOD + "three_points: {coordinates: [[0, 0], [1, 1], [2, 2]]}\n", "collinear"),
    "bad joints": (GOOD + "three_points: {joints: [1, 1, 7]}\n", "three_points.joints"),
    "unknown ipopt option": (GOOD + "ipopt: {tolerance: 1.0e-6}\n", "ipopt.tolerance"),
    "ipopt value rejected": (GOOD + "ipopt: {mu_strategy: fastest}\n", "ipopt.mu_strategy"),
    "ipopt type rejected": (GOOD + "ipopt: {tol: small}\n", "ipopt.tol"),
    "not a mapping": ("- just\n- a list\n", "top level"),
    "unknown workspace solver": (GOOD + "workspace_solver: fast\n", "workspace_solver: expected one of ipopt, slsqp"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_config_is_one_clean_line(tmp_path, capsys, case):
    text, expected = CASES[case]
    assert expected in _run_bad(tmp_path, capsys, text)


def test_missing_file(tmp_path, capsys):
    code = main(["run", str(tmp_path / "nowhere.yaml")])
    err = capsys.readouterr().err
    assert code == 2 and "nowhere.yaml" in err and "file not found" in err


def test_as_a_process_no_traceback_and_debug_shows_one(tmp_path):
    path = _write(tmp_path, GOOD.replace("[condition_number]", "[speed]"))
    plain = subprocess.run([sys.executable, "-m", "stewart_opt.cli", "run", str(path)], capture_output=True, text=True)
    assert plain.returncode == 2 and "Traceback" not in plain.stderr and "costs[0]" in plain.stderr
    debug = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", "--debug", "run", str(path)], capture_output=True, text=True
    )
    assert debug.returncode == 2 and "Traceback" in debug.stderr
