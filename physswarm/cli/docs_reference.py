"""The reference pages of the documentation site, written from the code: the world keys (from
their declarations), the command line (from the parsers), the file formats (from the schemas of
`physswarm.core.specfile` and the bundled files' headers), the run store's layout, the output
columns and the exit statuses. ``physswarm docs reference`` writes them; a test writes them
again and fails when the committed pages differ, so they cannot go stale."""

from __future__ import annotations

import argparse
import os
from contextlib import contextmanager
from pathlib import Path

from physswarm.cli import common
from physswarm.core import registry
from physswarm.core.bundled import bundled
from physswarm.core.specfile import Field

#: The foot of every generated page (mkdocs shows it; the test compares it too).
FOOT = ("\n---\n\n*Written from the code by `physswarm docs reference`; do not edit by hand "
        "(`tests/test_docs_reference.py` fails when this page differs from what the code "
        "gives).*\n")
#: The width the parsers' help is formatted at, the same on every terminal.
HELP_WIDTH = "100"


def cell(text) -> str:
    """A value as a Markdown table cell: pipes escaped, one line."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def table(header: tuple[str, ...], rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def page(title: str, intro: str, *sections: str) -> str:
    return f"# {title}\n\n{intro.strip()}\n\n" + "\n".join(sections) + FOOT


# --- world keys ------------------------------------------------------------------------------

def key_readers() -> list[tuple[str, str, dict]]:
    """(title, who reads them, keys) for every part of physswarm that declares world keys."""
    from physswarm.hardware import imperfect as hardware
    from physswarm.scenario import world as worlds

    parts = [("The world", "every substrate", worlds.WORLD_KEYS)]
    for name in registry.known_substrates():
        backend = registry.substrate(name)
        if backend.keys:
            only = (f"; a world that sets {', '.join(f'`{k}`' for k in backend.exclusive)} away "
                    f"from its default runs on no other substrate" if backend.exclusive else "")
            parts.append((f"The {name} substrate", f"the {name} substrate{only}", backend.keys))
    parts.append(("The hardware", "the hardware model (every substrate)", hardware.KEYS))
    declared: dict[str, tuple[str, object]] = {}  # key -> (controller, its Key)
    for name in registry.BUNDLED:
        keys = registry.controller_class(name).KEYS
        shared = sorted({declared[k][0] for k, spec in keys.items()
                         if k in declared and declared[k][1] is spec})
        own = {k: spec for k, spec in keys.items() if declared.get(k, (None, None))[1] is not spec}
        declared.update({k: (name, spec) for k, spec in own.items()})
        also = "".join(f", which also reads every key of the {other} controller" for other in shared)
        if own:
            parts.append((f"The {name} controller", f"the {name} controller{also}", own))
    parts.append(("The run", "the runner", worlds.RUN_KEYS))
    return parts


def _default(value) -> str:
    from physswarm.scenario import world as worlds

    return f"`{worlds.toml_value(value)}`"


def world_keys_page() -> str:
    sections = []
    for title, reader, keys in key_readers():
        rows = [(f"`{name}`", _default(key.default), key.allowed, key.help)
                for name, key in keys.items()]
        sections.append(f"## {title}\n\nRead by {reader}.\n\n"
                        + table(("key", "default", "allowed", "meaning"), rows))
    return page("World keys", """
Every key a world file may set (or `--set` override), declared once by the part of physswarm
that reads it; anything a world leaves out takes its default. `physswarm worlds --keys
[--controller NAME]` prints the same from the code. How a world file is written:
[World files](world-files.md).""", *sections)


# --- the command line ------------------------------------------------------------------------

@contextmanager
def _help_width():
    before = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_WIDTH
    try:
        yield
    finally:
        if before is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = before


def _subparsers(parser: argparse.ArgumentParser) -> list[tuple[str, argparse.ArgumentParser]]:
    """(name, parser) of every subcommand under `parser`, depth first, in the help's order."""
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found.append((name, sub))
                found += [(f"{name} {inner}", p) for inner, p in _subparsers(sub)]
    return found


def cli_page() -> str:
    from physswarm.cli.main import build_parser

    with _help_width():
        parser = build_parser()
        sections = [f"## physswarm\n\n```text\n{parser.format_help()}```\n"]
        sections += [f"## physswarm {name}\n\n```text\n{sub.format_help()}```\n"
                     for name, sub in _subparsers(parser)]
    return page("Command line", """
Every subcommand's help, as `physswarm COMMAND --help` prints it. Bad input is one line naming
the offending option or key and exit status 2 ([Exit statuses](exit-statuses.md)).""",
                *sections)


# --- file formats ----------------------------------------------------------------------------

def _types(field: Field) -> str:
    names = {bool: "boolean", int: "integer", float: "number", str: "string", list: "list",
             dict: "table", type(None): "null"}
    types = [t for t in field.types if not (t is int and float in field.types)]
    return " or ".join(names.get(t, t.__name__) for t in types)


def field_rows(schema: dict[str, Field], prefix: str = "") -> list[tuple[str, str, str, str]]:
    """(key, type, required, what it must be) of every key of `schema`, the keys of its nested
    tables after their table's (``runs.*.values``, ``metrics[].worse``)."""
    rows = []
    for name, field in schema.items():
        key = f"{prefix}{name}"
        rows.append((f"`{key}`", _types(field), "yes" if field.required else "", field.must))
        if field.table is not None:
            rows += field_rows(field.table, f"{key}.")
        inner = field.items or field.values
        if inner is not None and inner.table is not None:
            rows += field_rows(inner.table, f"{key}{'[]' if field.items else '.*'}.")
    return rows


