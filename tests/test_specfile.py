"""The spec files (claims, regression suites, the twin's rows) share one loader: a value of the
wrong type anywhere is the same one-line error naming the file, the table and the key, and
exit status 2 through the command that reads the file, never a traceback."""

import re

import pytest

from physswarm.analysis import claims, suite, twin
from physswarm.cli.main import main
from physswarm.scenario import world as worlds

CLAIMS = """[[claim]]
id = "reaches"
source = "Fig. 7"
text = "the group reaches the light"
world = "light"
relation = "rate_above"
than = 0.2
seeds = 2
quick_seeds = 2
min_seeds = 1
metric = "reached_light"
samples = [{}]
"""
SUITE = """[[scenario]]
id = "small"
world = "aggregate"
steps = 10
metrics = [{ metric = "moves_per_step", worse = "lower" }]
"""
SUITE_DEFAULTS = "seeds = 2\nalpha = 0.05\ntolerance = 0.1\n"
ROWS = '[[row]]\nname = "a"\nworld = "light"\n'

#: Per kind of file: the file with no fault, the [defaults] it needs, how its loader is called
#: and the command line that reads it (FILE for its path).
KINDS = {
    "claims": (CLAIMS, "", claims.load, claims.ClaimError,
               ["validate", "--claims", "FILE", "--out", "report"]),
    "suite": (SUITE, SUITE_DEFAULTS, lambda path: suite.load(str(path)), suite.SuiteError,
              ["regress", "record", "--suite", "FILE", "--out", "baseline.json"]),
    "rows": (ROWS, "", twin.load, worlds.WorldError,
             ["twin", "--ablation", "--rows", "FILE", "--out", "twin"]),
}
#: (kind, table, key, a value of the wrong type): strings given lists, tables and numbers,
#: numbers and whole numbers given strings, booleans and fractions, booleans given strings,
#: tables and lists given strings.
WRONG = [
    *[("claims", "claim", key, value) for key in ("id", "source", "text", "world", "relation")
      for value in ('["a"]', "{ a = 1 }", "3")],
    ("claims", "claim", "metric", "7"), ("claims", "claim", "series", "true"),
    *[("claims", "claim", key, value) for key in ("seeds", "quick_seeds", "min_seeds", "steps")
      for value in ('"2"', "2.5", "true")],
    ("claims", "claim", "than", '"0.2"'), ("claims", "claim", "than", "false"),
    ("claims", "claim", "margin", '"0.1"'), ("claims", "claim", "quick", '"true"'),
    ("claims", "claim", "quick", "1"), ("claims", "claim", "panel", '"200"'),
    ("claims", "claim", "samples", '"p = 8"'), ("claims", "claim", "samples", '["p"]'),
    ("claims", "claim", "set", '"p = 8"'), ("claims", "claim", "paper", "557"),
    ("claims", "claim", "along", '"1, 2"'),
    ("claims", "defaults", "seeds", '"10"'), ("claims", "defaults", "steps", "true"),
    *[("suite", "scenario", key, value) for key in ("id", "world", "text")
      for value in ('["a"]', "{ a = 1 }", "3")],
    ("suite", "scenario", "steps", '"10"'), ("suite", "scenario", "steps", "true"),
    ("suite", "scenario", "steps", "1.5"), ("suite", "scenario", "set", '"R = 3"'),
    ("suite", "scenario", "substrates", '"lattice"'), ("suite", "scenario", "metrics", '"x"'),
    ("suite", "defaults", "seeds", '"2"'), ("suite", "defaults", "alpha", '"0.05"'),
    ("suite", "defaults", "alpha", "true"), ("suite", "defaults", "tolerance", '"0.1"'),
    ("suite", "defaults", "substrates", '"lattice"'),
    *[("rows", "row", key, value) for key in ("name", "world")
      for value in ('["a"]', "{ a = 1 }", "3")],
    ("rows", "row", "set", '"p = 0"'), ("rows", "row", "set", "[1]"),
    ("rows", "defaults", "seeds", '"10"'), ("rows", "defaults", "seeds", "true"),
    ("rows", "defaults", "steps_tolerance", '"0.1"'),
    ("rows", "defaults", "shape_tolerance", "false"), ("rows", "defaults", "ablation", '"a"'),
]


