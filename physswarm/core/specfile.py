"""One loader for the files physswarm reads: claims files, regression suites, the twin's rows
(TOML), regression baselines and a store's battery record (JSON), and world files.

A `SpecFile` reads and parses a file of one kind and checks its tables against a schema of
`Field`s, by the same rules for every kind: an unknown key, a missing required key or a value
of the wrong type (a string where a number is expected, a boolean given as a string, NaN or
infinity, a list item or a nested table's key of the wrong type, ...) is a one-line error
naming the file, the entry and the key, the offending value, and what is expected. What a
loader checks beyond that (a relation's sample count, a world that loads) it reports through
the same `SpecFile.fail`, before anything runs.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, NoReturn

#: The most seeds a file may ask for per sample or scenario: a bound no one means to pass
#: (each seed is a run), below what would exhaust memory while the runs are planned.
MOST_SEEDS = 10_000
#: Seeds are 32-bit: the published program's generator keeps only the low 32 bits of one.
LARGEST_SEED = 2**32 - 1


@dataclass(frozen=True)
class Field:
    """One key of a spec table: the types its value may have, what the value must be (the
    error's words after "must be"), whether every table gives it, a further check, and for a
    list its `items`' field, for a table its keys' `table` schema or its free keys' `values`
    field. A number is never NaN or infinite."""

    types: tuple[type, ...]
    must: str
    required: bool = False
    check: Callable[[Any], bool] | None = None
    items: "Field | None" = None
    table: "dict[str, Field] | None" = None
    values: "Field | None" = None
    named_by: str = "id"  # the key that names a list's table items in errors

    def accepts(self, value) -> bool:
        # TOML's true and false are Python ints too: never a number unless asked for
        if isinstance(value, bool) and bool not in self.types:
            return False
        if isinstance(value, float) and not math.isfinite(value):
            return False
        return isinstance(value, self.types) and (self.check is None or self.check(value))


def string(required: bool = False) -> Field:
    return Field((str,), "a string", required)


def name(required: bool = False) -> Field:
    """An entry's id or name: text that can be part of a file name (the report's figures)."""
    return Field((str,), "a name: not empty, no '/', '\\' or control characters, not "
                         "starting with '.'", required,
                 lambda v: bool(v.strip()) and not v.startswith(".")
                 and not any(c in "/\\" or ord(c) < 32 for c in v))


def flag(required: bool = False) -> Field:
    return Field((bool,), "true or false", required)


def whole(minimum: int, required: bool = False, most: int | None = None) -> Field:
    if most is None:
        return Field((int,), f"a whole number >= {minimum}", required, lambda v: v >= minimum)
    return Field((int,), f"a whole number {minimum}..{most}", required,
                 lambda v: minimum <= v <= most)


def seeds(minimum: int = 1, required: bool = False) -> Field:
    """A count of seeds."""
    return whole(minimum, required, MOST_SEEDS)


def number(minimum: float | None = None, required: bool = False, above: bool = False,
           below: float | None = None) -> Field:
    """A finite number, at least `minimum` (more than it, if `above`), less than `below`."""
    words = ["a number"]
    if minimum is not None:
        words.append(f"{'>' if above else '>='} {minimum:g}")
    if below is not None:
        words.append(f"{'and ' if minimum is not None else ''}< {below:g}")
    return Field((int, float), " ".join(words), required,
                 lambda v: (minimum is None or (v > minimum if above else v >= minimum))
                 and (below is None or v < below))


def listing(items: Field, must: str, required: bool = False, empty: bool = True,
            distinct: bool = False, named_by: str = "id") -> Field:
    """A list whose every item is `items` (tables named by their `named_by` key in errors)."""
    return Field((list,), must, required,
                 lambda v: (empty or bool(v)) and (not distinct or len(set(map(repr, v)))
                                                   == len(v)), items=items, named_by=named_by)


def table(schema: dict[str, Field], must: str, required: bool = False) -> Field:
    """A table of the keys `schema` declares."""
    return Field((dict,), must, required, table=schema)


def mapping(values: Field, must: str, required: bool = False) -> Field:
    """A table of any keys, each with a value `values` accepts."""
    return Field((dict,), must, required, values=values)


def key_field(key, required: bool = False) -> Field:
    """The field of a value checked as world key `key` (a `physswarm.core.keys.Key`) is."""
    kinds = key.kind if isinstance(key.kind, tuple) else (key.kind,)
    return Field(kinds, key.allowed, required, key.check)


def world_keys() -> Field:
    return Field((dict,), "a table of world keys")


def shown(value) -> str:
    """A value as an error shows it: short."""
    text = json.dumps(value) if isinstance(value, (list, dict)) else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def entry_name(entry, key: str, index: int) -> str:
    """What errors call the `index`th entry: its `key` (its id or name) if that is a string."""
    found = entry.get(key) if isinstance(entry, dict) else None
    return found if isinstance(found, str) else f"#{index + 1}"


_UNSHOWN = object()  # `SpecFile.fail` shows no value


class SpecFile:
    """A file of one `kind` ("claims", "suite", "rows", "baseline", "battery", "world") shown
    as `shown` in its errors, which are `error`s (each loader's own exception), written in
    `syntax` (TOML or JSON)."""

    def __init__(self, kind: str, shown: str, error: type[Exception], syntax: str = "TOML"):
        self.kind, self.shown, self.error, self.syntax = kind, shown, error, syntax

    def fail(self, where: str, key: str | None, problem: str, value=_UNSHOWN) -> NoReturn:
        """Raise the one-line error: this file, then `where` ("[defaults]", "claim 'x'") and
        `key` (with its `value`) when given, then the problem."""
        shown_value = "" if value is _UNSHOWN else f" = {shown(value)}"
        place = [f"{self.kind} file '{self.shown}'", where,
                 f"key '{key}'{shown_value}" if key else shown_value.lstrip()]
        raise self.error(f"{', '.join(p for p in place if p)}: {problem}")

    def read(self, path: Path, hint: str = "") -> str:
        """The text of the file at `path`; the error says why it cannot be read (and `hint`)."""
        try:
            return Path(path).read_text()
        except UnicodeDecodeError:
            raise self.error(f"{self.kind} file '{self.shown}' is not a {self.syntax} text file "
                             f"(not UTF-8)") from None
        except OSError as exc:
            raise self.error(f"{self.kind} file '{self.shown}' cannot be read: "
                             f"{getattr(exc, 'strerror', None) or exc}{hint}") from None

    def toml(self, text: str) -> dict:
        """The parsed TOML of the file's text."""
        try:
            return tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise self.error(f"{self.kind} file '{self.shown}' is not valid TOML: {exc}") from None

    def json(self, text: str, schema: dict[str, Field], what: str,
             recognise: Callable[[dict], bool] = lambda data: True) -> dict:
        """The parsed JSON of the file's text, a table checked against `schema`; a file that
        is not a table, or that `recognise` does not take for one of its kind, is not `what`."""
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise self.error(f"{self.kind} file '{self.shown}' is not JSON: {exc}") from None
        if not isinstance(data, dict) or not recognise(data):
            raise self.error(f"{self.kind} file '{self.shown}' is not {what}")
        self.check(data, schema, "")
        return data

    def parse(self, text: str, defaults: dict[str, Field], entry: str) -> tuple[dict, list]:
        """(the [defaults] table, the [[`entry`]] tables) of the file's text, [defaults] checked
        against its schema; nothing else may be at the top of the file."""
        data = self.toml(text)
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
        accepts (nested lists and tables too), and which gives every required key."""
        if not isinstance(table, dict):
            self.fail(where, None, "must be a table", table)
        for key, value in table.items():
            if key not in schema:
                self.fail(where, key, "unknown key")
            self.value(value, schema[key], where, key)
        for key, field in schema.items():
            if field.required and key not in table:
                self.fail(where, key, f"missing (must be {field.must})")

    def value(self, value, field: Field, where: str, key: str) -> None:
        """Fail unless `field` accepts `value` (the value of `key` in `where`), items and
        nested tables included: a list's tables are entries named by their `named_by` key
        (``scenarios 'light'``), its other items by their place (``key 'seeds[2]'``), a free
        table's values by their key (``key 'values.steps_to_light'``)."""
        if not field.accepts(value):
            self.fail(where, key, f"must be {field.must}", value)
        inner = f"{where}, {key}" if where else key
        if field.table is not None:
            self.check(value, field.table, inner)
        inside = field.items or field.values
        if inside is None:
            return
        if field.values is not None:
            items = [(name_, f"{key}.{name_}", item) for name_, item in value.items()]
        else:
            items = [(entry_name(item, field.named_by, i), f"{key}[{i + 1}]", item)
                     for i, item in enumerate(value)]
        for label, path, item in items:
            if inside.table is not None:
                self.check(item, inside.table, f"{inner} '{label}'")
            else:
                self.value(item, inside, where, path)
