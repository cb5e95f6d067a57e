"""Robustness curves: how far each claim survives one imperfection of the hardware.

    physswarm robustness --imperfection msg_success_rate --levels 1,0.9,0.75,0.5,0.25 \\
        --world light,wall_gap5,growth --substrate lattice,physics --seeds 0-4 \\
        --steps 4000,growth=400 --out robustness/

sweeps one hardware key (`physswarm.hardware.imperfect.KEYS`) over levels on every world and substrate,
and writes per level the fraction of seeds that reach the light, the median steps to it (of
those that do), the mean shape index and the mean numbers of groups and of active modules at
the end, as
``robustness-KEY.csv`` and ``robustness-KEY.png``. The runs go through the run store and the
executor (`physswarm.batch.sweep.plan`, `physswarm.batch.executor.execute`): a run already stored is never
run again, and an interrupted sweep started again runs only what is missing.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from physswarm.batch import sweep as batch
from physswarm.hardware import imperfect as hardware
from physswarm.scenario import world as worlds
from physswarm.batch.executor import Executor, execute
from physswarm.core.files import replacing, write_atomic
from physswarm.core.metrics import mean_of
from physswarm.batch.store import RunKey, Store

#: Levels swept when none are given, from perfect to clearly broken on the light case.
DEFAULT_LEVELS: dict[str, list] = {
    "msg_success_rate": [1.0, 0.9, 0.75, 0.5, 0.25],
    "face_miss_rate": [0.0, 0.05, 0.1, 0.2, 0.4],
    "face_phantom_rate": [0.0, 0.05, 0.1, 0.2, 0.4],
    "light_noise": [0, 15, 30, 60, 90],
    "light_flip_rate": [0.0, 0.1, 0.2, 0.3, 0.5],
    "thrust_factor_sd": [0.0, 0.1, 0.2, 0.3, 0.5],
    "thrust_bias": [0, 5, 10, 20, 40],
    "thrust_noise": [0, 10, 20, 45, 90],
    "skip_rate": [0.0, 0.1, 0.2, 0.4, 0.6],
    "failure_rate": [0.0, 3e-5, 1e-4, 3e-4, 1e-3],
}
#: Run length caps when none are given, by world ("": every world not named); a world's own
#: `steps` is used when it is shorter. Growth is counted at step 400, where the battery's
#: claim that the group grows reads it: its full 1200 steps end with ~1100 disks.
DEFAULT_CAPS = {"": 4000, "growth": 400}
DEFAULT_WORLDS = ("light", "wall_gap5", "growth")
COLUMNS = ("imperfection", "level", "world", "substrate", "seeds", "light", "reached",
           "fraction_reached", "median_steps_to_light", "shape_index_mean", "groups_final_mean",
           "large_groups_final_mean", "one_group_fraction", "modules_initial", "active_final_mean",
           "failed_final_mean")

#: A claim holds at a level when at least this fraction of the seeds meet it (4 of 5).
HOLDS_FRACTION = 0.8
#: "round": the mean shape index at most this far above perfect hardware's (p = 0 puts it
#: 0.2 above p = 8 on disks).
SHAPE_MARGIN = 0.1
#: "grows": the active modules gain at least this share of what they gain with perfect hardware.
GROWTH_SHARE = 0.5
#: What each claim asks of a row, given the row of perfect hardware; which worlds it is for
#: (True: with light, False: without, None: all).
CLAIMS = {
    "reaches the light": (lambda row, perfect: row["fraction_reached"] >= HOLDS_FRACTION, True),
    "one group": (lambda row, perfect: row["one_group_fraction"] >= HOLDS_FRACTION, None),
    "round": (lambda row, perfect: row["shape_index_mean"]
              <= perfect["shape_index_mean"] + SHAPE_MARGIN, True),
    "grows": (lambda row, perfect: row["active_final_mean"] - row["modules_initial"]
              >= GROWTH_SHARE * (perfect["active_final_mean"] - perfect["modules_initial"]), False),
}
BREAK_COLUMNS = ("imperfection", "world", "substrate", "claim", "holds_to", "breaks_at")


def parse_imperfections(text: str) -> list[str]:
    """``msg_success_rate,failure_rate`` -> the hardware keys named (each checked)."""
    names = [name.strip() for name in text.split(",")]
    if twice := [name for name in names if names.count(name) > 1]:
        raise worlds.WorldError(f"--imperfection '{text}' names '{twice[0]}' twice")
    for name in names:
        if name not in DEFAULT_LEVELS:
            raise worlds.WorldError(f"--imperfection '{name}' is not one of "
                                    f"{', '.join(DEFAULT_LEVELS)}")
    return names


def parse_levels(imperfection: str, text: str | None) -> list:
    """``1,0.9,0.5`` -> levels of `imperfection` (its `DEFAULT_LEVELS` when None); `plan`
    checks each against the key's range, as a world key."""
    if text is None:
        return DEFAULT_LEVELS[imperfection]
    return batch.parse_grid([f"{imperfection}={text}"])[imperfection]


