"""One loader for the TOML spec files (claims files, regression suites, the twin's rows).

A `SpecFile` reads and parses a file of one kind and checks its ``[defaults]`` table and each
of its ``[[entry]]`` tables against a schema of `Field`s, by the same rules for every kind: an
unknown key, a missing required key or a value of the wrong type (a string where a number is
expected, a boolean given as a string, ...) is a one-line error naming the file, the table and
the key. What a loader checks beyond that (a relation's sample count, a world that loads) it
reports through the same `SpecFile.fail`.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, NoReturn


@dataclass(frozen=True)
class Field:
    """One key of a spec table: the TOML types its value may have, what the value must be (the
    error's words after "must be"), whether every table gives it, and a further check."""

    types: tuple[type, ...]
    must: str
    required: bool = False
    check: Callable[[Any], bool] | None = None

    def accepts(self, value) -> bool:
        # TOML's true and false are Python ints too: never a number unless asked for
        if isinstance(value, bool) and bool not in self.types:
            return False
        return isinstance(value, self.types) and (self.check is None or self.check(value))


def string(required: bool = False) -> Field:
    return Field((str,), "a string", required)


def flag() -> Field:
    return Field((bool,), "true or false")


def whole(minimum: int, required: bool = False) -> Field:
    return Field((int,), f"a whole number >= {minimum}", required, lambda v: v >= minimum)


def number(minimum: float | None = None) -> Field:
    if minimum is None:
        return Field((int, float), "a number")
    return Field((int, float), f"a number >= {minimum:g}", check=lambda v: v >= minimum)


def world_keys() -> Field:
    return Field((dict,), "a table of world keys")


class SpecFile:
    """A spec file of one `kind` ("claims", "suite", "rows") shown as `shown` in its errors,
    which are `error`s (each loader's own exception)."""

    def __init__(self, kind: str, shown: str, error: type[Exception]):
        self.kind, self.shown, self.error = kind, shown, error

    def fail(self, where: str, key: str | None, problem: str) -> NoReturn:
        """Raise the one-line error: this file, then `where` ("[defaults]", "claim 'x'") and
        `key` when given, then the problem."""
        place = [f"{self.kind} file '{self.shown}'", where, f"key '{key}'" if key else ""]
        raise self.error(f"{', '.join(p for p in place if p)}: {problem}")

    def read(self, path: Path, hint: str = "") -> str:
        """The text of the file at `path`; the error says why it cannot be read (and `hint`)."""
        try:
            return Path(path).read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise self.error(f"{self.kind} file '{self.shown}' cannot be read: "
                             f"{getattr(exc, 'strerror', None) or exc}{hint}") from None

    def parse(self, text: str, defaults: dict[str, Field], entry: str) -> tuple[dict, list]:
        """(the [defaults] table, the [[`entry`]] tables) of the file's text, [defaults] checked
        against its schema; nothing else may be at the top of the file."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise self.error(f"{self.kind} file '{self.shown}' is not valid TOML: {exc}") from None
        for key in data:
            if key not in ("defaults", entry):
                self.fail("", key, "unknown table or key")
        table = data.get("defaults", {})
        self.check(table, defaults, "[defaults]")
        entries = data.get(entry)
        if not isinstance(entries, list) or not entries:
            raise self.error(f"{self.kind} file '{self.shown}' has no [[{entry}]] entries")
        return table, entries

    def check(self, table, schema: dict[str, Field], where: str) -> None:
        """Fail unless `table` is a table whose every key is in `schema` with a value it
        accepts, and which gives every required key."""
        if not isinstance(table, dict):
            self.fail(where, None, "must be a table")
        for key, value in table.items():
            if key not in schema:
                self.fail(where, key, "unknown key")
            if not schema[key].accepts(value):
                self.fail(where, key, f"must be {schema[key].must}")
        for key, field in schema.items():
            if field.required and key not in table:
                self.fail(where, key, "missing")


def entry_name(entry, key: str, index: int) -> str:
    """What errors call the `index`th entry: its `key` (its id or name) if that is a string."""
    name = entry.get(key) if isinstance(entry, dict) else None
    return name if isinstance(name, str) else f"#{index + 1}"
