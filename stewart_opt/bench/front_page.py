"""README.md's example outputs, kept as the JSON of the commands that printed them (docs/front_*.json).

Each example is a real `stewart-opt` command, run in a child process (this layer is below the
CLI): its standard output is kept with the command and the date. `stewart-opt bench --page
README.md` renders each of README's generated blocks from its JSON (performance_page.render);
the tests check the rendering and that the command still prints what the JSON holds.

Run `python -m stewart_opt.bench.front_page [DIR]` (default docs) to write the JSON anew.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

from .stamp import measured_now

#: JSON file (beside the page's docs) -> the example's command line after `stewart-opt`; "{out}"
#: is a fresh results folder.
EXAMPLES = {
    "front_evaluate.json": ["evaluate", "--design", "a1=3.464,a2=0,b1=1.732,b2=0,zp=1.732"],
    "front_workspace_demo.json": ["run", "configs/workspace_demo.yaml", "--out", "{out}"],
}
#: How README names a fresh results folder in a printed line.
OUT = "results/example"


def printed(argv: list[str], cwd: Path | None = None) -> str:
    """The standard output of `stewart-opt *argv` (a fresh results folder for "{out}", named OUT
    in the text); RuntimeError naming the command when it exits non-zero."""
    with tempfile.TemporaryDirectory() as folder:
        out = str(Path(folder) / "out")
        args = [a.replace("{out}", out) for a in argv]
        done = subprocess.run(
            [sys.executable, "-m", "stewart_opt.cli", *args], cwd=cwd, capture_output=True, text=True, check=False
        )
        if done.returncode != 0:
            raise RuntimeError(f"stewart-opt {' '.join(argv)} exited {done.returncode}: {done.stderr.strip()[-300:]}")
        return done.stdout.replace(out, OUT)


def example_report(file: str, cwd: Path | None = None) -> dict:
    """The JSON of one example (EXAMPLES): its command, date and standard output."""
    argv = EXAMPLES[file]
    command = "stewart-opt " + " ".join(a.replace("{out}", OUT) for a in argv)
    date = measured_now()
    return {"example": command, "argv": argv, "date": date, "stdout": printed(argv, cwd)}


def shown(report: dict) -> str:
    """What README shows of an example's output: all of it, but for a run only its table (the
    header, the rule and one line per cost; not the indented details and notes)."""
    lines = report["stdout"].splitlines()
    if report["argv"][0] != "run":
        return "\n".join(lines)
    start = next(i for i, line in enumerate(lines) if line.startswith("cost "))
    table = []
    for line in lines[start:]:
        if line.startswith(("reached:", "a workspace cost", "top views")):
            break
        if not line.startswith(" "):
            table.append(line)
    return "\n".join(table)


def render_example(report: dict) -> str:
    """README's block of one example: the shown output as a text block."""
    return "```text\n" + shown(report) + "\n```"


def write_examples(folder: Path, cwd: Path | None = None) -> list[Path]:
    """Run every example and write its JSON into `folder`; the paths written."""
    paths = []
    for file in EXAMPLES:
        path = Path(folder) / file
        path.write_text(json.dumps(example_report(file, cwd), indent=1) + "\n")
        paths.append(path)
    return paths


if __name__ == "__main__":
    for written in write_examples(Path(sys.argv[1] if len(sys.argv) > 1 else "docs")):
        print(written)