def header_comment(path: Path) -> str:
    """The comment lines a bundled file opens with (its own documentation of the format)."""
    lines = []
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            break
        lines.append(line)
    return "\n".join(lines) + "\n"


def _formats() -> list[tuple[str, str, str, dict, Path | None]]:
    """(title, anchor, what it is, schema, a bundled file whose header documents it)."""
    from physswarm.analysis import claims, regress, suite, twin, validate

    return [
        ("Claims file", "claims-file", "the claims `physswarm validate --claims FILE` checks "
         "(TOML)", claims.SCHEMA, bundled("claims")["paper"]),
        ("Suite file", "suite-file", "a regression suite, `physswarm regress record --suite FILE` "
         "(TOML)", suite.SCHEMA, bundled("regress")["quick"]),
        ("Rows file", "rows-file", "the twin's rows, `physswarm twin --rows FILE` (TOML)",
         twin.SCHEMA, bundled("twin")["rows"]),
        ("Baseline file", "baseline-file", "a regression baseline, written by `physswarm regress "
         "record` and read by `regress check` (JSON)", regress.SCHEMA, None),
        ("Battery record", "battery-record", "a store's `battery.json`, written by `physswarm "
         "validate` and read by `physswarm report` (JSON)", validate.SCHEMA, None),
    ]


def file_formats_page() -> str:
    sections = []
    for title, anchor, what, schema, example in _formats():
        text = f"## {title} {{#{anchor}}}\n\n{what[0].upper()}{what[1:]}.\n\n"
        for part, fields in schema.items():
            text += (f"Keys of {part}:\n\n"
                     + table(("key", "type", "required", "must be"), field_rows(fields)) + "\n")
        if example is not None:
            text += (f"The bundled `worlds/{example.parent.name}/{example.name}` opens with:\n\n"
                     f"```toml\n{header_comment(example)}```\n")
        sections.append(text)
    return page("File formats", """
Every file physswarm reads is checked by one loader (`physswarm.core.specfile`) against its
schema, down to the items of its lists and the keys of its nested tables: an unknown key, a
missing required key or a value of the wrong type (NaN and infinity included) is one line naming
the file, the entry and the key, with the offending value and what is expected, and exit status
2, before anything runs. World files are in [World files](world-files.md).""", *sections)


# --- the store, the outputs, the exit statuses ----------------------------------------------

def store_page() -> str:
    from physswarm.batch import store

    rows = [(f"`{path}`", what) for path, what in store.LAYOUT]
    return page("Run store layout", f"""
The run store is a folder (`--store DIR`, default `{store.DEFAULT_STORE}`) that every batch
command shares. Why a stored run can be trusted is explained in
[The run store's keys](../explanation/run-store.md).""",
                table(("path in the store", "what it is"), rows),
                "`physswarm store prune [--dry-run]` removes the runs no key of the installed "
                "code reaches.\n")


def outputs_page() -> str:
    from physswarm.core.metrics import COLUMN_HELP, COLUMNS
    from physswarm.runner.run import SUMMARY_HELP

    return page("Outputs", """
A run writes `DIR/summary.json` and `DIR/metrics.csv` (default `DIR` =
`runs/WORLD-SUBSTRATE-sSEED`, or `runs/WORLD-CONTROLLER-SUBSTRATE-sSEED` for a controller other
than `turing`), each whole or not at all. Same seed, same bytes: both are identical across runs
and processes. Shape index and groups are over the active modules.""",
                "## summary.json\n\n"
                + table(("field", "meaning"), [(f"`{k}`", v) for k, v in SUMMARY_HELP.items()]),
                "## metrics.csv\n\nOne row per control step, these columns in this order:\n\n"
                + table(("column", "meaning"), [(f"`{c}`", COLUMN_HELP[c]) for c in COLUMNS]))


def exit_statuses_page() -> str:
    rows = [(f"`{status}`" if status != common.SIGNALLED else f"`{status} + N`", meaning)
            for status, meaning in common.EXIT_STATUSES.items()]
    return page("Exit statuses", """
Every subcommand exits with one of these. An error is one line on standard error, starting
`physswarm: error:`.""", table(("status", "meaning"), rows))


def gallery_page() -> str:
    from physswarm.scenario import world as worlds

    entries = [f"## `{name}`\n\n{worlds.describe(path)}\n\n"
               f'<video src="{name}.mp4" controls autoplay muted loop playsinline width="480"></video>\n'
               for name, path in sorted(bundled("worlds").items())]
    return page("Gallery", """
Each bundled world on disks, the view following the group, bonds drawn. The clips are made into
the built site by `physswarm docs gallery --site site/` after `mkdocs build` (the repository
keeps no videos); on a site built without them the players stay empty.""", *entries)


#: Every generated page: its path under the docs folder and the function that writes it.
PAGES = {
    "reference/world-keys.md": world_keys_page, "reference/cli.md": cli_page,
    "reference/file-formats.md": file_formats_page, "reference/store.md": store_page,
    "reference/outputs.md": outputs_page, "reference/exit-statuses.md": exit_statuses_page,
    "gallery.md": gallery_page,
}


def write_reference(docs: Path) -> list[Path]:
    """Write every generated page under `docs`; the paths written."""
    from physswarm.core.files import write_atomic

    texts = {path: make() for path, make in PAGES.items()}  # every page made before any is written
    for path, text in texts.items():
        (docs / path).parent.mkdir(parents=True, exist_ok=True)
        write_atomic(docs / path, text)
    return [docs / path for path in texts]