def parse_caps(text: str | None, world_names=()) -> dict[str, int]:
    """``3000,growth=800`` -> {"": 3000, "growth": 800}: caps on the runs' steps, a bare number
    for every world without a cap of its own; each replaces that entry of DEFAULT_CAPS. A
    world named must be one of `world_names`."""
    caps = dict(DEFAULT_CAPS)
    for item in [] if text is None else text.split(","):
        name, _, value = (part.strip() for part in item.rpartition("="))
        if not value.isdigit() or int(value) < 1:
            raise worlds.WorldError(f"--steps '{item}' is not a whole number of steps >= 1, "
                                    "or WORLD=steps")
        if name and name not in world_names:
            raise worlds.WorldError(f"--steps '{item}' names a world not swept "
                                    f"({', '.join(world_names)})")
        caps[name] = int(value)
    return caps


def plan(imperfection: str, levels: list, world_names, substrates, seeds,
         caps: dict[str, int] = DEFAULT_CAPS, overrides=()) -> dict[tuple[str, object], list[RunKey]]:
    """(world, level) -> the run keys of every substrate and seed, each run capped at the
    world's cap in `caps` (see `parse_caps`), or at its own steps if fewer."""
    if imperfection in [worlds.parse_override(text)[0] for text in overrides]:
        raise worlds.WorldError(f"--set {imperfection}=... and --imperfection {imperfection}: "
                                f"the sweep sets it at each level; give it in one of them")
    if twice := [name for name in world_names if list(world_names).count(name) > 1]:
        raise worlds.WorldError(f"--world names '{twice[0]}' twice")
    keys = {}
    for name in world_names:
        steps = min(caps.get(name, caps[""]), worlds.load(name, overrides).steps)
        for level in levels:
            keys[name, level] = batch.plan(name, {imperfection: [level]}, seeds, substrates,
                                           steps, overrides)
    return keys


def curves(imperfection: str, levels: list, world_names, substrates, seeds, out: Path,
           caps: dict[str, int] = DEFAULT_CAPS, overrides=(), store: Store | None = None,
           executor: Executor = Executor(), progress: bool | None = None) -> list[dict]:
    """Run what is missing, then write DIR/robustness-KEY.csv and .png; returns the rows."""
    planned = plan(imperfection, levels, world_names, substrates, seeds, caps, overrides)
    store = store or Store()
    execute([key for keys in planned.values() for key in keys], store, executor,
            progress=progress, label=f"robustness {imperfection}")
    rows = []
    for (name, level), keys in planned.items():
        for substrate in substrates:
            runs = [store.get(key).summary for key in keys if key.substrate == substrate]
            rows.append(_row(imperfection, level, name, substrate, runs))
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / f"robustness-{imperfection}.csv", _csv(rows, COLUMNS))
    write_atomic(out / f"robustness-{imperfection}-breaks.csv", _csv(breaks(rows), BREAK_COLUMNS))
    draw(rows, imperfection, out / f"robustness-{imperfection}.png")
    return rows


def breaks(rows: list[dict]) -> list[dict]:
    """Per world, substrate and claim (`CLAIMS`): the last level of the sweep, from perfect
    hardware on, up to which the claim holds (`holds_to`, "" if it fails with perfect
    hardware) and the first at which it does not (`breaks_at`, "" if it holds at every level).
    A sweep without the perfect level has no reference: nothing is returned."""
    out = []
    lines = dict.fromkeys((r["imperfection"], r["world"], r["substrate"]) for r in rows)
    for imperfection, world, substrate in lines:
        mine = [r for r in rows if (r["imperfection"], r["world"], r["substrate"])
                == (imperfection, world, substrate)]
        perfect_level = hardware.KEYS[imperfection].default
        start = next((i for i, r in enumerate(mine) if r["level"] == perfect_level), None)
        if start is None:
            continue
        ladder = mine[start:]
        for claim, (holds, with_light) in CLAIMS.items():
            if with_light is not None and with_light != bool(ladder[0]["light"]):
                continue
            kept = [holds(r, ladder[0]) for r in ladder]
            broken = kept.index(False) if False in kept else len(ladder)
            out.append({"imperfection": imperfection, "world": world, "substrate": substrate,
                        "claim": claim,
                        "holds_to": ladder[broken - 1]["level"] if broken > 0 else "",
                        "breaks_at": ladder[broken]["level"] if broken < len(ladder) else ""})
    return out


