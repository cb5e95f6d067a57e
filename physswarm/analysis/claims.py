"""The claim battery: the paper's claims as data, the runs each needs, and the values it reads.

A claims file (``worlds/claims/paper.toml`` is the paper's; its header documents the format)
holds one ``[[claim]]`` per claim. Loading checks every entry and key once; a malformed entry
is a one-line `ClaimError` naming the claim and the key. A claim's samples become run keys
(`Claim.keys`), which the executor runs and the store keeps, so claims that need the same run
(the standard light case serves Fig. 7 and Tables 1-3) share it.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from physswarm.scenario import world as worlds
from physswarm.core.bundled import bundled
from physswarm.core.metrics import COLUMNS
from physswarm.batch.store import RunKey, Store

RELATIONS = {  # relation: (fewest samples, most samples)
    "less": (2, 2), "greater": (2, 2), "equivalent": (2, 99), "increasing": (3, 99),
    "decreasing": (3, 99), "above": (1, 1), "below": (1, 1), "rate_above": (1, 1),
}
#: Metrics computed from a run's summary, beside its fields and `column@step`.
DERIVED = {
    "reached_light": lambda s: s["steps_to_light"] is not None,
    "reached_as_one_group": lambda s: s["steps_to_light"] is not None and s["large_groups_final"] == 1,
    "splits": lambda s: s["large_groups_final"] >= 2,
}
_CLAIM_KEYS = {"id", "source", "text", "world", "set", "steps", "metric", "relation", "samples",
               "paper", "along", "than", "margin", "quick", "seeds", "quick_seeds", "min_seeds",
               "panel", "series"}
_DEFAULT_KEYS = {"seeds", "quick_seeds", "min_seeds", "steps"}


class ClaimError(ValueError):
    """A claims file that cannot be used (one line naming the claim and the key)."""


@dataclass(frozen=True)
class Sample:
    """One setting of a claim: its world (keys set) and the metric read from its runs."""

    world: worlds.World
    metric: str
    label: str


@dataclass(frozen=True)
class Claim:
    id: str
    source: str
    text: str
    relation: str
    samples: tuple[Sample, ...]
    steps: int | None  # None: each sample world's own
    seeds: int
    quick_seeds: int
    min_seeds: int
    quick: bool = False
    paper: tuple | None = None
    along: tuple | None = None
    than: float | None = None
    margin: float | None = None
    world_name: str = ""
    panel: int | None = None  # the report shows every sample's group at this step
    series: str | None = None  # the report plots this metrics column over time

    def seed_list(self, quick: bool = False, seeds: int | None = None) -> list[int]:
        return list(range(seeds if seeds is not None else
                          self.quick_seeds if quick else self.seeds))

    def keys(self, substrate: str, seeds: list[int]) -> list[list[RunKey]]:
        """Per sample, the run key of every seed."""
        return [[RunKey.of(s.world, substrate, seed, steps=self.steps) for seed in seeds]
                for s in self.samples]

    def values(self, store: Store, substrate: str, seeds: list[int]) -> list[list[float]]:
        """Per sample, the metric of every seed's stored run."""
        return [[metric_value(store.get(key), sample.metric) for key in keys]
                for sample, keys in zip(self.samples, self.keys(substrate, seeds))]


def metric_value(run, metric: str) -> float:
    """The value of `metric` in a stored run (see the claims file's header)."""
    summary = run.summary
    if metric in DERIVED:
        return float(DERIVED[metric](summary))
    if "@" in metric:
        column, _, at = metric.partition("@")
        rows = run.rows
        row = rows[-1] if at == "end" else next(
            (r for r in rows if r["step"] == int(at)), rows[-1])
        return float(row[column])
    if metric == "steps_to_light" and summary[metric] is None:
        return float(summary["steps_run"])  # not reached: it took all its steps
    return float(summary[metric])


def read(path: Path | str | None = None) -> tuple[str, str]:
    """(text, path) of a claims file or a bundled one by name (default: the paper's)."""
    shipped = bundled("claims")  # the paper's, and the program's behaviours one by one
    path = shipped[str(path or "paper")] if path is None or str(path) in shipped else Path(path)
    try:
        return path.read_text(), str(path)
    except (OSError, UnicodeDecodeError) as exc:
        raise ClaimError(f"claims file '{path}' cannot be read: "
                         f"{getattr(exc, 'strerror', None) or exc}") from None


def load(path: Path | str | None = None) -> list[Claim]:
    """The claims of a file (default: the paper's), every entry checked."""
    return loads(*read(path))


