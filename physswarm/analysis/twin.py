"""The twin comparison: the published program against the lattice with its behaviours on,
and the ablation of those behaviours.

    physswarm twin PROGRAM.js [--rows FILE] [--seeds 0-9] --out DIR
    physswarm twin --ablation [--rows FILE] [--seeds 0-9] --out DIR

Each row of a rows file (``worlds/twin/rows.toml`` ships with physswarm; its header documents
the format) is a world with some keys set. It is run on the program (the "program" substrate)
and on the lattice with ``compat = "program"``, the same seeds each side, through the run
store and the executor like every other batch, so a killed comparison resumes and a second
one runs nothing. Per row: the median [min-max] steps to the light on each side, their ratio,
the median mean shape index on each side, their difference, and whether the row matches.

The ablation runs the rows file's ablation cases on the lattice alone, with each of the
program's behaviours on by itself and with all of them on but one, against the clean rules:
which behaviours make the program slower than the paper's rules, and which change the shape.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from physswarm.batch import sweep as batch
from physswarm.core import registry
from physswarm.core import specfile
from physswarm.core.bundled import bundled
from physswarm.analysis import claims as claimlib
from physswarm.scenario import world as worlds
from physswarm.batch.executor import Executor, execute
from physswarm.core.files import write_atomic
from physswarm.batch.store import RunKey, Store

_DEFAULT_FIELDS = {
    "seeds": specfile.seeds(), "steps_tolerance": specfile.number(0),
    "shape_tolerance": specfile.number(0),
    "ablation": specfile.listing(specfile.string(), "a list of row names", distinct=True),
}
_ROW_FIELDS = {"name": specfile.name(), "world": specfile.string(required=True),
               "set": specfile.world_keys()}
#: The tables of a rows file and their keys (the reference lists them from here).
SCHEMA = {"[defaults]": _DEFAULT_FIELDS, "[[row]]": _ROW_FIELDS}
#: The lattice side of every row: the program's behaviours, all on.
TWIN = ('compat="program"',)


@dataclass(frozen=True)
class Row:
    name: str
    world_name: str
    sets: tuple[str, ...]  # KEY=VALUE overrides


@dataclass(frozen=True)
class Rows:
    path: str
    seeds: int
    steps_tolerance: float
    shape_tolerance: float
    rows: tuple[Row, ...]
    ablation: tuple[Row, ...]  # the rows the ablation runs


def load(path: Path | None = None) -> Rows:
    """The rows of a rows file (default: the bundled one), every row's world checked; a
    malformed entry is a one-line `WorldError` naming the file, the row and the key."""
    if path is None:
        path, shown = bundled("twin")["rows"], "worlds/twin/rows.toml"
    else:
        shown = str(path)
    spec = specfile.SpecFile("rows", shown, worlds.WorldError)
    defaults, entries = spec.parse(spec.read(path), _DEFAULT_FIELDS, "row")
    rows = tuple(_row(spec, entry, i) for i, entry in enumerate(entries))
    names = [r.name for r in rows]
    if twice := sorted({n for n in names if names.count(n) > 1}):
        spec.fail(f"row '{twice[0]}'", None, "the name is used twice")
    ablation = defaults.get("ablation", [])
    if not all(name in names for name in ablation):
        spec.fail("[defaults]", "ablation", "must be a list of row names")
    return Rows(shown, defaults.get("seeds", 10), float(defaults.get("steps_tolerance", 0.10)),
                float(defaults.get("shape_tolerance", 0.05)), rows,
                tuple(r for name in ablation for r in rows if r.name == name))


def _row(spec: specfile.SpecFile, entry, index: int) -> Row:
    name = specfile.entry_name(entry, "name", index)
    spec.check(entry, _ROW_FIELDS, f"row '{name}'")
    sets = entry.get("set", {})
    row = Row(name, entry["world"], tuple(f"{k}={worlds.toml_value(v)}" for k, v in sets.items()))
    try:
        worlds.load(row.world_name, [*row.sets, *TWIN])
    except worlds.WorldError as exc:
        spec.fail(f"row '{name}'", "set" if sets else "world", str(exc))
    return row


def keys(row: Row, program: Path, seeds: list[int]) -> tuple[list[RunKey], list[RunKey]]:
    """The row's runs: (on the program, on the lattice with the program's behaviours)."""
    return (batch.plan(row.world_name, {}, seeds, ("program",), overrides=row.sets,
                       program=program),
            batch.plan(row.world_name, {}, seeds, ("lattice",), overrides=(*row.sets, *TWIN)))


def compare(rows: Rows, program: Path, seeds: list[int], out: Path, store: Store,
            executor: Executor = Executor(), progress: bool | None = None) -> list[dict]:
    """Run every row on both sides (what the store lacks), then write DIR/twin.csv and
    DIR/twin.md (the table) and return one result per row."""
    planned = [(row, *keys(row, program, seeds)) for row in rows.rows]
    execute([k for _, prog, lat in planned for k in (*prog, *lat)], store, executor,
            progress=progress, label="twin")
    results = [_result(row, prog, lat, store, rows) for row, prog, lat in planned]
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "twin.csv", _csv(results))
    write_atomic(out / "twin.md", table(results, rows) + "\n")
    return results


def _side(store: Store, side_keys: list[RunKey]) -> dict:
    """One side's seeds: steps to the light (a run that did not get there counts its steps,
    as in the claims), how many reached it, and the median mean shape index."""
    runs = [store.get(k) for k in side_keys]
    return {"steps": [int(claimlib.metric_value(r, "steps_to_light")) for r in runs],
            "reached": sum(r.summary["steps_to_light"] is not None for r in runs),
            "shape": float(np.median([r.summary["shape_index_mean"] for r in runs]))}


def _result(row: Row, program_keys, lattice_keys, store: Store, rows: Rows) -> dict:
    p, lat = _side(store, program_keys), _side(store, lattice_keys)
    ratio = float(np.median(lat["steps"]) / np.median(p["steps"]))
    diff = lat["shape"] - p["shape"]
    return {"row": row.name, "seeds": len(p["steps"]),
            "program_steps": float(np.median(p["steps"])), "program_min": min(p["steps"]),
            "program_max": max(p["steps"]), "program_reached": p["reached"],
            "lattice_steps": float(np.median(lat["steps"])), "lattice_min": min(lat["steps"]),
            "lattice_max": max(lat["steps"]), "lattice_reached": lat["reached"],
            "ratio": ratio, "program_shape": p["shape"], "lattice_shape": lat["shape"],
            "shape_diff": diff,
            "match": abs(ratio - 1) <= rows.steps_tolerance and abs(diff) <= rows.shape_tolerance}


def _csv(results: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(results[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(results)
    return buffer.getvalue()


def table(results: list[dict], rows: Rows) -> str:
    """The comparison as a Markdown table, and how many rows match."""
    lines = ["| row | program steps | lattice steps | ratio | program shape | lattice shape "
             "| diff | reached (prog/lat) | match |", "|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        lines.append(
            f"| {r['row']} | {r['program_steps']:.0f} [{r['program_min']}-{r['program_max']}] "
            f"| {r['lattice_steps']:.0f} [{r['lattice_min']}-{r['lattice_max']}] "
            f"| {r['ratio']:.3f} | {r['program_shape']:.3f} | {r['lattice_shape']:.3f} "
            f"| {r['shape_diff']:+.3f} | {r['program_reached']}/{r['lattice_reached']} of "
            f"{r['seeds']} | {'yes' if r['match'] else 'NO'} |")
    matched = sum(r["match"] for r in results)
    lines.append("")
    lines.append(f"{matched} of {len(results)} rows match (median steps within "
                 f"{rows.steps_tolerance:.0%}, median mean shape index within "
                 f"{rows.shape_tolerance})")
    return "\n".join(lines)


def configurations() -> list[tuple[str, tuple[str, ...]]]:
    """The ablation's configurations, as (name, overrides): all behaviours on, none, all but
    one (the preset with that key at its clean value), and each alone."""
    clean = worlds.schema(registry.DEFAULT_CONTROLLER)
    on = worlds.program_behaviours(registry.DEFAULT_CONTROLLER)
    return [("all", TWIN), ("none", ()),
            *((f"all but {k}", (*TWIN, f"{k}={worlds.toml_value(clean[k].default)}"))
              for k in on),
            *((f"{k} alone", (f"{k}={worlds.toml_value(v)}",)) for k, v in on.items())]


def ablate(rows: Rows, seeds: list[int], out: Path, store: Store,
           executor: Executor = Executor(), progress: bool | None = None) -> list[dict]:
    """Run every configuration on every ablation case on the lattice (what the store lacks),
    then write DIR/ablation.csv and DIR/ablation.md and return one result per case and
    configuration."""
    if not rows.ablation:
        raise worlds.WorldError(f"rows file '{rows.path}' names no ablation cases "
                                f"([defaults] key 'ablation')")
    planned = [(case, name, batch.plan(case.world_name, {}, seeds, ("lattice",),
                                       overrides=(*case.sets, *sets)))
               for case in rows.ablation for name, sets in configurations()]
    execute([k for *_, ks in planned for k in ks], store, executor, progress=progress,
            label="ablation")
    results, clean = [], {}
    for case, name, case_keys in planned:
        side = _side(store, case_keys)
        steps = side["steps"]
        median = float(np.median(steps))
        if name == "none":
            clean[case.name] = median
        results.append({"case": case.name, "configuration": name, "seeds": len(steps),
                        "steps": median, "min": min(steps), "max": max(steps),
                        "reached": side["reached"], "shape": side["shape"]})
    for r in results:
        r["x_clean"] = r["steps"] / clean[r["case"]]
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / "ablation.csv", _csv(results))
    write_atomic(out / "ablation.md", ablation_table(results) + "\n")
    return results


def ablation_table(results: list[dict]) -> str:
    """The ablation as one Markdown table per case."""
    lines = []
    for case in dict.fromkeys(r["case"] for r in results):
        lines += [f"{case}:", "",
                  "| configuration | steps to the light, median [min-max] | x clean "
                  "| median mean shape index | reached |", "|---|---|---|---|---|"]
        lines += [f"| {r['configuration']} | {r['steps']:.0f} [{r['min']}-{r['max']}] "
                  f"| {r['x_clean']:.2f} | {r['shape']:.3f} | {r['reached']} of {r['seeds']} |"
                  for r in results if r["case"] == case]
        lines.append("")
    return "\n".join(lines).rstrip("\n")
