"""Controller regression tests: record a suite's per-seed metrics once, check a controller later.

    record: suite x substrates x seeds 0..N-1 -> run keys -> store (the executor runs what is
            missing) -> every seed's value of each metric, and digests of its metrics rows,
            with provenance -> baseline.json
    check:  the same suite on the check seeds (CHECK_SEEDS_FROM..) -> each metric's values
            against the baseline's: Mann-Whitney, an effect size, Holm over every scenario,
            substrate and metric, a worse direction and a tolerance per metric -> a table
    check --same-seeds: the baseline's own seeds again -> identical digests, or the first
            scenario, substrate, seed, metric and steps that differ

A run is a pure function of its key, so checking an unchanged controller with unchanged code
on the baseline's seeds reproduces the baseline bit for bit; on the check seeds it draws a
fresh sample from the same distributions, and a regression is a shift of a distribution.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import physswarm
from physswarm.analysis import suite as suites
from physswarm.analysis import verdicts
from physswarm.core import specfile
from physswarm.core.specfile import Field
from physswarm.scenario import world as worlds
from physswarm.analysis.claims import metric_value
from physswarm.batch.executor import Executor, execute
from physswarm.core.files import write_atomic
from physswarm.core.metrics import COLUMNS
from physswarm.core import registry
from physswarm.core.registry import DEFAULT_CONTROLLER
from physswarm.batch.store import Store, StoredRun

FORMAT = 1
#: The check runs seeds CHECK_SEEDS_FROM, CHECK_SEEDS_FROM + 1, ... (as many as the baseline
#: has): fixed, so that a check is deterministic, and apart from the recorded 0, 1, ...
CHECK_SEEDS_FROM = 1000
#: A run's metrics rows are hashed in blocks of this many steps (step 0 in the first).
DIGEST_EVERY = 100
#: The columns a digest hashes: the metrics columns a baseline was first recorded with. A
#: column computed from them (the largest group's share) adds nothing to the trajectory, and
#: leaving it out keeps every recorded digest valid.
DIGESTED = tuple(c for c in COLUMNS if c != "largest_group_share")
REGRESSED, CHANGED, OK = "regressed", "changed", "ok"
#: How the verdicts read when another controller than the baseline's is checked against it:
#: a comparison of two controllers, not a regression of one.
BETWEEN_CONTROLLERS = {REGRESSED: "worse", CHANGED: "better", OK: OK}


class BaselineError(ValueError):
    """A baseline file that cannot be used (one line naming the path)."""


def run_digests(rows: list[dict], every: int = DIGEST_EVERY) -> list[str]:
    """A short hash of each block of `every` steps of a run's metrics rows."""
    blocks: dict = {}
    for row in rows:
        block = max(row["step"] - 1, 0) // every
        line = json.dumps([row[c] for c in DIGESTED]) + "\n"
        blocks.setdefault(block, hashlib.sha256()).update(line.encode())
    return [blocks[b].hexdigest()[:8] for b in sorted(blocks)]


def block_steps(block: int, every: int = DIGEST_EVERY) -> tuple[int, int]:
    """First and last step of digest block `block`."""
    return (block * every + 1 if block else 0), (block + 1) * every


def check_seeds(n: int) -> list[int]:
    return list(range(CHECK_SEEDS_FROM, CHECK_SEEDS_FROM + n))


def _plan(suite: suites.Suite, substrates, scenarios=None):
    """(scenario, substrate) pairs to run, in suite order; `scenarios` (ids) picks some."""
    if scenarios is not None:
        unknown = sorted(set(scenarios) - {s.id for s in suite.scenarios})
        if unknown:
            raise suites.SuiteError(f"no scenario '{unknown[0]}' in suite '{suite.path}'")
    return [(scenario, substrate) for scenario in suite.scenarios
            if scenarios is None or scenario.id in scenarios
            for substrate in scenario.substrates if substrate in substrates]


def _measure(plan, controller: str, seeds: list[int], store: Store, executor: Executor,
             progress, label: str, every: int = DIGEST_EVERY) -> dict:
    """Run the plan on `seeds`; {(scenario id, substrate): {"code", "values", "digests"}}."""
    keys = {(sc.id, sub): sc.keys(controller, sub, seeds) for sc, sub in plan}
    execute([k for ks in keys.values() for k in ks], store, executor, progress=progress,
            label=label)
    measured = {}
    for scenario, substrate in plan:
        runs: list[StoredRun] = [store.get(key) for key in keys[scenario.id, substrate]]
        measured[scenario.id, substrate] = {
            "code": keys[scenario.id, substrate][0].code,
            "values": {m.name: [metric_value(r, m.name) for r in runs] for m in scenario.metrics},
            "digests": [run_digests(r.rows, every) for r in runs],
        }
    return measured


