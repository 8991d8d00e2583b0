"""Options that were answered weakly (accepted against their rule, ignored, or refused only after
the work) now get one line on stderr and their documented exit status before anything runs, each
through the installed entry point in a subprocess (`python -m stewart_opt.cli`)."""

import os
import re
import signal
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONFIGS = os.path.join(ROOT, "configs")
DEMO = os.path.join(CONFIGS, "workspace_demo.yaml")
PAPER = os.path.join(CONFIGS, "paper_fig4.yaml")
DATASHEET = os.path.join(CONFIGS, "datasheet_demo.yaml")
# the workspace demo's worst_condition_number optimum (README)
DESIGN = "a1=3.1701,a2=0.2,b1=1.6234,b2=0.2,zp=2.0016"
#: A refusal comes before anything is computed: well within this (the interpreter's start included);
#: the full default bench took 75-104 s, a --json folder was found after 19 s.
REFUSAL_S = 15.0


def stewart_opt(args, cwd=None, timeout=2 * REFUSAL_S):
    """(exit status, stdout, stderr, seconds) of `stewart-opt ARGS` in a subprocess; the test fails
    when it has not answered within `timeout` (the command and any workers it started are killed)."""
    began = time.perf_counter()
    command = [sys.executable, "-m", "stewart_opt.cli", *args]
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    with subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd, env=env, start_new_session=True
    ) as process:
        try:
            out, err = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)  # its own process group: the command and its workers
            process.communicate()
            pytest.fail(f"no answer within {timeout:g} s: stewart-opt {' '.join(args)}")
    return process.returncode, out, err, time.perf_counter() - began


def one_start_datasheet(folder) -> str:
    """configs/datasheet_demo.yaml with its first named start only (one solve per pair of limits)."""
    text = re.sub(r"initial_guesses:\n  - (.*)\n(  - .*\n)+", r"initial_guesses:\n  - \1\n", open(DATASHEET).read())
    assert text.count("{name: ") == 1
    path = folder / "datasheet_one.yaml"
    path.write_text(text)
    return str(path)


def write_inputs(tmp) -> None:
    """The files the cases name under {tmp}: a one-start data-sheet config, a plain file, a physics
    whose payload MuJoCo cannot carry (1e-9 kg)."""
    one_start_datasheet(tmp)
    (tmp / "a_file").write_text("")
    (tmp / "light_payload.yaml").write_text(
        "physics:\n  unit_m: 0.1\n  payload: {mass_kg: 1.0e-9, com: [0, 0, 0.3], inertia_kgm2: [0.4, 0.4, 0.6]}\n"
        "  leg_stiffness_N_per_m: 2.0e7\n"
    )


EVALUATE = ["evaluate", "--design", DESIGN, "--workspace", DEMO]
DATASHEET_ONE = ["reproduce", "--datasheet", "{tmp}/datasheet_one.yaml", "--frequency-levels", "none"]
DATASHEET_D = DATASHEET_ONE + ["--out", "{tmp}/d"]
EXPORT = ["export", "--design", "a1=2,a2=0.5,b1=1.5,b2=0.5,zp=1.2", "--mjcf", "{tmp}/model.xml"]
#: name -> (arguments, {tmp} the test's folder; exit status; words the one line must hold).
CASES = {
    "gap_underscore": (EVALUATE + ["--certify", "--gap", "0.0_1"], 2, ["--gap", "(0, 1e+06]"]),
    "gap_inf": (EVALUATE + ["--certify", "--gap", "inf"], 2, ["--gap", "(0, 1e+06]"]),
    "gap_overflow": (EVALUATE + ["--certify", "--gap", "1e400"], 2, ["--gap", "(0, 1e+06]"]),
    "max_boxes_underscore": (EVALUATE + ["--certify", "--max-boxes", "1_000"], 2, ["--max-boxes", "2000000"]),
    "max_boxes_huge": (EVALUATE + ["--certify", "--max-boxes", "1000000000000"], 2, ["--max-boxes", "2000000"]),
    "gap_without_certify": (EVALUATE + ["--gap", "0.05"], 2, ["--gap", "--certify"]),
    "max_boxes_without_certify": (EVALUATE + ["--max-boxes", "10"], 2, ["--max-boxes", "--certify"]),
    "force_levels_underscore": (DATASHEET_D + ["--force-levels", "1_80"], 2, ["--force-levels", "1_80"]),
    "force_levels_beyond_config": (DATASHEET_D + ["--force-levels", "1e13"], 2, ["--force-levels", "1e+12"]),
    "datasheet_config": (DATASHEET_D + ["--config", PAPER], 2, ["--config", "--datasheet"]),
    "datasheet_out_file": (DATASHEET_ONE + ["--force-levels", "none", "--out", "{tmp}/a_file"], 4, ["--out", "a_file"]),
    "certify_seconds_alone": (["bench", "--certify-seconds", "5"], 2, ["--certify-seconds", "--certify"]),
    "scaling_grids_alone": (["bench", "--scaling-grids", "a"], 2, ["--scaling-grids", "from 2 to 10"]),
    "scaling_grids_default_bench": (["bench", "--scaling-grids", "3"], 2, ["--scaling-grids", "--scaling"]),
    "scaling_time_limit_alone": (["bench", "--scaling-time-limit", "5"], 2, ["--scaling-time-limit", "--scaling"]),
    "starts_zero_with_front": (["bench", "--front", "--starts", "0"], 2, ["--starts", "--front"]),  # 0 is given too
    "front_workspace": (["bench", "--front", "--workspace", DEMO], 2, ["--workspace", "--front"]),
    "cluster_front": (["bench", "--cluster", "--front"], 2, ["--cluster", "--front", "one benchmark per run"]),
    "certify_no_workspace": (["bench", "--certify", "--workspace", PAPER], 2, ["paper_fig4.yaml", "workspace"]),
    "json_folder": (["bench", "--json", "{tmp}"], 4, ["--json", "folder"]),
    "json_missing_folder": (["bench", "--front", "--json", "{tmp}/no/r.json"], 4, ["--json", "no such folder"]),
    "unit_m_with_physics": (EXPORT + ["--config", DATASHEET, "--unit-m", "1"], 2, ["--unit-m", "unit_m 0.1"]),
    "payload_blames_config": (EXPORT + ["--config", "{tmp}/light_payload.yaml"], 2, ["light_payload.yaml", "physics"]),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(CASES))
