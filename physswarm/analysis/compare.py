"""Controllers side by side: one world, its substrates and seeds, run by each controller.

    physswarm compare light --controller turing --controller baseline --substrate lattice \\
        --seeds 0-9 --out compare/

Per substrate and metric (`METRICS`), each controller's median and quartiles over the seeds;
for every controller after the first, the difference of its median from the first's with a 95%
bootstrap interval (`physswarm.analysis.verdicts`, a fixed seed) and the two-sided Mann-Whitney
p, adjusted by Holm over every row of the table. Every controller runs the same world keys,
substrates and seeds, through the run store and the executor like every batch, so a run already
stored is not run again and an interrupted comparison resumes.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, replace

import numpy as np

from physswarm.analysis import verdicts
from physswarm.analysis.claims import metric_value
from physswarm.analysis.regress import seed_range
from physswarm.batch.executor import Executor, execute
from physswarm.batch.store import RunKey, Store
from physswarm.core import registry
from physswarm.scenario import world as worlds

#: The metrics compared, summary field -> how the table names it. A run that did not reach
#: the light counts as taking all its steps (as in claims and regression suites).
METRICS = {"steps_to_light": "steps to the light", "shape_index_mean": "shape index",
           "moves_per_step": "moves per step", "groups_final": "groups",
           "largest_group_final": "largest group",
           "largest_group_share_final": "largest group share"}
CSV_FIELDS = ("world", "substrate", "metric", "controller", "label", "runs", "reached",
              "median", "q1", "q3", "reference", "difference", "low", "high", "p",
              "adjusted_p")


@dataclass(frozen=True)
class Row:
    """One controller's values of one metric on one substrate; against the first controller
    (`reference`) unless it is the first."""

    substrate: str
    metric: str
    controller: str
    label: str
    values: tuple[float, ...]
    reached: int | None  # steps to the light: the runs that reached it
    reference: str | None = None
    difference: tuple[float, float, float] | None = None  # estimate, low, high
    p_value: float | None = None
    adjusted_p: float | None = None

    @property
    def quartiles(self) -> tuple[float, float, float]:
        """(first quartile, median, third quartile)."""
        return tuple(float(v) for v in np.percentile(self.values, [25, 50, 75]))


@dataclass(frozen=True)
class Comparison:
    world: str
    controllers: tuple[str, ...]
    labels: tuple[str, ...]
    substrates: tuple[str, ...]
    seeds: tuple[int, ...]
    rows: tuple[Row, ...]
    codes: dict  # substrate -> the code hashes of its runs

    @property
    def families(self) -> int:
        """How many p-values Holm adjusts together."""
        return sum(r.p_value is not None for r in self.rows)


def labels(controllers: list[str]) -> tuple[str, ...]:
    """Each controller's label (`registry.controller_label`); the names themselves where two
    labels would be the same."""
    found = [registry.controller_label(c) for c in controllers]
    return tuple(found) if len(set(found)) == len(found) else tuple(controllers)


def plan(world_name: str, controllers: list[str], substrates: list[str], seeds: list[int],
         steps: int | None = None, overrides=()) -> dict[tuple[str, str], list[RunKey]]:
    """(controller, substrate) -> the run keys of its seeds; every world is loaded (and so
    checked) before anything runs."""
    if len(controllers) < 2:
        raise worlds.WorldError("compare needs two controllers or more (--controller A "
                                "--controller B)")
    twice = sorted({c for c in controllers if controllers.count(c) > 1})
    if twice:
        raise worlds.WorldError(f"--controller '{twice[0]}' is given twice")
    loaded = {c: worlds.load(world_name, [*overrides, f"controller={worlds.toml_value(c)}"])
              for c in controllers}
    return {(c, s): [RunKey.of(loaded[c], s, seed, steps=steps) for seed in seeds]
            for c in controllers for s in substrates}


def compare(world_name: str, controllers: list[str], substrates: list[str], seeds: list[int],
            steps: int | None = None, overrides=(), store: Store | None = None,
            executor: Executor = Executor(), progress: bool | None = None) -> Comparison:
    """Run every controller on every substrate and seed (what the store lacks) and compare."""
    keys = plan(world_name, controllers, substrates, seeds, steps, overrides)
    store = store or Store()
    execute([k for ks in keys.values() for k in ks], store, executor, progress=progress,
            label=f"compare {world_name}")
    runs = {pair: [store.get(k) for k in ks] for pair, ks in keys.items()}
    lit = next(iter(keys.values()))[0].params["light"]
    metrics = [m for m in METRICS if lit or m != "steps_to_light"]
    names = labels(controllers)
    rows = []
    for substrate in substrates:
        for metric in metrics:
            values = {c: [metric_value(r, metric) for r in runs[c, substrate]]
                      for c in controllers}
            reached = ({c: sum(r.summary["steps_to_light"] is not None for r in runs[c, substrate])
                        for c in controllers} if metric == "steps_to_light" else {})
            rows += [Row(substrate, metric, c, label, tuple(values[c]), reached.get(c))
                     for c, label in zip(controllers, names)]
    return Comparison(world_name, tuple(controllers), names, tuple(substrates), tuple(seeds),
                      _against_first(rows),
                      {s: sorted({k.code for (_, sub), ks in keys.items() if sub == s
                                  for k in ks}) for s in substrates})


def _against_first(rows: list[Row]) -> tuple[Row, ...]:
    """The rows with, for each controller after the first, its difference from the first
    (of the same substrate and metric) and its p, Holm-adjusted over the table."""
    first: dict[tuple[str, str], Row] = {}
    against = []
    for row in rows:
        reference = first.setdefault((row.substrate, row.metric), row)
        if reference is row:
            against.append(row)
            continue
        a, b = np.asarray(row.values), np.asarray(reference.values)
        against.append(replace(row, reference=reference.label,
                               difference=verdicts.median_difference(a, b),
                               p_value=float(verdicts.mann_whitney_p(a, b))))
    tested = [i for i, r in enumerate(against) if r.p_value is not None]
    adjusted = verdicts.holm([against[i].p_value for i in tested])
    for i, p in zip(tested, adjusted):
        against[i] = replace(against[i], adjusted_p=float(p))
    return tuple(against)


def _number(value: float) -> str:
    return f"{value:.4g}"


def cells(row: Row) -> dict[str, str]:
    """A row's table cells as text: median [quartiles] (and the runs that reached the light),
    the difference [interval], p and adjusted p."""
    q1, median, q3 = row.quartiles
    reached = (f" ({row.reached}/{len(row.values)} reached)"
               if row.reached is not None and row.reached < len(row.values) else "")
    centre = f"{_number(median)} [{_number(q1)}, {_number(q3)}]{reached}"
    if row.difference is None:
        return {"median": centre, "difference": "", "p": "", "adjusted_p": ""}
    estimate, low, high = row.difference
    return {"median": centre, "difference": f"{estimate:+.4g} [{low:+.4g}, {high:+.4g}]",
            "p": f"{row.p_value:.3g}", "adjusted_p": f"{row.adjusted_p:.3g}"}


def table(comparison: Comparison) -> str:
    """The comparison as a text table, with a title line saying what its columns are."""
    first = comparison.labels[0]
    header = ("substrate", "metric", "controller", "median [quartiles]",
              f"minus {first} [95%]", "p", "adj. p")
    body = []
    for row in comparison.rows:
        c = cells(row)
        body.append((row.substrate, METRICS[row.metric], row.label, c["median"],
                     c["difference"], c["p"], c["adjusted_p"]))
    widths = [max(len(str(x)) for x in column) for column in zip(header, *body)]
    lines = [f"{comparison.world}: {', '.join(comparison.labels)} on "
             f"{', '.join(comparison.substrates)}, seeds {seed_range(list(comparison.seeds))} "
             f"({len(comparison.seeds)} runs each)"]
    lines += ["  ".join(f"{cell:{w}s}" for cell, w in zip(line, widths)).rstrip()
              for line in [header, *body]]
    lines.append(f"median and quartiles over the seeds; each controller's median minus {first}'s "
                 f"with its 95% bootstrap interval; two-sided Mann-Whitney p, adjusted by Holm "
                 f"over the {comparison.families} differences"
                 + ("; a run that did not reach the light counts as taking all its steps"
                    if "steps_to_light" in {r.metric for r in comparison.rows} else ""))
    return "\n".join(lines)


def csv_text(comparison: Comparison) -> str:
    """One CSV row per substrate, metric and controller (`CSV_FIELDS`; the difference, its
    interval and the p's are empty for the first controller)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=CSV_FIELDS, lineterminator="\n")
    writer.writeheader()
    for row in comparison.rows:
        q1, median, q3 = row.quartiles
        estimate, low, high = row.difference or (None, None, None)
        writer.writerow({"world": comparison.world, "substrate": row.substrate,
                         "metric": row.metric, "controller": row.controller,
                         "label": row.label, "runs": len(row.values), "reached": row.reached,
                         "median": median, "q1": q1, "q3": q3, "reference": row.reference,
                         "difference": estimate, "low": low, "high": high, "p": row.p_value,
                         "adjusted_p": row.adjusted_p})
    return buffer.getvalue()