def record(suite_name: str, out: Path, controller: str = DEFAULT_CONTROLLER,
           seeds: int | None = None, substrates=None, store: Store | None = None,
           executor: Executor = Executor(), progress: bool | None = None) -> dict:
    """Run the suite on seeds 0..N-1 (N: `seeds`, default the suite's) and write the baseline
    to `out`; returns it."""
    suite = suites.load(suite_name)
    substrates = tuple(substrates or _all_substrates(suite))
    n = suite.seeds if seeds is None else seeds
    plan = _plan(suite, substrates)
    if not plan:
        raise suites.SuiteError(f"suite '{suite.path}' has no scenario on "
                                f"{', '.join(substrates)}")
    recorded = _measure(plan, controller, list(range(n)), store or Store(), executor,
                        progress, "regress record")
    scenarios = []
    for scenario in suite.scenarios:
        runs = {sub: recorded[scenario.id, sub] for sc, sub in plan if sc is scenario}
        if runs:
            scenarios.append({"id": scenario.id, "steps": scenario.steps,
                              "params": scenario.params(controller), "runs": runs})
    baseline = {
        "format": FORMAT, "controller": controller, "physswarm": physswarm.__version__,
        "recorded": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
        "record_command": record_command(controller, suite_name, n, substrates, out),
        "suite": {"name": suite.name, "path": suite.path, "text": suite.text},
        "seeds": list(range(n)), "check_seeds": check_seeds(n), "digest_every": DIGEST_EVERY,
        "substrates": list(substrates), "scenarios": scenarios,
    }
    write_atomic(Path(out), _baseline_json(baseline))
    return baseline


def record_command(controller: str, suite: str, seeds: int, substrates, out) -> str:
    """The command that records this baseline."""
    return (f"physswarm regress record --controller {controller} --suite {suite} --seeds "
            f"{seeds} --substrate {','.join(substrates)} --out {out}")


def own_baseline_command(baseline: dict, controller: str) -> str:
    """The command that records `controller`'s own baseline of the suite, seeds and substrates
    of another controller's `baseline`, beside it, so as not to overwrite it."""
    suite = baseline["suite"]
    bundled = suite["path"] == f"worlds/regress/{suite['name']}.toml"
    slug = re.sub(r"[^A-Za-z0-9_]+", "-", registry.controller_label(controller)).strip("-")
    out = Path(baseline.get("path", "baseline.json")).parent / f"{slug}-{suite['name']}.json"
    return record_command(controller, suite["name"] if bundled else suite["path"],
                          len(baseline["seeds"]), baseline["substrates"], out)


def same_controller(a: str, b: str) -> bool:
    """Do the controller names `a` and `b` stand for one controller class?"""
    if a == b:
        return True
    try:
        return registry.controller_class(a) is registry.controller_class(b)
    except registry.ControllerError:  # the baseline's, named where it was recorded
        return False


def _all_substrates(suite: suites.Suite) -> tuple[str, ...]:
    return tuple(dict.fromkeys(s for sc in suite.scenarios for s in sc.substrates))


def _baseline_json(baseline: dict) -> str:
    """Indented at the top, one line per parameter set and per list of values or digests,
    so that the file stays small and a re-recording reads well in a diff."""
    lines = ["{"]
    items = list(baseline.items())
    for i, (key, value) in enumerate(items):
        comma = "," if i < len(items) - 1 else ""
        if key == "scenarios":
            lines.append('  "scenarios": [')
            for j, sc in enumerate(value):
                lines.append("    {" + f'"id": {json.dumps(sc["id"])}, "steps": {sc["steps"]},')
                lines.append(f'     "params": {json.dumps(sc["params"], sort_keys=True)},')
                lines.append('     "runs": {')
                for k, (sub, run) in enumerate(sc["runs"].items()):
                    lines.append(f'      {json.dumps(sub)}: {{"code": {json.dumps(run["code"])}, '
                                 f'"values": {{')
                    metrics = list(run["values"].items())
                    for m, (name, vals) in enumerate(metrics):
                        lines.append(f"        {json.dumps(name)}: {json.dumps(vals)}"
                                     + ("," if m < len(metrics) - 1 else "},"))
                    lines.append(f'       "digests": {json.dumps(run["digests"])}}}'
                                 + ("," if k < len(sc["runs"]) - 1 else ""))
                lines.append("    }}" + ("," if j < len(value) - 1 else ""))
            lines.append("  ]" + comma)
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value)}{comma}")
    lines.append("}")
    return "\n".join(lines) + "\n"


