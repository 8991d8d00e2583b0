"""`run --out DIR`: results already in DIR are never lost (a fresh run is refused, --force moves
them to a folder it names, an interrupt deletes nothing), and a folder or file that cannot be
used is one line naming it, with the documented exit status."""

import json
import os
import resource
import signal
import subprocess
import sys
import time

import pytest
import yaml
from cli_driver import cli_many

#: end-to-end multistarts in a subprocess: left out of the quick loop
pytestmark = pytest.mark.slow

QUICK = {"name": "quick", "costs": ["determinant"], "random_starts": {"count": 3, "seed": 2}}
OTHER = {"name": "other", "costs": ["condition_number"], "random_starts": {"count": 3, "seed": 4}}
#: long enough (minutes) to be interrupted
LONG = {"name": "long", "costs": ["condition_number"], "random_starts": {"count": 4000, "seed": 3}}


def _config(tmp_path, document, name="config.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(document))
    return str(path)


def _cli(*args, file_limit=None):
    """(exit status, stdout, stderr) of `stewart-opt ARGS` in its own interpreter."""

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, file_limit))

    done = subprocess.run(
        [sys.executable, "-m", "stewart_opt.cli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        preexec_fn=limit if file_limit else None,
    )
    return done.returncode, done.stdout, done.stderr


def _one_line(stderr):
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in stderr, stderr
    return lines[0]


def _files(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file() and p.name != ".lock"}


@pytest.fixture
def old_results(tmp_path):
    """An out folder holding a finished run of QUICK: (folder, its files' bytes)."""
    out = tmp_path / "out"
    ((code, _, err),) = cli_many([["run", _config(tmp_path, QUICK, "quick.yaml"), "--out", str(out), "--quiet"]])
    assert code == 0, err
    return out, _files(out)


@pytest.mark.parametrize("document", [OTHER, QUICK], ids=["another config", "the same config"])
def test_a_fresh_run_into_a_folder_holding_results_is_refused(tmp_path, old_results, document):
    out, before = old_results
    ((code, _, err),) = cli_many([["run", _config(tmp_path, document), "--out", str(out), "--quiet"]])
    assert code == 2
    line = _one_line(err)
    assert str(out) in line and "--resume" in line and "--force" in line and "previous-" in line
    assert _files(out) == before


def test_force_moves_the_old_results_to_the_folder_it_names(tmp_path, old_results):
    out, before = old_results
    ((code, _, err),) = cli_many([["run", _config(tmp_path, OTHER), "--out", str(out), "--quiet", "--force"]])
    assert code == 0, err
    (aside,) = out.glob("previous-*")
    assert f"moved to {aside}" in err
    assert _files(aside) == before  # every file, byte for byte
    assert json.loads((out / "results.json").read_text())["config"]["name"] == "other"
    # a second --force keeps both earlier runs
    ((code, _, err),) = cli_many([["run", _config(tmp_path, QUICK), "--out", str(out), "--quiet", "--force"]])
    assert code == 0, err
    assert len(list(out.glob("previous-*"))) == 2 and _files(aside) == before


def test_an_interrupted_forced_run_deletes_nothing(tmp_path, old_results):
    out, before = old_results
    command = [sys.executable, "-m", "stewart_opt.cli", "run", _config(tmp_path, LONG), "--out", str(out)]
    process = subprocess.Popen(
        [*command, "--quiet", "--force", "--workers", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 120
    while not list(out.glob("previous-*")) and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.005)
    process.send_signal(signal.SIGINT)  # at once: before or just after its first solve
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    (aside,) = out.glob("previous-*")
    assert _files(aside) == before


def test_an_out_that_is_a_symlink_loop_is_named(tmp_path):
    loop = tmp_path / "loop"
    os.symlink(loop, loop)
    ((code, _, err),) = cli_many([["run", _config(tmp_path, QUICK), "--out", str(loop), "--quiet"]])
    assert code == 4
    line = _one_line(err)
    assert str(loop) in line and "symbolic link loop" in line and "File exists" not in line


def test_an_empty_out_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ((code, _, err),) = cli_many([["run", _config(tmp_path, QUICK), "--out", "", "--quiet"]])
    assert code == 2
    assert "--out" in _one_line(err)
    assert not (tmp_path / "results").exists()  # not results/<name> in its place


@pytest.mark.parametrize(
    ("limit", "names"),
    [(5000, ("runs.jsonl", "results.json")), (20000, ("best_designs.png",))],
    ids=["solves", "figure"],
)
def test_a_file_size_limit_names_the_file(tmp_path, limit, names):
    out = tmp_path / "out"
    code, _, err = _cli("run", _config(tmp_path, QUICK), "--out", out, "--quiet", file_limit=limit)
    assert code == 4
    line = _one_line(err)
    assert "File too large" in line
    assert any(line.startswith(f"error: {out / name}: ") for name in names), line
    assert f"finished solves are in {out / 'runs.jsonl'}" in line


def test_a_full_disk_names_the_real_folder(tmp_path):
    out = tmp_path / "out"
    # /dev/full takes no byte: every write to the log fails with ENOSPC, as on a full disk
    script = (
        "import sys\n"
        "import stewart_opt.study.records.run_records as records\n"
        "real = records.RunLog.__init__\n"
        "def full(self, *args, **kwargs):\n"
        "    real(self, *args, **kwargs)\n"
        "    self._file.close()\n"
        "    self._file = open('/dev/full', 'w')\n"
        "records.RunLog.__init__ = full\n"
        "from stewart_opt.cli import main\n"
        f"sys.exit(main(['run', {_config(tmp_path, QUICK)!r}, '--out', {str(out)!r}, '--quiet']))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert done.returncode == 4
    line = _one_line(done.stderr)
    assert line.startswith(f"error: {out / 'runs.jsonl'}: no space left on the device")
    assert "DIR" not in line and f"finished solves are in {out / 'runs.jsonl'}" in line
