"""Regression suites: the scenarios a controller is checked on, as data.

A suite file (``worlds/regress/quick.toml`` and ``full.toml`` ship with physswarm; the quick
one's header documents the format) holds one ``[[scenario]]`` per scenario: a world with some
keys set, run for at most `steps` control steps on some substrates, and the metrics read from
each run, each with the direction that is worse and a tolerance. Loading checks every entry
and key once (`physswarm.core.specfile`); a malformed entry is a one-line `SuiteError` naming
the file, the scenario and the key.
A scenario's runs are run keys (`Scenario.keys`), run by the executor into the run store.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import NoReturn

from physswarm.core import specfile
from physswarm.core.bundled import bundled
from physswarm.scenario import world as worlds
from physswarm.analysis.claims import DERIVED, SIGNED, check_metric
from physswarm.runner.run import SUBSTRATES
from physswarm.batch.store import RunKey

#: The suites shipped with physswarm, by name.
BUNDLED_SUITES = ("quick", "full")
WORSE = ("higher", "lower")
_SUBSTRATES = specfile.Field(
    (list,), f"a list of distinct substrates ({', '.join(SUBSTRATES)})",
    check=lambda v: bool(v) and all(s in SUBSTRATES for s in v) and len(set(v)) == len(v))
_DEFAULT_FIELDS = {
    "seeds": specfile.seeds(2, required=True),
    "alpha": specfile.Field((int, float), "a number between 0 and 1", required=True,
                            check=lambda v: 0 < v < 1),
    "tolerance": specfile.number(0), "substrates": _SUBSTRATES,
}
_METRIC_FIELDS = {
    "metric": specfile.string(required=True),
    "worse": specfile.Field((str,), f"one of {', '.join(WORSE)}", True, lambda v: v in WORSE),
    "tolerance": specfile.number(0),
}
_SCENARIO_FIELDS = {
    "id": specfile.name(required=True), "text": specfile.string(),
    "world": specfile.string(required=True), "set": specfile.world_keys(),
    "steps": specfile.key_field(worlds.RUN_KEYS["steps"], required=True),
    "substrates": _SUBSTRATES,
    "metrics": specfile.listing(specfile.table(_METRIC_FIELDS, "a table"),
                                "a list of tables { metric, worse, tolerance }",
                                required=True, empty=False, named_by="metric"),
}
#: The tables of a suite file and their keys (the reference lists them from here).
SCHEMA = {"[defaults]": _DEFAULT_FIELDS, "[[scenario]]": _SCENARIO_FIELDS}


class SuiteError(ValueError):
    """A suite file that cannot be used (one line naming the file, the scenario and the key)."""


@dataclass(frozen=True)
class Metric:
    """A value read from each run (`physswarm.analysis.claims.metric_value`), the direction in which
    a change is a regression, and the change below which it is not one."""

    name: str
    worse: str  # "higher" or "lower"
    tolerance: float

    @property
    def yes_no(self) -> bool:
        """Compared by the share of runs where it holds, not by its median."""
        return self.name in DERIVED


@dataclass(frozen=True)
class Scenario:
    id: str
    text: str
    world_name: str
    set_keys: dict
    steps: int
    substrates: tuple[str, ...]
    metrics: tuple[Metric, ...]

    def world(self, controller: str | None = None) -> worlds.World:
        """The scenario's world, run by `controller` (default: the world's own)."""
        chosen = {} if controller is None else {"controller": controller}
        return worlds.load(self.world_name, file_keys={**self.set_keys, **chosen})

    def params(self, controller: str | None = None) -> dict:
        """The resolved world keys its runs use (with the scenario's steps)."""
        return {**self.world(controller).params, "steps": self.steps}

    def keys(self, controller: str | None, substrate: str, seeds: list[int]) -> list[RunKey]:
        world = self.world(controller)
        return [RunKey.of(world, substrate, seed, steps=self.steps) for seed in seeds]


@dataclass(frozen=True)
class Suite:
    name: str
    path: str
    text: str
    seeds: int
    alpha: float
    scenarios: tuple[Scenario, ...]


def read(name_or_path: str) -> tuple[str, str, str]:
    """(name, path, text) of a bundled suite (``quick``, ``full``) or a suite file."""
    if name_or_path in BUNDLED_SUITES:
        path = bundled("regress")[name_or_path]
        shown = f"worlds/regress/{name_or_path}.toml"  # the same on every machine
    else:
        path, shown = Path(name_or_path), name_or_path
    hint = f" (bundled suites: {', '.join(BUNDLED_SUITES)})" if "/" not in name_or_path else ""
    return path.stem, str(shown), _spec(str(path)).read(path, hint)


def load(name_or_path: str) -> Suite:
    return loads(*read(name_or_path))


def loads(name: str, path: str, text: str) -> Suite:
    """The suite in a suite file's text, every entry checked (and every world loaded)."""
    spec = _spec(path)
    defaults, entries = spec.parse(text, _DEFAULT_FIELDS, "scenario")
    scenarios = tuple(_scenario(spec, entry, defaults, i) for i, entry in enumerate(entries))
    ids = [s.id for s in scenarios]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        spec.fail(f"scenario '{twice[0]}'", None, "the id is used twice")
    return Suite(name, path, text, defaults["seeds"], float(defaults["alpha"]), scenarios)


def _spec(path: str) -> specfile.SpecFile:
    return specfile.SpecFile("suite", path, SuiteError)


def _scenario(spec: specfile.SpecFile, entry, defaults: dict, index: int) -> Scenario:
    name = specfile.entry_name(entry, "id", index)

    def fail(key: str, problem: str) -> NoReturn:
        spec.fail(f"scenario '{name}'", key, problem)

    spec.check(entry, _SCENARIO_FIELDS, f"scenario '{name}'")
    set_keys = entry.get("set", {})
    substrates = entry.get("substrates", defaults.get("substrates", list(SUBSTRATES)))
    scenario = Scenario(id=name, text=entry.get("text", ""), world_name=entry["world"],
                        set_keys=set_keys, steps=entry["steps"], substrates=tuple(substrates),
                        metrics=tuple(_metric(spec, f"scenario '{name}'", m, defaults,
                                              entry["steps"])
                                      for m in entry["metrics"]))
    names = [m.name for m in scenario.metrics]
    if len(set(names)) != len(names):
        fail("metrics", "a metric is listed twice")
    try:
        scenario.world()
    except worlds.WorldError as exc:
        fail("set" if set_keys else "world", str(exc))
    return scenario


def _metric(spec: specfile.SpecFile, where: str, entry: dict, defaults: dict, steps: int
            ) -> Metric:
    """One metric of the scenario at `where` (its table checked by the loader): a value
    `metric_value` reads from runs of `steps` steps, and a tolerance a change can exceed on
    the worse side."""
    metric = entry["metric"]
    inner = f"{where}, metrics '{metric}'"
    check_metric(metric, lambda key, problem: spec.fail(inner, key, problem), steps)
    tolerance = entry.get("tolerance", defaults.get("tolerance"))
    if tolerance is None:
        spec.fail(inner, "tolerance", "missing (give it for the metric or in [defaults])")
    # a share moves by at most 1, and a median that cannot be negative falls by at most all
    # of it: a tolerance of that much would make a regression impossible
    bounded = metric in DERIVED or (entry["worse"] == "lower" and metric not in SIGNED)
    if bounded and tolerance >= 1:
        what = ("a share of runs changes" if metric in DERIVED
                else "the median of a metric that cannot be negative falls")
        spec.fail(inner, "tolerance", f"must be below 1 ({what} by at most 1, so no change "
                                      f"would be a regression)", tolerance)
    return Metric(metric, entry["worse"], float(tolerance))
