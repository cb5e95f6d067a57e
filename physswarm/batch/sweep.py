"""Batch runs: one world over a grid of key values, substrates and seeds, one summary row each.

    physswarm sweep replication --grid w=0.3,0.35,0.4 --seeds 0-4 --steps 1500 --out sweep.csv
    physswarm sweep light --grid p=0,8 --substrate lattice,physics --seeds 1-5 --out both.csv

Runs go through the run store and the executor (`physswarm.batch.store`, `physswarm.batch.executor`):
runs already stored are not run again, so an interrupted sweep started again runs only what
is missing. At the end a table gives, per grid point and substrate, its controller, the median
steps to the light and the means of the other figures over the seeds, and the physics-to-
lattice ratio of median steps to the light where both ran: the two substrates side by side on
the same seeds. (Controllers side by side, with quartiles and intervals: `physswarm compare`.)
"""

from __future__ import annotations

import csv
import io
import itertools
from math import nan
from pathlib import Path

import numpy as np

from physswarm.core import registry
from physswarm.core.specfile import LARGEST_SEED, MOST_SEEDS
from physswarm.scenario import world as worlds
from physswarm.batch.executor import Executor, execute
from physswarm.core.files import write_atomic
from physswarm.core.metrics import mean_of
from physswarm.batch.store import RunKey, Store

#: Summary fields written for each run, after the grid keys and the seed.
FIELDS = ("steps_run", "steps_to_light", "modules_initial", "active_final", "dormant_final",
          "failed_final", "groups_final", "large_groups_final", "small_groups_final",
          "shape_index_mean", "shape_raw_mean", "moves_per_step", "moves_started_per_step",
          "steps_since_move_final", "longest_stall")


def parse_grid(texts: list[str]) -> dict[str, list]:
    """``KEY=V1,V2,...`` -> {KEY: [V1, V2, ...]} with values parsed as in ``--set``; a key or
    a value given twice is an error naming it."""
    grid = {}
    for text in texts:
        key, sep, values = text.partition("=")
        if not sep or not values:
            raise worlds.WorldError(f"--grid '{text}' is not KEY=V1,V2,...")
        if key.strip() in grid:
            raise worlds.WorldError(f"--grid '{key.strip()}' is given twice: list all its "
                                    f"values in one --grid")
        grid[key.strip()] = [worlds.parse_override(f"{key}={v}")[1] for v in values.split(",")]
        _once(grid[key.strip()], f"--grid '{text}'", "value")
    return grid


def _once(items: list, option: str, what: str) -> None:
    """Refuses a list that names an item twice (it would run the same thing twice)."""
    shown = [repr(item) for item in items]
    if twice := next((i for i, item in zip(items, shown) if shown.count(item) > 1), None):
        raise worlds.WorldError(f"{option} gives the {what} {twice} twice: give each once")


def parse_seeds(text: str) -> list[int]:
    """``0-4`` or ``1,5,9`` -> list of seeds: at most `MOST_SEEDS` of them, each a 32-bit
    seed, none twice."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            bounds = [lo, hi]
        else:
            bounds = [int(v) for v in text.split(",")]
    except ValueError:
        raise worlds.WorldError(f"--seeds '{text}' is not a range like 0-4 or a list like 1,5,9") from None
    if not bounds or min(bounds) < 0 or max(bounds) > LARGEST_SEED:
        raise worlds.WorldError(f"--seeds '{text}' must name seeds 0..{LARGEST_SEED}")
    count = max(bounds[1] - bounds[0] + 1, 0) if "-" in text else len(bounds)
    if not 1 <= count <= MOST_SEEDS:
        raise worlds.WorldError(f"--seeds '{text}' must name 1..{MOST_SEEDS} seeds, not {count}")
    seeds = list(range(bounds[0], bounds[1] + 1)) if "-" in text else bounds
    _once(seeds, f"--seeds '{text}'", "seed")
    return seeds


def parse_substrates(text: str, simulated: bool = True) -> list[str]:
    """``lattice,physics`` -> ["lattice", "physics"]: registered names (only those physswarm
    steps itself, if `simulated`; else also one that runs elsewhere, the published program)
    or ``module:NAME``."""
    allowed = sorted(registry.simulated_substrates() if simulated
                     else registry.known_substrates())
    names = [name.strip() for name in text.split(",")]
    _once(names, f"--substrate '{text}'", "substrate")
    for name in names:
        try:
            backend = registry.substrate(name) if name in allowed or ":" in name else None
        except registry.SubstrateError as exc:
            raise worlds.WorldError(f"--substrate '{name}': {exc}") from None
        if backend is None or (simulated and backend.build is None):
            raise worlds.WorldError(f"--substrate '{name}' is not one of {', '.join(allowed)}")
    return names


def plan(world_name: str, grid: dict[str, list], seeds: list[int],
         substrates=(registry.DEFAULT_SUBSTRATE,), steps: int | None = None, overrides=(),
         program: Path | None = None) -> list[RunKey]:
    """The run key of every grid point, substrate and seed; every combination is validated
    before anything runs, so bad input runs nothing. A substrate whose runs take a file (the
    published program, `physswarm.substrates.program`) runs the file `program`."""
    if steps is not None and "steps" in grid:
        raise worlds.WorldError("give 'steps' either in --grid or as --steps, not both")
    if clash := [k for k in map(lambda o: worlds.parse_override(o)[0], overrides) if k in grid]:
        raise worlds.WorldError(f"world key '{clash[0]}' is given both by --set and by "
                                f"--grid: give it in one of them")
    takes_file = [s for s in substrates if registry.substrate(s).takes_file]
    if bool(takes_file) != (program is not None):
        raise worlds.WorldError("--substrate program needs --program PROGRAM.js, and "
                                "--program needs --substrate program")
    points = [[*overrides, *(f"{k}={worlds.toml_value(v)}" for k, v in zip(grid, p))]
              for p in itertools.product(*grid.values())]
    plans = [(worlds.load(world_name, sets), sets) for sets in points]
    for substrate in takes_file:
        if (check := registry.substrate(substrate).check_plan) is not None:
            check(program, plans)
    return [RunKey.of(world, substrate, seed, steps=steps,
                      program=program if substrate in takes_file else None)
            for world, _ in plans for substrate in substrates for seed in seeds]


def sweep(world_name: str, grid: dict[str, list], seeds: list[int], out: Path,
          substrates=(registry.DEFAULT_SUBSTRATE,), steps: int | None = None, overrides=(),
          store: Store | None = None, executor: Executor = Executor(),
          progress: bool | None = None, program: Path | None = None) -> list[dict]:
    """Run every grid point on every substrate for every seed (those not already in the
    store), then write one CSV row per run to `out`, labelled with the values it ran with.

    Raises `BatchInterrupted` if stopped; the finished runs stay in the store and a rerun of
    the same sweep runs only the others."""
    keys = plan(world_name, grid, seeds, substrates, steps, overrides, program)
    store = store or Store()
    execute(keys, store, executor, progress=progress, label=f"sweep {world_name}")
    rows = []
    for key in keys:
        summary = store.get(key).summary
        rows.append({"controller": run_controller(key),  # a grid's own value of it wins
                     **{k: key.params[k] for k in grid}, "substrate": key.substrate,
                     "seed": key.seed, **{f: summary.get(f) for f in FIELDS}})
    buffer = io.StringIO()
    named = [] if "controller" in grid else ["controller"]  # else a grid column names it
    writer = csv.DictWriter(buffer, fieldnames=[*grid, "substrate", *named, "seed", *FIELDS],
                            lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_atomic(out, buffer.getvalue())
    return rows


def run_controller(key: RunKey) -> str:
    """The label of the controller a run's modules ran (`registry.controller_label`); "-" on
    a substrate that runs a program of its own (the published program)."""
    if registry.substrate(key.substrate).build is None:
        return "-"
    return registry.controller_label(key.params["controller"])


def table(rows: list[dict], keys: list[str]) -> str:
    """Per grid point and substrate: its controller, runs that reached the light, median steps
    to it, means of shape index, moves completed and started per step and large groups; and
    the physics / lattice step ratio."""
    width = max([10, *(len(r["controller"]) for r in rows)])
    lines = [f"{'point':24s} {'substrate':9s} {'controller':{width}s} {'light':>6s} "
             f"{'median steps':>12s} {'mean shape':>10s} {'mean moves/step':>15s} "
             f"{'mean started':>12s} {'mean groups>3':>13s}"]
    medians = {}
    for point, group in itertools.groupby(rows, key=lambda r: tuple(r[k] for k in keys)):
        label = ", ".join(f"{k}={v}" for k, v in zip(keys, point))
        for substrate, runs in itertools.groupby(list(group), key=lambda r: r["substrate"]):
            runs = list(runs)
            reached = [r["steps_to_light"] for r in runs if r["steps_to_light"] is not None]
            median = float(np.median(reached)) if reached else None
            medians[point, substrate] = median
            lines.append(
                f"{label:24s} {substrate:9s} {runs[0]['controller']:{width}s} "
                f"{len(reached):>2d}/{len(runs):<3d} "
                f"{'-' if median is None else f'{median:.0f}':>12s} "
                f"{mean_of(runs, 'shape_index_mean', nan):10.3f} "
                f"{mean_of(runs, 'moves_per_step', nan):15.1f} "
                f"{mean_of(runs, 'moves_started_per_step', nan):12.1f} "
                f"{mean_of(runs, 'large_groups_final', nan):13.1f}")
        lattice, physics = medians.get((point, "lattice")), medians.get((point, "physics"))
        if lattice and physics:
            lines.append(f"{label:24s} physics / lattice median steps to the light: "
                         f"{physics / lattice:.2f}")
    return "\n".join(lines)