def _file(kind: str, table: str, key: str, value: str) -> str:
    entry, defaults = KINDS[kind][:2]
    lines = [line for line in entry.splitlines() if not line.startswith(f"{key} =")]
    if table == "defaults":
        defaults = "".join(line + "\n" for line in defaults.splitlines()
                           if not line.startswith(f"{key} =")) + f"{key} = {value}\n"
    else:
        lines.insert(1, f"{key} = {value}")
    return f"[defaults]\n{defaults}\n" + "\n".join(lines) + "\n"


@pytest.mark.parametrize("kind, table, key, value", WRONG)
def test_a_value_of_the_wrong_type_is_one_line_naming_the_file_table_and_key(
        kind, table, key, value, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / f"{kind}.toml"
    path.write_text(_file(kind, table, key, value))
    _, _, load, error, argv = KINDS[kind]
    with pytest.raises(error) as info:
        load(path)
    message = str(info.value)
    place = "[defaults]" if table == "defaults" else f"{table} '"
    assert message.startswith(f"{kind} file '{path}', {place}") and "\n" not in message
    assert re.search(f"key '{key}(\\[\\d+\\])?' = .*: must be", message), message
    assert main([str(path) if a == "FILE" else a for a in argv] + ["--store", "store"]) == 2
    err = capsys.readouterr().err
    assert err == f"physswarm: error: {message}\n"
    assert not (tmp_path / "store").exists()


@pytest.mark.parametrize("kind", KINDS)
def test_each_faultless_file_loads(kind, tmp_path):
    entry, defaults, load = KINDS[kind][:3]
    path = tmp_path / f"{kind}.toml"
    path.write_text(f"[defaults]\n{defaults}\n{entry}")
    load(path)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("text, problem", [
    ("colour = 1\n", "key 'colour': unknown table or key"),
    ("[defaults]\ncolour = 1\n", "[defaults], key 'colour': unknown key"),
    ("[defaults\n", "is not valid TOML"),
])
def test_the_file_level_rules_are_the_same_for_every_kind(kind, text, problem, tmp_path):
    path = tmp_path / f"{kind}.toml"
    path.write_text(text)
    _, _, load, error, _ = KINDS[kind]
    with pytest.raises(error, match=r"^" + kind) as info:
        load(path)
    assert problem in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("kind", KINDS)
def test_a_missing_file_is_one_line(kind, tmp_path):
    _, _, load, error, _ = KINDS[kind]
    with pytest.raises(error, match=f"{kind} file '.*' cannot be read") as info:
        load(tmp_path / "nope.toml")
    assert "\n" not in str(info.value)


# --- nonsense of the right type: refused by the loader before anything runs ---------------

def _edited(kind: str, edits: dict, defaults: dict | None = None) -> str:
    """The faultless file of `kind` with the entry's keys in `edits` set (None: removed)
    and its [defaults] keys in `defaults` set."""
    entry, base = KINDS[kind][:2]
    lines = [line for line in entry.splitlines() if line.split(" =")[0] not in edits]
    lines[1:1] = [f"{key} = {value}" for key, value in edits.items() if value is not None]
    table = dict(line.split(" = ", 1) for line in base.splitlines())
    table.update(defaults or {})
    head = "".join(f"{key} = {value}\n" for key, value in table.items())
    return f"[defaults]\n{head}\n" + "\n".join(lines) + "\n"


TWO = "[{}, { p = 4 }]"
#: (kind, entry edits, [defaults] edits, the key the error names): values of the right type
#: that mean nothing (NaN, infinity, a threshold or margin out of its sense, a relation
#: given keys it does not read, a seed count or a run length no one could mean, a name that
#: cannot be part of a file name, a tolerance that makes a regression impossible).
NONSENSE = [
    *[("claims", {"than": value}, {}, "than") for value in ("nan", "inf", "-inf", "1.5", "-0.1")],
    *[("claims", {"relation": '"equivalent"', "than": None, "metric": '"steps_to_light"',
                  "samples": TWO, "margin": value}, {}, "margin")
      for value in ("-0.1", "0", "nan", "inf")],
    ("claims", {"metric": '"steps_to_light"'}, {}, "metric"),  # a rate of a number
    ("claims", {"margin": "0.1"}, {}, "margin"),  # not read by rate_above
    ("claims", {"relation": '"less"', "samples": TWO, "metric": '"steps_to_light"'}, {}, "than"),
    ("claims", {"along": "[1]"}, {}, "along"),
    ("claims", {"relation": '"increasing"', "than": None, "metric": '"steps_to_light"',
                "samples": "[{}, { p = 4 }, { p = 8 }]", "along": "[nan, 1, 2]"}, {}, "along"),
    *[("claims", {"id": value}, {}, "id") for value in ('"a/b"', '"../up"', '""', '" "',
                                                         '".hidden"', '"a\\\\b"')],
    *[("claims", {"paper": value}, {}, "paper") for value in ("[{ a = 1 }]", '["x"]', "[true]",
                                                               "[nan]")],
    ("claims", {"seeds": "1000000000"}, {}, "seeds"),
    ("claims", {}, {"seeds": "100000000"}, "seeds"),
    ("claims", {"steps": "100000000"}, {}, "steps"),
    ("claims", {"series": '"step"'}, {}, "series"),
    ("claims", {"samples": "[{ metric = 3 }]"}, {}, "metric"),
    *[("suite", {"metrics": f'[{{ metric = "{metric}", worse = "{worse}", tolerance = {value} }}]'},
       {}, "tolerance") for metric, worse, value in [
        ("moves_per_step", "lower", "nan"), ("moves_per_step", "higher", "inf"),
        ("reached_light", "lower", "1.5"), ("reached_light", "higher", "1"),
        ("moves_per_step", "lower", "1")]],
    ("suite", {}, {"tolerance": "inf"}, "tolerance"),
    ("suite", {}, {"seeds": "1000000000"}, "seeds"),
    ("suite", {"steps": "100000000"}, {}, "steps"),
    ("suite", {"id": '""'}, {}, "id"),
    ("suite", {"metrics": '[{ metric = "moves_per_step", worse = ["lower"] }]'}, {}, "worse"),
    ("suite", {"metrics": '[{ metric = "moves_per_step", worse = "lower", tolerance = "0.1" }]'},
     {}, "tolerance"),
    ("rows", {}, {"seeds": "1000000000"}, "seeds"),
    ("rows", {}, {"steps_tolerance": "inf"}, "steps_tolerance"),
    ("rows", {"name": '""'}, {}, "name"),
    ("rows", {}, {"ablation": '["a", "a"]'}, "ablation"),
]


@pytest.mark.parametrize("kind, edits, defaults, key", NONSENSE)
def test_nonsense_is_one_line_naming_the_file_entry_and_key_before_anything_runs(
        kind, edits, defaults, key, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / f"{kind}.toml"
    path.write_text(_edited(kind, edits, defaults))
    _, _, load, error, argv = KINDS[kind]
    with pytest.raises(error) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(f"{kind} file '{path}', ") and "\n" not in message
    assert re.search(rf"key '{key}(\[\d+\])?'", message), message
    assert main([str(path) if a == "FILE" else a for a in argv] + ["--store", "store"]) == 2
    assert capsys.readouterr().err == f"physswarm: error: {message}\n"
    assert not (tmp_path / "store").exists()


def test_a_claim_given_seeds_nowhere_says_they_are_missing(tmp_path):
    path = tmp_path / "claims.toml"
    path.write_text(_edited("claims", {"seeds": None}))
    with pytest.raises(claims.ClaimError, match="key 'seeds': missing"):
        claims.load(path)


def test_a_quick_battery_without_a_quick_claim_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "claims.toml").write_text(CLAIMS)
    assert main(["validate", "--claims", "claims.toml", "--quick", "--out", "report",
                 "--store", "store"]) == 2
    assert "no claim of 'claims.toml' is quick" in capsys.readouterr().err
    assert not (tmp_path / "store").exists()
