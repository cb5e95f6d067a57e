"""Robustness curves: how far each claim survives one imperfection of the hardware.

    physswarm robustness --imperfection msg_success_rate --levels 1,0.9,0.75,0.5,0.25 \\
        --world light,wall_gap5,growth --substrate lattice,physics --seeds 0-4 \\
        --steps 4000,growth=400 --out robustness/

sweeps one hardware key (`physswarm.hardware.imperfect.KEYS`) over levels on every world and substrate,
with one controller (``--controller``, the world key), and writes per level the fraction of
seeds that reach the light, the median steps to it (of those that do), the mean shape index,
the mean numbers of groups and of active modules at the end, and the seeds that hold (their
largest group at the end at least `HOLDS_SHARE` of the modules left), as
``robustness-KEY-CONTROLLER.csv`` and ``-breaks.csv``; ``robustness-KEY.png`` draws the curves
of every controller whose CSV is in the folder. The runs go through the run store and the
executor (`physswarm.batch.sweep.plan`, `physswarm.batch.executor.execute`): a run already stored is never
run again, and an interrupted sweep started again runs only what is missing. `compare` tests,
point by point, whether one controller holds in more seeds than another.
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np
from scipy.stats import fisher_exact

from physswarm.analysis import verdicts

from physswarm.batch import sweep as batch
from physswarm.hardware import imperfect as hardware
from physswarm.scenario import world as worlds
from physswarm.batch.executor import Executor, execute
from physswarm.core.files import replacing, write_atomic
from physswarm.core import registry
from physswarm.core.metrics import HOLDS_SHARE, holds, mean_of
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
COLUMNS = ("imperfection", "level", "world", "substrate", "controller", "stop_at_light", "seeds",
           "light", "reached", "fraction_reached", "median_steps_to_light", "shape_index_mean",
           "groups_final_mean", "large_groups_final_mean", "one_group_fraction",
           "modules_initial", "active_final_mean", "failed_final_mean", "holds", "holds_fraction",
           "largest_group_share_mean")
#: The summary fields the rows read beyond those every run has had (`Store.get` refuses a
#: stored run without them).
NEEDS = ("largest_group_share_final",)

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
    "holds": (lambda row, perfect: row["holds_fraction"] >= HOLDS_FRACTION, None),
}
BREAK_COLUMNS = ("imperfection", "controller", "world", "substrate", "claim", "holds_to",
                 "breaks_at")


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


def run_overrides(overrides=(), controller: str | None = None,
                  fixed_length: bool = False) -> list[str]:
    """The world overrides of a sweep's runs: `overrides`, the `controller` (None: the
    world's own, or a ``--set controller=...``) and, with `fixed_length`, every run going its
    full steps (``stop_at_light = false``), as the hold criterion reads a run at its end."""
    given = {worlds.parse_override(text)[0] for text in overrides}
    if controller is not None and "controller" in given:
        raise worlds.WorldError("--set controller=... and --controller: give the controller "
                                "once, as --controller NAME")
    if fixed_length and "stop_at_light" in given:
        raise worlds.WorldError("--set stop_at_light=... and --fixed-length: give one of them")
    chosen = [] if controller is None else [f"controller={worlds.toml_value(controller)}"]
    return [*overrides, *chosen, *(["stop_at_light=false"] if fixed_length else [])]


def plan(imperfection: str, levels: list, world_names, substrates, seeds,
         caps: dict[str, int] = DEFAULT_CAPS, overrides=(), controller: str | None = None,
         fixed_length: bool = False) -> dict[tuple[str, object], list[RunKey]]:
    """(world, level) -> the run keys of every substrate and seed, each run capped at the
    world's cap in `caps` (see `parse_caps`), or at its own steps if fewer; run by
    `controller` (None: the world's), to the end with `fixed_length` (`run_overrides`)."""
    if imperfection in [worlds.parse_override(text)[0] for text in overrides]:
        raise worlds.WorldError(f"--set {imperfection}=... and --imperfection {imperfection}: "
                                f"the sweep sets it at each level; give it in one of them")
    if twice := [name for name in world_names if list(world_names).count(name) > 1]:
        raise worlds.WorldError(f"--world names '{twice[0]}' twice")
    overrides = run_overrides(overrides, controller, fixed_length)
    keys = {}
    for name in world_names:
        steps = min(caps.get(name, caps[""]), worlds.load(name, overrides).steps)
        for level in levels:
            keys[name, level] = batch.plan(name, {imperfection: [level]}, seeds, substrates,
                                           steps, overrides)
    return keys


def curves(imperfection: str, levels: list, world_names, substrates, seeds, out: Path,
           caps: dict[str, int] = DEFAULT_CAPS, overrides=(), store: Store | None = None,
           executor: Executor = Executor(), progress: bool | None = None,
           controller: str | None = None, fixed_length: bool = False) -> list[dict]:
    """Run what is missing, then write DIR/robustness-KEY-CONTROLLER.csv and -breaks.csv
    (`stem`), and DIR/robustness-KEY.png with the curves of every controller whose CSV is in
    DIR (`read_curves`); returns the rows."""
    planned = plan(imperfection, levels, world_names, substrates, seeds, caps, overrides,
                   controller, fixed_length)
    store = store or Store()
    execute([key for keys in planned.values() for key in keys], store, executor,
            progress=progress, label=f"robustness {imperfection}")
    rows = []
    for (name, level), keys in planned.items():
        for substrate in substrates:
            runs = [store.get(key, NEEDS).summary for key in keys if key.substrate == substrate]
            rows.append(_row(imperfection, level, name, substrate, runs))
    out.mkdir(parents=True, exist_ok=True)
    name = stem(imperfection, rows[0]["controller"])
    write_atomic(out / f"{name}.csv", _csv(rows, COLUMNS))
    write_atomic(out / f"{name}-breaks.csv", _csv(breaks(rows), BREAK_COLUMNS))
    draw(read_curves(out, imperfection), imperfection, out / f"robustness-{imperfection}.png")
    return rows


def stem(imperfection: str, controller: str) -> str:
    """``robustness-KEY-CONTROLLER``: the name of a sweep's files, without the ending (the
    controller's label with anything but letters, digits, ``_`` and ``.`` made ``_``)."""
    return f"robustness-{imperfection}-{_in_name(controller)}"


def compare_name(a: str, b: str) -> str:
    """The comparison's CSV file name, ``robustness-compare-A-B.csv``."""
    return f"robustness-compare-{_in_name(a)}-{_in_name(b)}.csv"


def _in_name(label: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.]+", "_", label)


#: The columns of a curves CSV that hold text; the others are numbers (or empty).
TEXT_COLUMNS = ("imperfection", "world", "substrate", "controller")


def read_curves(folder: Path, imperfection: str | None = None) -> list[dict]:
    """The rows of every curves CSV in `folder` (``robustness-*.csv`` with the `COLUMNS`;
    one written before the controller column is not read), of `imperfection` if given,
    numbers as numbers; in the order of the files' names."""
    rows = []
    for path in sorted(folder.glob("robustness-*.csv")):
        with open(path, newline="") as fh:
            found = list(csv.DictReader(fh))
        if not found or not set(COLUMNS) <= set(found[0]):
            continue
        rows += [{k: v if k in TEXT_COLUMNS or v == "" else _number(v) for k, v in r.items()}
                 for r in found if imperfection in (None, r["imperfection"])]
    return rows


def _number(text: str) -> int | float:
    try:
        return int(text)
    except ValueError:
        return float(text)


def breaks(rows: list[dict]) -> list[dict]:
    """Per world, substrate and claim (`CLAIMS`): the last level of the sweep, from perfect
    hardware on, up to which the claim holds (`holds_to`, "" if it fails with perfect
    hardware) and the first at which it does not (`breaks_at`, "" if it holds at every level).
    A sweep without the perfect level has no reference: nothing is returned."""
    out = []
    lines = dict.fromkeys((r["imperfection"], r["controller"], r["world"], r["substrate"])
                          for r in rows)
    for imperfection, controller, world, substrate in lines:
        mine = [r for r in rows if (r["imperfection"], r["controller"], r["world"],
                                    r["substrate"]) == (imperfection, controller, world, substrate)]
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
            out.append({"imperfection": imperfection, "controller": controller, "world": world,
                        "substrate": substrate, "claim": claim,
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
    held = sum(holds(r) for r in runs)
    return {
        "imperfection": imperfection, "level": level, "world": world, "substrate": substrate,
        "controller": registry.controller_label(runs[0]["params"]["controller"]),
        "stop_at_light": int(runs[0]["params"]["stop_at_light"]), "seeds": len(runs),
        "light": int(light), "reached": len(reached) if light else "",
        "fraction_reached": len(reached) / len(runs) if light else "",
        "median_steps_to_light": float(np.median(reached)) if reached else "",
        "shape_index_mean": mean_of(runs, "shape_index_mean", ""),
        "groups_final_mean": mean_of(runs, "groups_final", ""),
        "large_groups_final_mean": mean_of(runs, "large_groups_final", ""),
        "one_group_fraction": sum(r["groups_final"] == 1 for r in runs) / len(runs),
        "modules_initial": runs[0]["modules_initial"],
        "active_final_mean": mean_of(runs, "active_final", ""),
        "failed_final_mean": mean_of(runs, "failed_final", ""),
        "holds": held, "holds_fraction": held / len(runs),
        "largest_group_share_mean": mean_of(runs, "largest_group_share_final", ""),
    }


#: Physics as wide hollow squares under the lattice's small dots, so that where the two
#: substrates give the same value both stay visible; any other substrate plain triangles.
MARKERS = {"physics": dict(marker="s", ms=9, mfc="none", lw=2.2, zorder=2),
           "lattice": dict(marker="o", ms=4, lw=1, zorder=3)}
OTHER_MARKER = dict(marker="^", ms=6, lw=1.5, zorder=4)
#: A line style per controller, in the order their CSVs come (the first solid).
CONTROLLER_LINES = ("-", "--", ":", "-.")
PANELS = (("fraction_reached", "fraction of seeds reaching the light"),
          ("median_steps_to_light", "median steps to the light"),
          ("shape_index_mean", "mean shape index"),
          ("groups_final_mean", "groups at the end (mean)"),
          ("active_final_mean", "active modules at the end (mean)"),
          ("holds_fraction", f"fraction of seeds holding (largest group >= {HOLDS_SHARE:g} "
                             f"of those left)"))


def draw(rows: list[dict], imperfection: str, out: Path) -> Path:
    """Six panels against the level (`PANELS`): fraction reaching the light, median steps to
    it, mean shape index, mean groups and active modules at the end, fraction of seeds that
    hold; one line per world, substrate and controller (a colour per world and substrate, a
    marker per substrate, a line style per controller), and the legend beside them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(18, 8), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    places = fig.subplots(2, 4, sharex=True).ravel()
    axes, legend_place = [*places[:3], *places[4:7]], places[3]
    places[7].axis("off")
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    pairs = list(dict.fromkeys((r["world"], r["substrate"]) for r in rows))
    lines = dict.fromkeys((r["world"], r["substrate"], r["controller"]) for r in rows)
    for world, substrate, controller in lines:
        mine = [r for r in rows
                if (r["world"], r["substrate"], r["controller"]) == (world, substrate, controller)]
        style = {**MARKERS.get(substrate, OTHER_MARKER),
                 "ls": CONTROLLER_LINES[controllers.index(controller) % len(CONTROLLER_LINES)],
                 "color": f"C{pairs.index((world, substrate)) % 10}",
                 "label": f"{world} ({substrate}, {controller})"}
        for ax, (column, _) in zip(axes, PANELS):
            points = [(r["level"], r[column]) for r in mine if r[column] != ""]
            if points:
                ax.plot(*zip(*points), **style)
    for ax, (_, title) in zip(axes, PANELS):
        ax.set_title(title, fontsize="medium")
        ax.grid(True, lw=0.4, alpha=0.5)
    for ax in axes[3:]:
        ax.set_xlabel(imperfection)
    for ax in (axes[0], axes[5]):
        ax.set_ylim(-0.05, 1.05)
    legend_place.axis("off")
    # every line has a shape index
    legend_place.legend(*axes[2].get_legend_handles_labels(), loc="center")
    seeds = max(r["seeds"] for r in rows)
    fig.suptitle(f"Robustness to {imperfection} ({seeds} seeds per point; "
                 f"{', '.join(controllers)})")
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
    lines = [f"{rows[0]['controller']}:" if rows else "",
             f"{'level':>8s} {'world':10s} {'substrate':9s} {'light':>6s} {'median':>7s} "
             f"{'shape':>6s} {'groups':>6s} {'failed':>6s} {'holds':>6s}"]
    for r in rows:
        light = f"{r['reached']}/{r['seeds']}" if r["light"] else "-"
        median = r["median_steps_to_light"]
        lines.append(f"{r['level']!s:>8s} {r['world']:10s} {r['substrate']:9s} {light:>6s} "
                     f"{'-' if median == '' else f'{median:.0f}':>7s} "
                     f"{r['shape_index_mean']:6.3f} {r['groups_final_mean']:6.2f} "
                     f"{r['failed_final_mean']:6.1f} {r['holds']:>2d}/{r['seeds']:<3d}")
    return "\n".join(lines)


# --- two controllers' curves, point by point ---------------------------------------------------

POINT = ("imperfection", "level", "world", "substrate")
COMPARE_COLUMNS = (*POINT, "controller_a", "holds_a", "seeds_a", "controller_b", "holds_b",
                   "seeds_b", "p", "adjusted_p")


def compare(rows: list[dict], a: str, b: str) -> list[dict]:
    """For each point (imperfection, level, world, substrate) of `rows` (`read_curves`) that
    both controllers `a` and `b` ran: the one-sided Fisher exact p that `a` holds in more
    seeds than `b` (`holds` of `seeds`), adjusted by Holm over every point compared. A point
    whose two sweeps stop differently (one with ``--fixed-length``) is an error."""
    if a == b:
        raise worlds.WorldError(f"--controller '{a}' is given twice: compare two controllers")
    found = {(*(r[c] for c in POINT), r["controller"]): r for r in rows}
    points = [p for p in dict.fromkeys(k[:-1] for k in found if k[-1] == a) if (*p, b) in found]
    if not points:
        ran = sorted({r["controller"] for r in rows})
        raise worlds.WorldError(f"no point of the curves was run by both '{a}' and '{b}' (the "
                                f"CSVs are of {', '.join(ran) or 'no controller'})")
    out = []
    for point in points:
        mine, theirs = found[(*point, a)], found[(*point, b)]
        if mine["stop_at_light"] != theirs["stop_at_light"]:
            raise worlds.WorldError(f"at {', '.join(map(str, point))} one controller's runs stop "
                                    f"at the light and the other's do not (--fixed-length): "
                                    f"sweep both alike")
        table = [[mine["holds"], mine["seeds"] - mine["holds"]],
                 [theirs["holds"], theirs["seeds"] - theirs["holds"]]]
        out.append({**dict(zip(POINT, point)), "controller_a": a, "holds_a": mine["holds"],
                    "seeds_a": mine["seeds"], "controller_b": b, "holds_b": theirs["holds"],
                    "seeds_b": theirs["seeds"],
                    "p": float(fisher_exact(table, alternative="greater").pvalue)})
    for row, adjusted in zip(out, verdicts.holm([r["p"] for r in out])):
        row["adjusted_p"] = float(adjusted)
    return out


def compare_csv(found: list[dict]) -> str:
    return _csv(found, COMPARE_COLUMNS)


def compare_table(found: list[dict]) -> str:
    """`compare` as aligned text, with a line saying what the p's are."""
    a, b = found[0]["controller_a"], found[0]["controller_b"]
    header = ("imperfection", "level", "world", "substrate", f"{a} holds", f"{b} holds", "p",
              "adj. p")
    body = [(r["imperfection"], f"{r['level']:g}", r["world"], r["substrate"],
             f"{r['holds_a']}/{r['seeds_a']}", f"{r['holds_b']}/{r['seeds_b']}",
             f"{r['p']:.3g}", f"{r['adjusted_p']:.3g}") for r in found]
    widths = [max(len(x) for x in column) for column in zip(header, *body)]
    lines = ["  ".join(f"{cell:{w}s}" for cell, w in zip(line, widths)).rstrip()
             for line in [header, *body]]
    lines.append(f"a seed holds when its largest group at the end is at least {HOLDS_SHARE:g} of "
                 f"the modules left; one-sided Fisher exact p that {a} holds in more seeds than "
                 f"{b}, adjusted by Holm over the {len(found)} points")
    return "\n".join(lines)
