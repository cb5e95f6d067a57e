"""`physswarm plot`: metrics of one or more runs over time, overlaid, to one PNG.

Three panels sharing the step axis: the shape index (the paper's Fig. 7C), the active and
dormant module counts, and the number of groups. Drawn with matplotlib's Agg canvas (no window,
no global backend switch). Runs are told apart by the world keys in which they differ.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from physswarm.core.metrics import read_metrics as read_rows
from physswarm.core.files import replacing

#: Default plot size in pixels (drawn at 100 dpi).
DEFAULT_PLOT_SIZE = (900, 900)
DPI = 100


def read_metrics(run_dir: Path) -> dict[str, np.ndarray]:
    """The columns of RUN_DIR/metrics.csv as arrays of floats; ValueError naming the file (and
    the line) where it is not a table of numbers or has no rows."""
    path = Path(run_dir) / "metrics.csv"
    rows = read_rows(path)
    if not rows:
        raise ValueError(f"'{path}' has no rows")
    header = list(rows[0])
    return dict(zip(header, np.array([[float(r[c]) for c in header] for r in rows]).T))


def read_summary(run_dir: Path) -> dict | None:
    """RUN_DIR/summary.json, or None when there is none."""
    path = Path(run_dir) / "summary.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except ValueError as exc:  # also a file that is not UTF-8
        raise ValueError(f"'{path}' is not a run summary: {exc}") from None


def _value_text(value) -> str:
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def run_labels(run_dirs: list[Path]) -> list[str]:
    """Short labels telling runs apart: the world, substrate, seed and world keys that differ.

    Falls back to the folder names when a summary is missing or nothing differs.
    """
    summaries = [read_summary(d) for d in run_dirs]
    names = [Path(d).name for d in run_dirs]
    if any(s is None for s in summaries):
        return names
    if len(summaries) == 1:
        s = summaries[0]
        return [f"{s['world']} ({s['substrate']}, seed {s['seed']})"]
    fields = [dict(world=s["world"], substrate=s["substrate"], seed=s["seed"],
                   **{k: v for k, v in s["params"].items() if k != "description"}) for s in summaries]
    differing = [k for k in fields[0] if len({json.dumps(f.get(k)) for f in fields}) > 1]
    if not differing:
        return names
    return [", ".join(_value_text(f[k]) if k == "world" else f"{k} = {_value_text(f[k])}"
                      for k in differing) for f in fields]


def plot_runs(run_dirs: list[Path], out: Path, size: tuple[int, int] = DEFAULT_PLOT_SIZE,
              labels: list[str] | None = None) -> Path:
    """Draw the metrics of `run_dirs` into the PNG `out` of `size` (width, height) pixels."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    labels = run_labels(run_dirs) if labels is None else labels
    metrics = [read_metrics(d) for d in run_dirs]
    fig = Figure(figsize=(size[0] / DPI, size[1] / DPI), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    shape_ax, count_ax, group_ax = fig.subplots(3, 1, sharex=True)
    for i, (m, label) in enumerate(zip(metrics, labels)):
        colour = f"C{i % 10}"
        shape_ax.plot(m["step"], m["shape_index"], color=colour, lw=1.2, label=label)
        count_ax.plot(m["step"], m["active"], color=colour, lw=1.2, label=f"{label}: active")
        if m["dormant"].any():
            count_ax.plot(m["step"], m["dormant"], color=colour, lw=1.2, ls="--",
                          label=f"{label}: dormant")
        if m.get("failed", np.zeros(1)).any():  # metrics written before failures were counted
            count_ax.plot(m["step"], m["failed"], color=colour, lw=1.2, ls=":",
                          label=f"{label}: failed")
        group_ax.step(m["step"], m["groups"], color=colour, lw=1.2, where="post", label=label)
        reached = np.flatnonzero(m["light_reached"] > 0)
        if reached.size:  # where the light was first reached
            for ax in (shape_ax, count_ax, group_ax):
                ax.axvline(m["step"][reached[0]], color=colour, lw=0.8, ls=":")
    shape_ax.set_ylabel("shape index")
    shape_ax.set_title("Shape index (1 = as compact as possible; cf. Fig. 7C)", fontsize="medium")
    count_ax.set_ylabel("modules")
    count_ax.set_title("Active (solid), dormant (dashed) and failed (dotted) modules",
                       fontsize="medium")
    group_ax.set_ylabel("groups")
    reached_any = any((m["light_reached"] > 0).any() for m in metrics)
    group_ax.set_title("Groups of connected active modules"
                       + ("; dotted: light reached" if reached_any else ""), fontsize="medium")
    group_ax.set_xlabel("step")
    group_ax.yaxis.get_major_locator().set_params(integer=True)
    for ax in (shape_ax, count_ax, group_ax):
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.legend(fontsize="small", loc="best")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing(out, ".tmp.png") as tmp:
        fig.savefig(tmp, dpi=DPI, format="png")
    return out