def loads(text: str, path: str = "claims") -> list[Claim]:
    """The claims of a claims file's text, every entry checked."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ClaimError(f"claims file '{path}' is not valid TOML: {exc}") from None
    defaults = data.get("defaults", {})
    for key in defaults:
        if key not in _DEFAULT_KEYS:
            raise ClaimError(f"claims file '{path}': unknown key '{key}' in [defaults]")
    entries = data.get("claim")
    if not isinstance(entries, list) or not entries:
        raise ClaimError(f"claims file '{path}' has no [[claim]] entries")
    claims = [_claim(entry, defaults, i) for i, entry in enumerate(entries)]
    ids = [c.id for c in claims]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise ClaimError(f"claim '{twice[0]}': the id is used twice")
    return claims


def _claim(entry: dict, defaults: dict, index: int) -> Claim:
    name = entry.get("id", f"#{index + 1}")

    def fail(key: str, problem: str):
        raise ClaimError(f"claim '{name}', key '{key}': {problem}")

    for key in entry:
        if key not in _CLAIM_KEYS:
            fail(key, "unknown key")
    for key in ("id", "source", "text", "world", "relation", "samples"):
        if key not in entry:
            fail(key, "missing")
    relation = entry["relation"]
    if relation not in RELATIONS:
        fail("relation", f"{relation!r} is not one of {', '.join(RELATIONS)}")
    samples = entry["samples"]
    fewest, most = RELATIONS[relation]
    if not isinstance(samples, list) or not all(isinstance(s, dict) for s in samples):
        fail("samples", "must be a list of tables of world keys")
    if not fewest <= len(samples) <= most:
        fail("samples", f"relation '{relation}' compares {fewest}"
                        f"{'' if fewest == most else f'..{most}'} samples, not {len(samples)}")

    def whole(key: str, minimum: int) -> int:
        value = entry.get(key, defaults.get(key))
        if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
            fail(key, f"must be a whole number >= {minimum}")
        return value

    def number(key: str, needed: bool):
        value = entry.get(key)
        if value is None:
            if needed:
                fail(key, f"relation '{relation}' needs it")
            return None
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            fail(key, "must be a number")
        return float(value)

    than = number("than", relation in ("above", "below", "rate_above"))
    margin = number("margin", relation == "equivalent")
    along = entry.get("along")
    if relation in ("increasing", "decreasing"):
        if not (isinstance(along, list) and len(along) == len(samples)
                and all(isinstance(v, (int, float)) for v in along)):
            fail("along", "must give one number per sample")
    paper = entry.get("paper")
    if paper is not None and not (isinstance(paper, list) and len(paper) == len(samples)):
        fail("paper", "must give one value per sample")
    base = entry.get("set", {})
    if not isinstance(base, dict):
        fail("set", "must be a table of world keys")
    steps = whole("steps", 1) if "steps" in entry or "steps" in defaults else None
    built = []
    for sample in samples:
        keys = {k: v for k, v in {**base, **sample}.items() if k != "metric"}
        metric = sample.get("metric", entry.get("metric"))
        if not isinstance(metric, str):
            fail("metric", "missing (give it for the claim or for each sample)")
        check_metric(metric, fail)
        try:
            world = worlds.load(entry["world"],
                                [f"{k}={worlds.toml_value(v)}" for k, v in keys.items()])
        except worlds.WorldError as exc:
            fail("samples" if sample else "world", str(exc))
        label = ", ".join(f"{k} = {v}" for k, v in sample.items() if k != "metric") or \
            (metric if "metric" in sample else entry["world"])
        built.append(Sample(world, metric, label))
    seeds, quick_seeds, min_seeds = whole("seeds", 1), whole("quick_seeds", 1), whole("min_seeds", 1)
    panel = entry.get("panel")
    if panel is not None and not (isinstance(panel, int) and
                                  0 <= panel <= min(steps or s.world.steps for s in built)):
        fail("panel", "must be a step the runs reach")
    series = entry.get("series")
    if series is not None and series not in COLUMNS:
        fail("series", f"{series!r} is not a metrics column ({', '.join(COLUMNS[1:])})")
    return Claim(id=name, source=str(entry["source"]), text=str(entry["text"]), relation=relation,
                 samples=tuple(built), steps=steps, seeds=seeds, quick_seeds=quick_seeds,
                 min_seeds=min_seeds, quick=bool(entry.get("quick", False)),
                 paper=None if paper is None else tuple(paper),
                 along=None if along is None else tuple(float(v) for v in along),
                 than=than, margin=margin, world_name=entry["world"], panel=panel,
                 series=series)


_SUMMARY_METRICS = {"steps_to_light", "steps_run", "shape_index_mean", "shape_raw_mean",
                    "active_final", "dormant_final", "groups_final", "large_groups_final",
                    "small_groups_final", "moves_per_step", "moves_started_per_step",
                    "potential_rho_final", "neighbours_final"}


def check_metric(metric: str, fail) -> None:
    """Call `fail("metric", problem)` unless `metric` names a value `metric_value` reads."""
    if "@" in metric:
        column, _, at = metric.partition("@")
        if column not in COLUMNS or not (at == "end" or at.isdigit()):
            fail("metric", f"{metric!r}: a metrics column ({', '.join(COLUMNS[1:])}) "
                           f"at a step, as shape_index@200 or active@end")
    elif metric not in _SUMMARY_METRICS and metric not in DERIVED:
        fail("metric", f"{metric!r} is not a summary field "
                       f"({', '.join(sorted(_SUMMARY_METRICS | set(DERIVED)))}) or column@step")

