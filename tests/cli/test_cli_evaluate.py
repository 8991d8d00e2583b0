"""`stewart-opt evaluate` as a user runs it: a subprocess, its stdout, stderr and exit status."""

import json
import math
import subprocess
import sys

import reference


def stewart_opt(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "stewart_opt.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_evaluate_json_has_the_contract_keys():
    design = [3.464, 0.0, 1.732, 0.0, 1.732]
    result = stewart_opt("evaluate", "--design", "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732", "--json")
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    sigma = reference.singular_values(design)
    assert len(record["sigma_M"]) == 9
    assert record["sigma_M"] == sorted(record["sigma_M"], reverse=True)
    assert math.isclose(record["cond_M"], sigma[0] / sigma[-1], rel_tol=1e-12)
    assert math.isclose(record["det_M"], float(sigma.prod()), rel_tol=1e-12)
    assert math.isclose(record["mean_sigma_M"], float(sigma.mean()), rel_tol=1e-12)
    assert math.isclose(record["min_sigma_M"], float(sigma[-1]), rel_tol=1e-12)
    assert math.isclose(record["cond_J"], math.sqrt(2), abs_tol=3e-3)


def test_evaluate_table_is_readable():
    result = stewart_opt("evaluate", "--design", "a1=2,a2=0.7321,b1=1.7321,b2=0,zp=1")
    assert result.returncode == 0
    assert "cond(M)" in result.stdout and "cond(J)" in result.stdout


def test_evaluate_singular_design_is_null_with_reason():
    result = stewart_opt("evaluate", "--design", "a1=3,a2=0,b1=1,b2=0,zp=0", "--json")
    assert result.returncode == 0
    record = json.loads(result.stdout)
    assert record["cond_M"] is None and "zp = 0" in record["reason"]


def test_evaluate_bad_design_is_one_clean_line():
    for text in (
        "a1=two,a2=0,b1=1,b2=0,zp=1",
        "a1=1,a2=0,b1=1,b2=0",
        "a1=1,a2=0,b1=1,b2=0,zp=1,c=3",
        "a1=1,a2=-1,b1=1,b2=0,zp=1",
    ):
        result = stewart_opt("evaluate", "--design", text)
        assert result.returncode == 2
        assert "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
        assert "--design" in result.stderr