_SEED_LIST = specfile.listing(specfile.whole(0, most=specfile.LARGEST_SEED),
                              "a list of distinct seeds", required=True, empty=False,
                              distinct=True)
_RUN_FIELDS = {
    "code": specfile.string(required=True),
    "values": specfile.mapping(specfile.listing(specfile.number(), "a list of numbers"),
                               "a table of each metric's values", required=True),
    "digests": specfile.listing(specfile.listing(specfile.string(), "a list of digests"),
                                "a list of each seed's digests", required=True),
}
_SCENARIO_FIELDS = {
    "id": specfile.name(required=True),
    "steps": specfile.key_field(worlds.RUN_KEYS["steps"], required=True),
    "params": Field((dict,), "a table of world keys", required=True),
    "runs": specfile.mapping(specfile.table(_RUN_FIELDS, "a table"),
                             "a table of runs by substrate", required=True),
}
_BASELINE_FIELDS = {
    "format": Field((int,), f"{FORMAT}", required=True, check=lambda v: v == FORMAT),
    **{key: specfile.string(required=True) for key in ("controller", "recorded",
                                                       "record_command")},
    "physswarm": specfile.string(),
    "suite": specfile.table({key: specfile.string(required=True)
                             for key in ("name", "path", "text")},
                            "a table { name, path, text }", required=True),
    "seeds": _SEED_LIST, "check_seeds": _SEED_LIST,
    "digest_every": specfile.whole(1, required=True),
    "substrates": specfile.listing(specfile.string(), "a list of distinct substrates",
                                   required=True, empty=False, distinct=True),
    "scenarios": specfile.listing(specfile.table(_SCENARIO_FIELDS, "a table"),
                                  "a list of scenario tables", required=True, empty=False),
}

#: The tables of a baseline file and their keys (the reference lists them from here).
SCHEMA = {"the file": _BASELINE_FIELDS}

def read_baseline(path: Path | str) -> dict:
    """The baseline at `path`, checked against its schema and its own suite before anything
    runs: an edited or foreign file is a one-line `BaselineError` naming the entry and key."""
    spec = specfile.SpecFile("baseline", str(path), BaselineError, "JSON")
    baseline = spec.json(spec.read(Path(path)), _BASELINE_FIELDS,
                         f"a physswarm regress baseline of format {FORMAT} (record one with "
                         f"'physswarm regress record')",
                         recognise=lambda data: data.get("format") == FORMAT)
    _check_runs(spec, baseline)
    baseline["path"] = str(path)
    return baseline


def _check_runs(spec: specfile.SpecFile, baseline: dict) -> None:
    """The baseline's runs are its suite's: every scenario in the suite, on the baseline's
    substrates, with every metric of it, one value and one list of digests per seed; its
    check seeds as many as its seeds, and others."""
    seeds, check = baseline["seeds"], baseline["check_seeds"]
    if len(check) != len(seeds) or set(check) & set(seeds):
        spec.fail("", "check_seeds", f"must be {len(seeds)} seeds, none of them a recorded "
                                     f"seed", check)
    try:
        suite = _suite_of(baseline)
    except suites.SuiteError as exc:
        spec.fail("", "suite", f"does not load: {exc}")
    scenarios = {sc.id: sc for sc in suite.scenarios}
    ids = [entry["id"] for entry in baseline["scenarios"]]
    for entry in baseline["scenarios"]:
        where = f"scenarios '{entry['id']}'"
        if entry["id"] not in scenarios or ids.count(entry["id"]) > 1:
            spec.fail(where, "id", f"must name a scenario of its suite '{suite.path}', once")
        metrics = sorted(m.name for m in scenarios[entry["id"]].metrics)
        for substrate, run in entry["runs"].items():
            inner = f"{where}, runs '{substrate}'"
            if substrate not in baseline["substrates"]:
                listed = ", ".join(baseline["substrates"])
                spec.fail(f"{where}, runs", substrate, f"is not one of the baseline's "
                                                      f"substrates ({listed})")
            if sorted(run["values"]) != metrics:
                spec.fail(inner, "values", f"must give the scenario's metrics "
                                           f"({', '.join(metrics)})", sorted(run["values"]))
            for key, lists in [("digests", run["digests"]), *(
                    (f"values.{m}", v) for m, v in run["values"].items())]:
                if len(lists) != len(seeds):
                    spec.fail(inner, key, f"must give one per seed ({len(seeds)})", lists)