def _csv(rows: list[dict], columns) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def _row(imperfection: str, level, world: str, substrate: str, runs: list[dict]) -> dict:
    light = bool(runs[0]["params"]["light"])
    reached = [r["steps_to_light"] for r in runs if r["steps_to_light"] is not None]
    return {
        "imperfection": imperfection, "level": level, "world": world, "substrate": substrate,
        "seeds": len(runs), "light": int(light), "reached": len(reached) if light else "",
        "fraction_reached": len(reached) / len(runs) if light else "",
        "median_steps_to_light": float(np.median(reached)) if reached else "",
        "shape_index_mean": mean_of(runs, "shape_index_mean", ""),
        "groups_final_mean": mean_of(runs, "groups_final", ""),
        "large_groups_final_mean": mean_of(runs, "large_groups_final", ""),
        "one_group_fraction": sum(r["groups_final"] == 1 for r in runs) / len(runs),
        "modules_initial": runs[0]["modules_initial"],
        "active_final_mean": mean_of(runs, "active_final", ""),
        "failed_final_mean": mean_of(runs, "failed_final", ""),
    }


#: Physics as wide hollow squares under the lattice's small dots on a dashed line, so that
#: where the two substrates give the same value both stay visible; any other substrate plain.
LINE_STYLES = {"physics": dict(marker="s", ms=9, mfc="none", ls="-", lw=2.2, zorder=2),
               "lattice": dict(marker="o", ms=4, ls="--", lw=1, zorder=3)}
OTHER_LINE = dict(marker="^", ms=6, ls=":", lw=1.5, zorder=4)


def draw(rows: list[dict], imperfection: str, out: Path) -> Path:
    """Five panels against the level: fraction reaching the light, median steps to it, mean
    shape index, mean groups and active modules at the end; one line per world and
    substrate, and the legend in the sixth place."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(14, 8), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    *axes, legend_place = fig.subplots(2, 3, sharex=True).ravel()
    panels = (("fraction_reached", "fraction of seeds reaching the light"),
              ("median_steps_to_light", "median steps to the light"),
              ("shape_index_mean", "mean shape index"),
              ("groups_final_mean", "groups at the end (mean)"),
              ("active_final_mean", "active modules at the end (mean)"))
    lines = dict.fromkeys((r["world"], r["substrate"]) for r in rows)
    for i, (world, substrate) in enumerate(lines):
        mine = [r for r in rows if (r["world"], r["substrate"]) == (world, substrate)]
        style = {**LINE_STYLES.get(substrate, OTHER_LINE), "color": f"C{i % 10}",
                 "label": f"{world} ({substrate})"}
        for ax, (column, _) in zip(axes, panels):
            points = [(r["level"], r[column]) for r in mine if r[column] != ""]
            if points:
                ax.plot(*zip(*points), **style)
    seeds = max(r["seeds"] for r in rows)
    for ax, (_, title) in zip(axes, panels):
        ax.set_title(title, fontsize="medium")
        ax.grid(True, lw=0.4, alpha=0.5)
    axes[2].xaxis.set_tick_params(labelbottom=True)  # above the legend, not another panel
    for ax in axes[2:]:
        ax.set_xlabel(imperfection)
    axes[0].set_ylim(-0.05, 1.05)
    legend_place.axis("off")
    # every line has a shape index
    legend_place.legend(*axes[2].get_legend_handles_labels(), loc="center")
    fig.suptitle(f"Robustness to {imperfection} ({seeds} seeds per point)")
    with replacing(Path(out), ".tmp.png") as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    return out


def breaks_table(found: list[dict]) -> str:
    """`breaks` as aligned text, for the terminal."""
    lines = [f"{'world':10s} {'substrate':9s} {'claim':18s} {'holds to':>9s} {'breaks at':>9s}"]
    for b in found:
        holds_to = "-" if b["holds_to"] == "" else f"{b['holds_to']:g}"
        breaks_at = "never" if b["breaks_at"] == "" else f"{b['breaks_at']:g}"
        lines.append(f"{b['world']:10s} {b['substrate']:9s} {b['claim']:18s} {holds_to:>9s} "
                     f"{breaks_at:>9s}")
    return "\n".join(lines)


def table(rows: list[dict]) -> str:
    """The rows as aligned text, for the terminal."""
    lines = [f"{'level':>8s} {'world':10s} {'substrate':9s} {'light':>6s} {'median':>7s} "
             f"{'shape':>6s} {'groups':>6s} {'failed':>6s}"]
    for r in rows:
        light = f"{r['reached']}/{r['seeds']}" if r["light"] else "-"
        median = r["median_steps_to_light"]
        lines.append(f"{r['level']!s:>8s} {r['world']:10s} {r['substrate']:9s} {light:>6s} "
                     f"{'-' if median == '' else f'{median:.0f}':>7s} "
                     f"{r['shape_index_mean']:6.3f} {r['groups_final_mean']:6.2f} "
                     f"{r['failed_final_mean']:6.1f}")
    return "\n".join(lines)
