"""Every code block of README.md and docs/*.md works as written: Python blocks run (against real
runs of the configs they read), `stewart-opt` command lines parse with the real argument parser
and name files that exist, YAML blocks parse (a run-config fragment validates as part of a config)."""

import re
import shlex
from pathlib import Path

import pytest
import yaml

from stewart_opt.cli import main
from stewart_opt.cli.main import build_parser
from stewart_opt.study.config.run_config import parse_config
from stewart_opt.study.config.yaml_file import parse_yaml
from stewart_opt.study.errors import ConfigError

ROOT = Path(__file__).parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
#: What a placeholder in a command line stands for when it is parsed.
PLACEHOLDERS = {
    "CONFIG.yaml": "configs/workspace_demo.yaml",
    "CONFIG": "configs/workspace_demo.yaml",
    "FILE.yaml": "architecture.yaml",
    "DIR": "results/x",
    "HOST": "127.0.0.1",
    "SCHEDULER": "127.0.0.1",
    "N": "2",
    "L": "1",
    "D": "a1=2,a2=0.5,b1=1.7,b2=0.3,zp=1",
}
#: Run outputs that Python blocks read, made by real runs of the configs that produce them.
RUNS = {
    "results/paper_fig4": ["run", "configs/paper_fig4.yaml", "--out", "results/paper_fig4", "--quiet"],
    "results/sweep_demo": ["sweep", "configs/sweep_demo.yaml", "--out", "results/sweep_demo", "--quiet"],
}


def _blocks(language: str):
    for page in PAGES:
        for match in BLOCK.finditer(page.read_text()):
            if match.group(1) == language:
                line = page.read_text()[: match.start()].count("\n") + 1
                yield pytest.param(page, match.group(2), id=f"{page.name}:{line}")


def _command_lines(text: str):
    for raw in text.splitlines():
        line = raw.split(" #", 1)[0].strip()
        if line.startswith("stewart-opt "):
            yield raw, line


def _argv(line: str) -> list[str]:
    line = re.sub(r"\[[^\]]*\]", "", line)  # optional parts, shown in brackets
    words = []
    for word in shlex.split(line)[1:]:
        for placeholder, value in sorted(PLACEHOLDERS.items(), key=lambda item: -len(item[0])):
            word = re.sub(rf"(?<![\w.]){re.escape(placeholder)}(?![\w])", value, word)
        words.append(word)
    return words


@pytest.mark.parametrize("page, text", list(_blocks("bash")))
def test_every_command_line_parses_and_names_existing_configs(page, text):
    parser = build_parser()
    for raw, line in _command_lines(text):
        argv = _argv(line)
        try:
            parser.parse_args(argv)
        except SystemExit as stop:
            pytest.fail(f"{page.name}: {raw.strip()!r} does not parse (exit {stop.code})")
        for word in argv:
            if word.startswith("configs/"):
                assert (ROOT / word).is_file(), f"{page.name}: {raw.strip()!r} names a missing {word}"


@pytest.mark.parametrize("page, text", list(_blocks("yaml")))
def test_every_yaml_block_parses_and_a_config_fragment_validates(page, text):
    document = parse_yaml(text, page.name)  # the toolbox's own reader (YAML 1.2 numbers)
    assert isinstance(document, dict), f"{page.name}: a YAML block is not a mapping"
    if "grid" in document:
        return  # a sweep file: its base names a file of the reader's
    try:
        # a fragment of a run config: the keys it shows, with a start so that it is a whole config
        parse_config({"random_starts": {"count": 1}} | document, source=page.name)
    except ConfigError as error:
        pytest.fail(f"{page.name}: a YAML block is not a valid run config: {error}")


def _fewer_starts(document: dict) -> dict:
    """The same config with 2 random starts (the blocks read the runs' files, not their numbers)."""
    for run in (document, document.get("base")):
        if isinstance(run, dict) and "random_starts" in run:
            run["random_starts"] = run["random_starts"] | {"count": 2}
    return document


@pytest.fixture(scope="module")
def worked_folder(tmp_path_factory):
    """A folder with the project's configs (with fewer random starts), where the runs that Python
    blocks read are made on demand."""
    folder = tmp_path_factory.mktemp("docs")
    (folder / "configs").mkdir()
    for config in (ROOT / "configs").glob("*.yaml"):
        document = _fewer_starts(yaml.safe_load(config.read_text()))
        (folder / "configs" / config.name).write_text(yaml.safe_dump(document, sort_keys=False))
    return folder


PYTHON_PAGES = sorted({param.values[0] for param in _blocks("python")})


@pytest.mark.slow  # real runs of the configs the blocks read
@pytest.mark.parametrize("page", PYTHON_PAGES, ids=[page.name for page in PYTHON_PAGES])
def test_every_python_block_runs(page, worked_folder, monkeypatch):
    """A page's Python blocks run in order in one namespace, as a reader would paste them."""
    pandas = pytest.importorskip("pandas")
    pytest.importorskip("plotly")
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(worked_folder)
    namespace: dict = {}
    for param in _blocks("python"):
        if param.values[0] != page:
            continue
        text = param.values[1]
        for folder, argv in RUNS.items():
            made = any((worked_folder / folder / log).exists() for log in ("runs.jsonl", "solves.jsonl"))
            if folder in text and not made:
                assert main(argv) in (0, 1), f"{' '.join(argv)} failed"
        exec(compile(text, f"{param.id} block", "exec"), namespace)
        for name, value in namespace.items():
            # a block that filters a table down to nothing shows nothing: count that as broken
            if isinstance(value, pandas.DataFrame):
                assert len(value), f"{param.id}: {name} is an empty table"