@dataclass(frozen=True)
class Row:
    """One metric of one scenario on one substrate: the baseline's values against now."""

    scenario: str
    substrate: str
    metric: suites.Metric
    before: tuple[float, ...]
    now: tuple[float, ...]
    p_value: float
    adjusted_p: float
    verdict: str

    @property
    def label(self) -> str:
        return f"{self.scenario} ({self.substrate})"

    def centre(self, values) -> float:
        """The share of runs where a yes/no metric holds; any other metric's median."""
        return float(np.mean(values) if self.metric.yes_no else np.median(values))

    @property
    def change(self) -> float:
        return float(change(self.metric, np.asarray(self.before), np.asarray(self.now)))

    @property
    def effect(self) -> float:
        """Rank-biserial correlation of now against the baseline (-1..1)."""
        return verdicts.rank_biserial(np.asarray(self.now), np.asarray(self.before))


def change(metric: suites.Metric, before: np.ndarray, now: np.ndarray) -> np.ndarray:
    """The change the tolerance applies to (along the last axis): of the share, in points, for
    a yes/no metric; else of the median, relative to the baseline's (the difference where that
    median is 0)."""
    if metric.yes_no:
        return np.mean(now, axis=-1) - np.mean(before, axis=-1)
    base, current = np.median(before, axis=-1), np.median(now, axis=-1)
    safe = np.where(base != 0, np.abs(base), 1.0)
    return np.where(base != 0, (current - base) / safe, current - base)


def judge(metrics: list[suites.Metric], before: list[np.ndarray], now: list[np.ndarray],
          alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p, Holm-adjusted p, verdict) of each metric (the last axis of the results), from the
    values of its runs (the last axis of `before[i]` and `now[i]`; leading axes are separate
    checks). *regressed* where the adjusted p is below `alpha` and the change lies beyond the
    metric's tolerance on its worse side; *changed* beyond it on the other side; else *ok*."""
    p = np.stack([verdicts.mann_whitney_p(b, n) for b, n in zip(before, now)], axis=-1)
    adjusted = verdicts.holm(p)
    delta = np.stack([change(m, b, n) for m, b, n in zip(metrics, before, now)], axis=-1)
    tolerance = np.array([m.tolerance for m in metrics])
    higher_is_worse = np.array([m.worse == "higher" for m in metrics])
    beyond = (adjusted < alpha) & (np.abs(delta) > tolerance)
    worse = np.where(higher_is_worse, delta > 0, delta < 0)
    return p, adjusted, np.where(beyond, np.where(worse, REGRESSED, CHANGED), OK)


def compare(samples: list[tuple[str, str, suites.Metric, list, list]], alpha: float
            ) -> list[Row]:
    """A `Row` per (scenario, substrate, metric, baseline values, values now), all of them
    one family for Holm (see `judge`)."""
    if not samples:
        return []
    p, adjusted, verdict = judge([m for _, _, m, _, _ in samples],
                                 [np.asarray(b, float) for *_, b, _ in samples],
                                 [np.asarray(n, float) for *_, n in samples], alpha)
    return [Row(scenario, substrate, metric, tuple(map(float, before)), tuple(map(float, now)),
                float(p[i]), float(adjusted[i]), str(verdict[i]))
            for i, (scenario, substrate, metric, before, now) in enumerate(samples)]


@dataclass(frozen=True)
class Difference:
    """The first run of `check --same-seeds` that differs from the baseline's."""

    scenario: str
    substrate: str
    seed: int
    metric: str | None  # None: no suite metric differs, only the metrics rows
    before: float | None
    now: float | None
    steps: tuple[int, int] | None  # the first digest block that differs (None: only a
    # final-snapshot metric does)

    def describe(self) -> str:
        what = (f"metric '{self.metric}' differs ({self.before:g} in the baseline, now "
                f"{self.now:g})" if self.metric else "the metrics rows differ (no suite metric does)")
        where = (f"first in steps {self.steps[0]}-{self.steps[1]}" if self.steps
                 else "in the final snapshot only")
        return f"scenario '{self.scenario}' on {self.substrate}, seed {self.seed}: {what}, {where}"


