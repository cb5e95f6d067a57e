"""No function or method in physswarm/ or controllers/ is longer than MAX_LINES, counted from
its ``def`` to its last line (docstring and comments included), except those in ALLOWED."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("physswarm", "controllers")
MAX_LINES = 60

#: "path::qualified name" of the functions that may stay longer for now, each with why.
ALLOWED: set[str] = set()


def function_lengths() -> dict[str, int]:
    """"path::qualified name" -> lines, of every function and method in PACKAGES."""
    lengths = {}

    def visit(node: ast.AST, path: str, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                name = f"{prefix}{child.name}"
                lengths[f"{path}::{name}"] = child.end_lineno - child.lineno + 1
                visit(child, path, f"{name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, path, f"{prefix}{child.name}.")
            else:
                visit(child, path, prefix)

    for package in PACKAGES:
        for file in sorted((ROOT / package).rglob("*.py")):
            path = file.relative_to(ROOT).as_posix()
            visit(ast.parse(file.read_text(encoding="utf-8"), path), path, "")
    return lengths


def test_no_function_is_longer_than_the_limit():
    lengths = function_lengths()
    long = {name: n for name, n in lengths.items() if n > MAX_LINES and name not in ALLOWED}
    assert not long, (f"longer than {MAX_LINES} lines (split them, or add them to ALLOWED "
                      f"with a comment saying why): {long}")


def test_every_allowed_function_is_still_there_and_still_long():
    lengths = function_lengths()
    stale = sorted(name for name in ALLOWED if lengths.get(name, 0) <= MAX_LINES)
    assert not stale, f"gone or now short enough, remove them from ALLOWED: {stale}"
