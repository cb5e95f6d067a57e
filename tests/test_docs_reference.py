"""The documentation's reference pages are written from the code (`physswarm docs reference`):
the committed ones must be what the code gives today, and what they describe must be what
physswarm really writes."""

import re
from pathlib import Path

import pytest

import physswarm
from physswarm.batch import store as stores
from physswarm.cli import common, docs_reference
from physswarm.cli.main import main
from physswarm.core.metrics import COLUMN_HELP, COLUMNS
from physswarm.runner.run import SUMMARY_HELP
from physswarm.scenario import world as worlds

DOCS = Path(__file__).parent.parent / "docs"
#: A world small enough to run in a second: 7 modules, 4 cells from the light.
TINY = ["width=20", "height=20", "start=[10,10]", "R=1.5", "light_source=[6,10]"]


def test_the_committed_reference_pages_are_what_the_code_gives(tmp_path):
    written = docs_reference.write_reference(tmp_path)
    stale = [str(path.relative_to(tmp_path)) for path in written
             if not (DOCS / path.relative_to(tmp_path)).is_file()
             or (DOCS / path.relative_to(tmp_path)).read_text() != path.read_text()]
    assert not stale, (f"docs/{', docs/'.join(stale)} differ from what the code gives: run "
                       f"'physswarm docs reference' and commit the pages")


def test_every_world_key_is_on_the_world_keys_page_once_with_its_reader():
    page = (DOCS / "reference" / "world-keys.md").read_text()
    for controller in physswarm.core.registry.BUNDLED:
        for key in worlds.schema(controller):
            assert len(re.findall(rf"^\| `{re.escape(key)}` \|", page, re.M)) == 1, key
    assert "## The lattice substrate" in page and "## The turing controller" in page


def test_the_output_columns_and_summary_fields_are_those_a_run_writes(tmp_path):
    assert list(COLUMN_HELP) == list(COLUMNS)
    result = physswarm.run(worlds.load("light", TINY), substrate="lattice", steps=3,
                           out=tmp_path / "run")
    assert list(SUMMARY_HELP) == list(result.summary)
    header = (tmp_path / "run" / "metrics.csv").read_text().splitlines()[0]
    assert header.split(",") == list(COLUMNS)


def test_the_store_layout_names_every_path_a_batch_leaves_in_the_store(tmp_path):
    root = tmp_path / "store"
    assert main(["sweep", "light", "--substrate", "lattice", "--grid", "p=0,8", "--seeds", "0",
                 "--steps", "3", *[f"--set={s}" for s in TINY], "--workers", "1",
                 "--store", str(root), "--out", str(tmp_path / "s.csv")]) == 0
    patterns = [re.compile(re.escape(path.rstrip("/")).replace("DIGEST", "[0-9a-f]{24}")
                           .replace("TAG", "[0-9a-f]+").replace(r"\*", "[^/]+") + "$")
                for path, _ in stores.LAYOUT]
    found = [p.relative_to(root).as_posix() for p in root.rglob("*")]
    assert any(name.endswith("key.json") for name in found)
    for name in found:
        assert any(p.match(name) for p in patterns), f"'{name}' is not in store.LAYOUT"
    for name in stores.RUN_FILES:
        assert any(path == f"runs/DIGEST/{name}" for path, _ in stores.LAYOUT), name


@pytest.mark.parametrize("argv, status", [
    (["run", "no-such-world"], common.BAD_INPUT),
    (["run", "light", "--substrate", "lattice", "--steps", "2", "--set", "R=1"], common.DONE),
])
def test_the_exit_statuses_physswarm_returns_are_the_listed_ones(argv, status, tmp_path,
                                                                   monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*argv, *(["--quiet"] if argv[0] == "run" else [])]) == status
    page = (DOCS / "reference" / "exit-statuses.md").read_text()
    assert f"| `{status}` |" in page


def test_a_nested_schema_lists_the_keys_of_its_inner_tables():
    page = (DOCS / "reference" / "file-formats.md").read_text()
    for key in ("scenarios[].runs.*.values", "suite.text", "metrics[].worse", "samples"):
        assert f"| `{key}` |" in page, key


def test_the_command_line_page_holds_every_subcommands_help():
    page = (DOCS / "reference" / "cli.md").read_text()
    for name, parser in docs_reference._subparsers(main.__globals__["build_parser"]()):
        assert f"## physswarm {name}\n" in page
        for action in parser._actions:
            for option in action.option_strings:
                assert option in page, (name, option)