@dataclass(frozen=True)
class Check:
    """What `check` found: statistical `rows`, or with `same_seeds` the runs that differ."""

    baseline: dict
    controller: str
    seeds: list[int]
    same_seeds: bool
    rows: list[Row]
    differences: list[Difference]
    runs: int
    notes: list[str]

    @property
    def regressed(self) -> list[Row]:
        return [r for r in self.rows if r.verdict == REGRESSED]

    @property
    def between_controllers(self) -> bool:
        """Was another controller than the baseline's checked: a comparison of two?"""
        return not same_controller(self.controller, self.baseline["controller"])

    @property
    def words(self) -> dict[str, str]:
        """How the verdicts read in the report (see `BETWEEN_CONTROLLERS`)."""
        return BETWEEN_CONTROLLERS if self.between_controllers else {v: v for v in
                                                                      BETWEEN_CONTROLLERS}

    def comparison_note(self) -> str:
        """What a check of another controller against this baseline is (and what to use)."""
        theirs = self.baseline["controller"]
        return (f"controller '{self.controller}' against the baseline of controller "
                f"'{theirs}': a comparison of two controllers, not a regression check (worse "
                f"and better by the suite's tolerances); for medians, quartiles and intervals "
                f"use physswarm compare WORLD --controller {theirs} --controller "
                f"{self.controller}")

    @property
    def passed(self) -> bool:
        return not (self.regressed or self.differences)

    def report(self) -> str:
        """The table (or the first difference) and a one-line verdict."""
        lines = [f"note: {n}" for n in self.notes]
        seeds = seed_range(self.seeds)
        if self.same_seeds:
            if self.differences:
                lines.append(f"{len(self.differences)} of {self.runs} runs differ from the "
                             f"baseline's on its own seeds {seeds}; the first: "
                             f"{self.differences[0].describe()}")
            else:
                lines.append(f"all {self.runs} runs identical to the baseline's (seeds {seeds})")
            return "\n".join(lines)
        if self.between_controllers:
            lines.append(f"note: {self.comparison_note()}")
        lines.append(table(self.rows, self.words))
        changed = sum(r.verdict == CHANGED for r in self.rows)
        lines.append(f"{len(self.regressed)} {self.words[REGRESSED]}, {changed} "
                     f"{self.words[CHANGED]} of {len(self.rows)} "
                     f"comparisons (Mann-Whitney, Holm, family-wise alpha "
                     f"{self.alpha:g}); check seeds {seeds}, baseline seeds "
                     f"{seed_range(self.baseline['seeds'])}")
        return "\n".join(lines)

    @property
    def alpha(self) -> float:
        return _suite_of(self.baseline).alpha


def seed_range(seeds: list[int]) -> str:
    """Seeds as a range (0-7) where they are one, else as a list."""
    contiguous = seeds == list(range(seeds[0], seeds[0] + len(seeds)))
    return f"{seeds[0]}-{seeds[-1]}" if contiguous and len(seeds) > 1 else \
        ",".join(map(str, seeds))


def _suite_of(baseline: dict) -> suites.Suite:
    s = baseline["suite"]
    return suites.loads(s["name"], s["path"], s["text"])


def check(baseline: dict, controller: str | None = None, same_seeds: bool = False,
          substrates=None, scenarios=None, store: Store | None = None,
          executor: Executor = Executor(), progress: bool | None = None) -> Check:
    """Run the baseline's suite with `controller` (default: the baseline's) on the check seeds
    (or, with `same_seeds`, the baseline's own) and compare."""
    suite = _suite_of(baseline)
    controller = controller or baseline["controller"]
    recorded = {(sc["id"], sub): run for sc in baseline["scenarios"]
                for sub, run in sc["runs"].items()}
    chosen = set(substrates or baseline["substrates"])
    plan = [(sc, sub) for sc, sub in _plan(suite, chosen, scenarios) if (sc.id, sub) in recorded]
    if not plan:
        raise BaselineError(f"baseline '{baseline.get('path', '')}' has no runs of the chosen "
                            f"scenarios on {', '.join(sorted(chosen))}")
    seeds = baseline["seeds"] if same_seeds else baseline["check_seeds"]
    every = baseline["digest_every"]
    measured = _measure(plan, controller, seeds, store or Store(), executor, progress,
                        "regress check", every)
    notes = _changed_params(baseline, plan, controller)
    runs = len(plan) * len(seeds)
    if same_seeds:
        differences = [d for sc, sub in plan for d in
                       _differences(sc, sub, seeds, recorded[sc.id, sub], measured[sc.id, sub],
                                    every)]
        return Check(baseline, controller, seeds, True, [], differences, runs, notes)
    samples = [(sc.id, sub, m, recorded[sc.id, sub]["values"][m.name],
                measured[sc.id, sub]["values"][m.name]) for sc, sub in plan for m in sc.metrics]
    return Check(baseline, controller, seeds, False, compare(samples, suite.alpha), [], runs,
                 notes)


