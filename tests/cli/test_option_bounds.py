"""Every numeric option has bounds: a value outside them is one line on stderr and exit 2, before
anything runs (bench --starts -5 was exit 70; --workers 64 on 2 cores forked 64 processes)."""

import os

from cli_driver import cli_many

DEMO = "configs/workspace_demo.yaml"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_out_of_bounds_options_are_refused_in_one_line(tmp_path):
    config = os.path.join(ROOT, "configs", "paper_fig4.yaml")
    demo = os.path.join(ROOT, DEMO)
    cases = {
        "starts_negative": (["bench", "--starts", "-5"], "--starts"),
        "starts_underscore": (["bench", "--starts", "1_0"], "--starts"),
        "seed_negative": (["bench", "--seed", "-1"], "--seed"),
        "memory_starts_zero": (["bench", "--memory-starts", "0"], "--memory-starts"),
        "time_limit_negative": (["bench", "--scaling-time-limit", "-1"], "--scaling-time-limit"),
        "time_limit_nan": (["bench", "--scaling-time-limit", "nan"], "--scaling-time-limit"),
        "grid_50": (["bench", "--workspace", demo, "--scaling", "--scaling-grids", "50"], "from 2 to 10"),
        "grid_9": (["bench", "--workspace", demo, "--scaling", "--scaling-grids", "3,9"], "59049 sample poses"),
        "workers": (
            ["run", config, "--workers", str(2 * len(os.sched_getaffinity(0)) + 1), "--out", str(tmp_path / "r")],
            "--workers",
        ),
        "sweep_workers": (
            [
                "sweep",
                os.path.join(ROOT, "configs", "sweep_demo.yaml"),
                "--out",
                str(tmp_path / "s"),
                "--workers",
                "64",
            ],
            "--workers",
        ),
        "family_members": (["compare", config, "--family-members", "1000000"], "--family-members"),
        "unit_m": (
            ["export", "--design", "a1=2,a2=0,b1=1,b2=0,zp=1", "--unit-m", "1e300", "--mjcf", "x.xml"],
            "--unit-m",
        ),
    }
    names = sorted(cases)
    for name, (code, _, err) in zip(names, cli_many([cases[name][0] for name in names])):
        assert code == 2, (name, code, err)
        assert cases[name][1] in err and len(err.strip().splitlines()) == 1, (name, err)
    assert not (tmp_path / "r").exists() and not (tmp_path / "s").exists() and not os.path.exists("x.xml")


def test_workspace_ranges_are_bounded(tmp_path):
    cases = {
        "translation": ("translation: {x: [-1.0e300, 1.0e300]}", "workspace.translation.x"),
        "rotation": ("rotation_deg: {roll: [-1000000, 1000000]}", "workspace.rotation_deg.roll"),
        "scaled_rotation": ("rotation_deg: {roll: [-10, 10]}\n  scale: 100", "workspace.scale"),
        "task_pose": ("samples: {poses: [[0, 0, 0, 0, 0, 1000000]]}", "workspace.samples.poses[0]"),
    }
    commands = []
    for name, (text, _) in cases.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(f"workspace:\n  {text}\n")
        commands.append(["evaluate", "--design", "a1=2,a2=0.5,b1=1,b2=0.2,zp=1.5", "--workspace", str(path)])
    for (name, (_, key)), (code, _, err) in zip(cases.items(), cli_many(commands)):
        assert code == 2 and key in err and len(err.strip().splitlines()) == 1, (name, err)