def test_refused_in_one_line_before_any_work(name, tmp_path):
    template, status, words = CASES[name]
    write_inputs(tmp_path)
    code, _, err, seconds = stewart_opt([arg.replace("{tmp}", str(tmp_path)) for arg in template], cwd=tmp_path)
    lines = err.strip().splitlines()
    assert code == status, (name, code, err[-500:])
    assert len(lines) == 1 and lines[0].startswith("error: "), (name, err[-500:])
    for word in words:
        assert word in lines[0], (name, word, lines[0])
    if name == "payload_blames_config":
        assert "--design" not in lines[0], lines[0]  # the design is fine: the physics' masses are not
    assert seconds < REFUSAL_S, (name, seconds)
    # nothing was computed and written: no section, no model
    assert not (tmp_path / "d").exists() and not (tmp_path / "model.xml").exists()


def test_bench_certify_finds_its_default_config_from_any_folder(tmp_path):
    # from a folder without configs/, the default config is the source tree's: the refusal is then
    # the --json folder (checked after the config), not a missing configs/workspace_demo.yaml
    code, _, err, seconds = stewart_opt(["bench", "--certify", "--json", str(tmp_path)], cwd=tmp_path)
    assert code == 4 and "--json" in err and "workspace_demo" not in err, err[-500:]
    assert seconds < REFUSAL_S


@pytest.mark.slow  # two data sheets of one solve per pair (5-15 s each on a shared machine)
def test_datasheet_pairs_without_a_verified_optimum_are_not_a_success(tmp_path):
    # No design reaches 1000 Hz: along a translation d, d^T K d = k sum (n_i . d)^2 <= 6 k, so the
    # first frequency is at most sqrt(6 k / m) / (2 pi) = 276 Hz for k = 2e7 N/m and m = 40 kg.
    # That pair's row is n/a; the pair without limits has a verified optimum.
    config = one_start_datasheet(tmp_path)
    base = ["reproduce", "--datasheet", config, "--force-levels", "none"]
    mixed = base + ["--frequency-levels", "1000,none", "--out", str(tmp_path / "mixed")]
    code, _, err, _ = stewart_opt(mixed, cwd=tmp_path, timeout=300)
    assert code == 1, err[-500:]
    assert "1 of 2 pairs" in err and "1000 Hz" in err, err[-500:]
    section = (tmp_path / "mixed" / "datasheet.md").read_text()
    assert "| none | 1000 Hz | 0 of 1 |" in section and "| none | none | 1 of 1 |" in section
    alone = base + ["--frequency-levels", "1000", "--out", str(tmp_path / "alone")]
    code, _, err, _ = stewart_opt(alone, cwd=tmp_path, timeout=300)
    assert code == 3 and "1 of 1 pairs" in err, err[-500:]
    assert (tmp_path / "alone" / "datasheet.md").exists()  # the section is kept, its row n/a
