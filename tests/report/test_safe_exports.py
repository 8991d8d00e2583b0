"""Exports that never leave a broken file: the MJCF is checked (MuJoCo loads it) before it is
written, `view --out` and `export --mjcf` write a temporary file and rename it, and the MJCF
carries its model name and sizes without float noise. The CLI runs in subprocesses; a full disk
is stood in for by a file-size limit (RLIMIT_FSIZE), which fails a write part-way as ENOSPC does."""

import errno
import os
import re
import resource
import subprocess
import sys

import numpy as np
import pytest

from stewart_opt.interop.mjcf import mjcf

#: end-to-end multistarts, processes, signals or clusters: left out of the quick loop
pytestmark = pytest.mark.slow

FIG4A = "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732"


def _cli(*args, file_limit=None):
    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, file_limit))

    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", *args],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        preexec_fn=limit if file_limit else None,
    )


def test_the_model_name_is_the_one_asked_for():
    assert '<mujoco model="stewart_platform">' in mjcf([3.464, 0.0, 1.732, 0.0, 1.732])
    assert '<mujoco model="hexapod_7">' in mjcf([3.464, 0.0, 1.732, 0.0, 1.732], name="hexapod_7")


def test_drawn_sizes_carry_no_float_noise_and_the_chains_still_close():
    mujoco = pytest.importorskip("mujoco")
    # an optimum's b1 = sqrt(3) (1 + 3.36e-9): the platform radius is 1.00000000336
    design = [2.0, 0.0, np.sqrt(3) * (1 + 3.36e-9), 0.0, 1.0]
    text = mjcf(design)
    sizes = re.findall(r' size="([^"]*)"', text)
    assert sizes and all(
        len(value.replace(".", "").replace("-", "").lstrip("0")) <= 4 for s in sizes for value in s.split()
    )
    assert '<site size="0.03" />' in text
    assert "-0 " not in text and "e-1" not in text  # no -0 or 1e-17 from trigonometry
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    mujoco.mj_forward(model, data)
    # positions keep their digits: every closed chain is closed at qpos0
    assert np.max(np.abs(data.efc_pos[: 3 * model.neq])) < 1e-9


REFUSED = {
    "zero_base": (["--design", "a1=0,a2=0,b1=1,b2=0,zp=1"], "base radius (a1, a2)"),  # a zero-size base plate
    "huge_base": (["--design", "a1=1e300,a2=0,b1=1,b2=0,zp=1"], "'a1' must be within"),  # NaN sizes
    "large_base": (["--design", "a1=1e9,a2=0,b1=1,b2=0,zp=1"], "base radius (a1, a2)"),  # beyond MuJoCo's range
    "tiny_platform": (["--design", "a1=2,a2=0,b1=1e-300,b2=0,zp=1"], "platform radius (b1, b2)"),
    "unit_inf": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--unit-m", "inf"], "--unit-m"),  # ZeroDivisionError
    "unit_tiny": (["--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--unit-m", "1e-300"], "--unit-m"),
}


def test_export_refuses_a_model_mujoco_cannot_take_and_keeps_the_previous_file(tmp_path):
    from cli_driver import cli_many

    out = tmp_path / "model.xml"
    out.write_text("previous")
    names = sorted(REFUSED)
    for name, (code, _, err) in zip(
        names, cli_many([["export", *REFUSED[name][0], "--mjcf", str(out)] for name in names])
    ):
        assert code == 2, (name, err)
        assert REFUSED[name][1] in err and "np.float64" not in err, (name, err)
        assert len(err.strip().splitlines()) == 1, (name, err)
    assert out.read_text() == "previous"


def test_export_on_a_full_disk_leaves_the_previous_file_whole(tmp_path):
    out = tmp_path / "model.xml"
    out.write_text("previous")
    done = _cli("export", "--design", FIG4A, "--mjcf", str(out), file_limit=4096)  # the model is ~10 kB
    assert done.returncode == 4, done.stderr
    assert out.read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.xml"]  # no temporary file left
    assert "runs.jsonl" not in done.stderr
    done = _cli("export", "--design", FIG4A, "--mjcf", str(out))
    assert done.returncode == 0, done.stderr
    pytest.importorskip("mujoco").MjModel.from_xml_path(str(out))


def test_view_on_a_full_disk_leaves_the_previous_view_whole(tmp_path):
    pytest.importorskip("plotly")
    out = tmp_path / "view.html"
    out.write_text("<html>previous</html>")
    done = _cli("view", "--design", FIG4A, "--out", str(out), file_limit=2**20)  # a view is ~4.8 MB
    assert done.returncode == 4, done.stderr
    assert out.read_text() == "<html>previous</html>"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["view.html"]


def test_no_space_names_no_solves_file_for_an_export(tmp_path, monkeypatch, capsys):
    from stewart_opt.cli.main import main

    def full(_descriptor):
        raise OSError(errno.ENOSPC, "No space left on device")

    out = tmp_path / "model.xml"
    out.write_text("previous")
    monkeypatch.setattr(os, "fsync", full)
    assert main(["export", "--design", FIG4A, "--mjcf", str(out)]) == 4
    message = capsys.readouterr().err
    assert "no space left" in message and "runs.jsonl" not in message and "unchanged" in message
    assert out.read_text() == "previous"


def test_degenerate_designs_and_folders_as_files_are_one_line_errors(tmp_path):
    from cli_driver import cli_many

    pytest.importorskip("plotly")
    commands = [
        (
            ["view", "--design", "a1=1,a2=0,b1=0,b2=0,zp=0", "--out", str(tmp_path / "v.html")],
            2,
            "platform of zero size",
        ),
        (["view", "--design", FIG4A, "--out", str(tmp_path)], 4, "is a folder"),  # named, not the temporary file
        (["export", "--design", FIG4A, "--mjcf", str(tmp_path)], 4, "is a folder"),
    ]
    for (argv, status, text), (code, _, err) in zip(commands, cli_many([argv for argv, _, _ in commands])):
        assert code == status and text in err and len(err.strip().splitlines()) == 1, (argv, err)
        assert ".tmp" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []
