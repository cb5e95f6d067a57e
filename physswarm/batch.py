"""Batch runs: one world over a grid of key values and several seeds, one summary row each.

    physswarm sweep replication --grid w=0.3,0.35,0.4 --seeds 0-4 --steps 1500 --out sweep.csv

Rows are written as they finish, so an interrupted sweep keeps the runs it completed.
"""

from __future__ import annotations

import csv
import itertools
import sys
from pathlib import Path

from physswarm import world as worlds
from physswarm.run import run

#: Summary fields written for each run, after the grid keys and the seed.
FIELDS = ("steps_run", "steps_to_light", "modules_initial", "active_final", "dormant_final",
          "groups_final", "large_groups_final", "small_groups_final", "shape_index_mean",
          "shape_raw_mean", "moves_per_step")


def parse_grid(texts: list[str]) -> dict[str, list]:
    """``KEY=V1,V2,...`` -> {KEY: [V1, V2, ...]} with values parsed as in ``--set``."""
    grid = {}
    for text in texts:
        key, sep, values = text.partition("=")
        if not sep or not values:
            raise worlds.WorldError(f"--grid '{text}' is not KEY=V1,V2,...")
        grid[key.strip()] = [worlds.parse_override(f"{key}={v}")[1] for v in values.split(",")]
    return grid


def parse_seeds(text: str) -> list[int]:
    """``0-4`` or ``1,5,9`` -> list of seeds."""
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(v) for v in text.split(",")]
    except ValueError:
        raise worlds.WorldError(f"--seeds '{text}' is not a range like 0-4 or a list like 1,5,9") from None
    if not seeds or min(seeds) < 0:
        raise worlds.WorldError(f"--seeds '{text}' must name at least one seed >= 0")
    return seeds


def sweep(world_name: str, grid: dict[str, list], seeds: list[int], out: Path,
          substrate: str = "lattice", steps: int | None = None, overrides=(), echo=True) -> list[dict]:
    """Run every grid point for every seed; append one CSV row per run to `out`."""
    keys = list(grid)
    points = list(itertools.product(*grid.values()))
    # Validate every combination before the first run, so bad input writes nothing.
    plans = [worlds.load(world_name, [*overrides, *(f"{k}={_toml(v)}" for k, v in zip(keys, p))])
             for p in points]
    rows = []
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=[*keys, "seed", *FIELDS])
        writer.writeheader()
        for point, world in zip(points, plans):
            for seed in seeds:
                summary = run(world, substrate=substrate, seed=seed, steps=steps,
                              progress=False).summary
                row = {**dict(zip(keys, point)), "seed": seed, **{f: summary[f] for f in FIELDS}}
                writer.writerow(row)
                fh.flush()
                rows.append(row)
                if echo:
                    print(", ".join(f"{k}={row[k]}" for k in [*keys, "seed", "active_final",
                                                              "groups_final", "large_groups_final",
                                                              "steps_to_light"]), file=sys.stderr)
    return rows


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)
