"""The claim battery: the paper's claims as data, the runs each needs, and the values it reads.

A claims file (``worlds/claims/paper.toml`` is the paper's; its header documents the format)
holds one ``[[claim]]`` per claim. Loading checks every entry and key once (with
`physswarm.core.specfile`); a malformed entry is a one-line `ClaimError` naming the file, the
claim and the key. A claim's samples become run keys (`Claim.keys`), which the executor runs
and the store keeps, so claims that need the same run (the standard light case serves Fig. 7
and Tables 1-3) share it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from physswarm.scenario import world as worlds
from physswarm.core import specfile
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
_DEFAULT_FIELDS = {**{key: specfile.seeds() for key in ("seeds", "quick_seeds", "min_seeds")},
                   "steps": specfile.key_field(worlds.RUN_KEYS["steps"])}
_CLAIM_FIELDS = {
    **_DEFAULT_FIELDS, "id": specfile.name(required=True),
    **{key: specfile.string(required=True) for key in ("source", "text", "world", "relation")},
    "samples": specfile.listing(specfile.world_keys(), "a list of tables of world keys",
                                required=True),
    "set": specfile.world_keys(), "metric": specfile.string(), "series": specfile.string(),
    "paper": specfile.listing(specfile.number(), "a list of one number per sample"),
    "along": specfile.listing(specfile.number(), "a list of one number per sample"),
    "than": specfile.number(), "margin": specfile.number(0, above=True),
    "quick": specfile.flag(),
    "panel": specfile.Field((int,), "a step the runs reach", check=lambda v: v >= 0),
}
#: The tables of a claims file and their keys (the reference lists them from here).
SCHEMA = {"[defaults]": _DEFAULT_FIELDS, "[[claim]]": _CLAIM_FIELDS}
#: The keys only some relations read: given to another, a claim means something it does not.
_READ_BY = {"than": ("above", "below", "rate_above"), "margin": ("equivalent",),
            "along": ("increasing", "decreasing")}


class ClaimError(ValueError):
    """A claims file that cannot be used (one line naming the file, the claim and the key)."""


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
    """The value of `metric` in a stored run, whole (see the claims file's header). A column
    at a step past the run's last is its last row only where the run stopped at the light
    before that step (the group as it reached the light); past the steps a run has otherwise
    is a `ClaimError` (loading refuses such a metric: a step beyond a claim's steps)."""
    summary = run.summary
    if metric in DERIVED:
        return float(DERIVED[metric](summary))
    if "@" in metric:
        column, _, at = metric.partition("@")
        rows = run.rows
        if at == "end" or (int(at) > rows[-1]["step"] and _stopped_at_light(run)):
            return float(rows[-1][column])
        row = next((r for r in rows if r["step"] == int(at)), None)
        if row is None:
            raise ClaimError(f"metric '{metric}': step {at} is beyond the {summary['steps_run']} "
                             f"steps of run {run.key.digest} ({run.key.world}, "
                             f"{run.key.substrate}, seed {run.key.seed})")
        return float(row[column])
    if metric == "steps_to_light" and summary[metric] is None:
        return float(summary["steps_run"])  # not reached: it took all its steps
    return float(summary[metric])


def _stopped_at_light(run) -> bool:
    """Did the run end at the light, before its steps were done?"""
    return bool(run.key.params["stop_at_light"] and run.summary["steps_to_light"] is not None)


def read(path: Path | str | None = None) -> tuple[str, str]:
    """(text, path) of a claims file or a bundled one by name (default: the paper's)."""
    shipped = bundled("claims")  # the paper's, and the program's behaviours one by one
    path = shipped[str(path or "paper")] if path is None or str(path) in shipped else Path(path)
    return _spec(str(path)).read(path), str(path)


def load(path: Path | str | None = None, controller: str | None = None) -> list[Claim]:
    """The claims of a file (default: the paper's), every entry checked."""
    return loads(*read(path), controller=controller)


def loads(text: str, path: str = "claims", controller: str | None = None) -> list[Claim]:
    """The claims of a claims file's text, every entry checked; with `controller`, every
    sample's world runs it (world key ``controller``; a claim that sets it itself is an
    error, as the battery would no longer measure what the claim says)."""
    spec = _spec(path)
    defaults, entries = spec.parse(text, _DEFAULT_FIELDS, "claim")
    claims = [_claim(spec, entry, defaults, i, controller) for i, entry in enumerate(entries)]
    ids = [c.id for c in claims]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        spec.fail(f"claim '{twice[0]}'", None, "the id is used twice")
    return claims


def _spec(path: str) -> specfile.SpecFile:
    return specfile.SpecFile("claims", path, ClaimError)


def _claim(spec: specfile.SpecFile, entry, defaults: dict, index: int,
           controller: str | None = None) -> Claim:
    name = specfile.entry_name(entry, "id", index)
    where = f"claim '{name}'"

    def fail(key: str, problem: str):
        spec.fail(where, key, problem)

    def given(key: str):
        value = entry.get(key, defaults.get(key))
        if value is None:
            fail(key, "missing (give it for the claim or in [defaults])")
        return value

    spec.check(entry, _CLAIM_FIELDS, where)
    relation = entry["relation"]
    _check_relation(entry, fail)
    base = entry.get("set", {})
    steps = given("steps") if "steps" in entry or "steps" in defaults else None
    built = [_sample(entry, sample, base, steps, fail, controller)
             for sample in entry["samples"]]
    if relation == "rate_above" and any(s.metric not in DERIVED for s in built):
        fail("metric", f"relation 'rate_above' counts the seeds where a yes/no metric holds "
                       f"({', '.join(DERIVED)}), not {built[0].metric!r}")
    seeds, quick_seeds, min_seeds = given("seeds"), given("quick_seeds"), given("min_seeds")
    panel = entry.get("panel")
    if panel is not None and panel > min(steps or s.world.steps for s in built):
        fail("panel", "must be a step the runs reach")
    series = entry.get("series")
    if series is not None and series not in COLUMNS[1:]:
        fail("series", f"{series!r} is not a metrics column ({', '.join(COLUMNS[1:])})")
    paper, along = entry.get("paper"), entry.get("along")
    return Claim(id=name, source=entry["source"], text=entry["text"], relation=relation,
                 samples=tuple(built), steps=steps, seeds=seeds, quick_seeds=quick_seeds,
                 min_seeds=min_seeds, quick=entry.get("quick", False),
                 paper=None if paper is None else tuple(paper),
                 along=None if along is None else tuple(float(v) for v in along),
                 than=None if "than" not in entry else float(entry["than"]),
                 margin=None if "margin" not in entry else float(entry["margin"]),
                 world_name=entry["world"], panel=panel, series=series)


def _check_relation(entry: dict, fail) -> None:
    """The claim's relation is known, compares as many samples as it has, and is given the
    keys it reads (`than`, `margin`, `along`) and no others; `along` and `paper` give one
    number per sample; a success rate is compared with a share."""
    relation, samples = entry["relation"], entry["samples"]
    if relation not in RELATIONS:
        fail("relation", f"{relation!r} is not one of {', '.join(RELATIONS)}")
    fewest, most = RELATIONS[relation]
    if not fewest <= len(samples) <= most:
        fail("samples", f"relation '{relation}' compares {fewest}"
                        f"{'' if fewest == most else f'..{most}'} samples, not {len(samples)}")
    for key, readers in _READ_BY.items():
        if (key in entry) != (relation in readers):
            fail(key, f"relation '{relation}' needs it" if relation in readers else
                 f"relation '{relation}' does not read it (only {', '.join(readers)} do)")
    for key in ("along", "paper"):
        if key in entry and len(entry[key]) != len(samples):
            fail(key, f"must give one number per sample ({len(samples)})")
    if relation == "rate_above" and not 0 <= entry["than"] < 1:
        fail("than", f"{entry['than']:g} must be a share, 0 <= than < 1 (of the seeds "
                     f"where the metric holds)")


def _sample(entry: dict, sample: dict, base: dict, steps: int | None, fail,
            controller: str | None = None) -> Sample:
    """One sample of a claim: its world (the claim's, with the claim's `base` keys and the
    sample's own, and `controller` if given) and its metric, read within the runs' `steps`
    (None: the world's)."""
    keys = {k: v for k, v in {**base, **sample}.items() if k != "metric"}
    if controller is not None:
        if "controller" in keys:
            fail("samples" if "controller" in sample else "set",
                 f"sets the controller ({keys['controller']!r}) itself: run this claims file "
                 f"without --controller")
        keys["controller"] = controller
    metric = sample.get("metric", entry.get("metric"))
    if not isinstance(metric, str):
        fail("metric", "missing (give it for the claim or for each sample)" if metric is None
             else f"must be a string, not {specfile.shown(metric)}")
    try:
        world = worlds.load(entry["world"], [f"{k}={worlds.toml_value(v)}" for k, v in keys.items()])
    except worlds.WorldError as exc:
        fail("samples" if sample else "world", str(exc))
    check_metric(metric, fail, steps or world.steps)
    label = ", ".join(f"{k} = {v}" for k, v in sample.items() if k != "metric") or \
        (metric if "metric" in sample else entry["world"])
    return Sample(world, metric, label)


_SUMMARY_METRICS = {"steps_to_light", "steps_run", "shape_index_mean", "shape_raw_mean",
                    "active_final", "dormant_final", "groups_final", "large_groups_final",
                    "small_groups_final", "moves_per_step", "moves_started_per_step",
                    "potential_rho_final", "neighbours_final", "largest_group_final",
                    "largest_group_share_final"}


#: The metrics that can be negative (the others are counts, steps, shares and distances).
SIGNED = frozenset({"potential_rho_final"})


def check_metric(metric: str, fail, steps: int) -> None:
    """Call `fail("metric", problem)` unless `metric` names a value `metric_value` reads from
    runs of at most `steps` steps."""
    if "@" in metric:
        column, _, at = metric.partition("@")
        if column not in COLUMNS or not (at == "end" or at.isdigit()):
            fail("metric", f"{metric!r}: a metrics column ({', '.join(COLUMNS[1:])}) "
                           f"at a step, as shape_index@200 or active@end")
        if at != "end" and int(at) > steps:
            fail("metric", f"{metric!r}: step {at} is beyond the runs' {steps} steps")
    elif metric not in _SUMMARY_METRICS and metric not in DERIVED:
        fail("metric", f"{metric!r} is not a summary field "
                       f"({', '.join(sorted(_SUMMARY_METRICS | set(DERIVED)))}) or column@step")