def _differences(scenario, substrate, seeds, before: dict, now: dict, every: int
                 ) -> list[Difference]:
    found = []
    for i, seed in enumerate(seeds):
        a, b = before["digests"][i], now["digests"][i]
        block = next((k for k in range(max(len(a), len(b)))
                      if k >= len(a) or k >= len(b) or a[k] != b[k]), None)
        metric = next((m.name for m in scenario.metrics
                       if before["values"][m.name][i] != now["values"][m.name][i]), None)
        if block is None and metric is None:
            continue
        found.append(Difference(
            scenario.id, substrate, seed, metric,
            None if metric is None else before["values"][metric][i],
            None if metric is None else now["values"][metric][i],
            None if block is None else block_steps(block, every)))
    return found


def _changed_params(baseline: dict, plan, controller: str) -> list[str]:
    """The world keys a scenario now resolves differently from the baseline (new defaults);
    the keys only one of two controllers reads, and the controller itself, are left out."""
    notes = []
    recorded = {sc["id"]: sc["params"] for sc in baseline["scenarios"]}
    for scenario in {sc.id: sc for sc, _ in plan}.values():
        before, now = recorded[scenario.id], scenario.params(controller)
        changed = [f"{k} {before[k]!r} -> {now[k]!r}" for k in sorted(set(before) & set(now))
                   if k != "controller" and before[k] != now[k]]
        if changed:
            notes.append(f"scenario '{scenario.id}' resolves world keys differently from the "
                         f"baseline: {', '.join(changed)}")
    return notes


def table(rows: list[Row], words: dict[str, str] | None = None) -> str:
    """scenario | metric | baseline | now | change | effect | adjusted p | verdict, the verdicts
    read as `words` gives them (default: as they are)."""
    words = words or {}
    header = ("scenario", "metric", "baseline", "now", "change", "effect", "adj. p", "verdict")
    body = [(r.label, r.metric.name + (" (share)" if r.metric.yes_no else ""),
             _number(r.centre(r.before)), _number(r.centre(r.now)), _change(r),
             f"{r.effect:+.2f}", f"{r.adjusted_p:.3g}",
             words.get(r.verdict, r.verdict)
             + (f" ({r.metric.worse} is worse)" if r.verdict == REGRESSED else ""))
            for r in rows]
    widths = [max(len(str(x)) for x in column) for column in zip(header, *body)]
    return "\n".join("  ".join(f"{cell:{w}s}" for cell, w in zip(line, widths)).rstrip()
                     for line in [header, *body])


def _number(value: float) -> str:
    return f"{value:.4g}"


def _change(row: Row) -> str:
    delta = row.change
    if row.metric.yes_no:
        return f"{delta * 100:+.0f} pts"
    if row.centre(row.before) == 0:
        return f"{delta:+.3g}"
    return f"{delta * 100:+.1f}%"


def resampled_false_alarms(groups: list[tuple[list[suites.Metric], dict]], alpha: float,
                           splits: int = 2000, seed: int = 20261215) -> tuple[float, float]:
    """How often a check finds a regression between two halves of the same runs.

    `groups` holds, per scenario and substrate, its metrics and {metric: values of every run}
    (all runs of one controller and code, so every difference is chance). Each split deals
    each group's runs at random into a pseudo-baseline and a pseudo-check of equal size
    (every metric of a run stays on its side), and judges them as one check. Returns (share
    of splits with a regressed metric, share with any adjusted p below alpha, whatever the
    direction and the tolerance)."""
    rng = np.random.default_rng(seed)
    metrics, before, now = [], [], []
    for group_metrics, values in groups:
        n = len(next(iter(values.values())))
        order = rng.permuted(np.tile(np.arange(n), (splits, 1)), axis=1)
        half, other = order[:, : n // 2], order[:, n // 2: 2 * (n // 2)]
        for m in group_metrics:
            v = np.asarray(values[m.name], float)
            metrics.append(m)
            before.append(v[half])
            now.append(v[other])
    _, adjusted, verdict = judge(metrics, before, now, alpha)
    return (float((verdict == REGRESSED).any(axis=1).mean()),
            float((adjusted < alpha).any(axis=1).mean()))
